/*
 * The parameter vectors a fit optimises: the baseline's six, each
 * extension's, the per-test specimen factors, their bounds, and the maps
 * between a model and the unit box the optimiser sees.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fit.h"

double fit_kb_beam(const tubedem_bend_def *d)
{
  /* model.md Sec. 5: a joint as stiff as a segment of the material,
   * kb = 2 E I / (N r^2 S) */
  const double ro = 0.5 * d->tube.outer_diameter, ri = ro - d->tube.wall;
  const double I = 0.25 * 3.14159265358979323846 * (ro * ro * ro * ro - ri * ri * ri * ri);
  const double L = d->tube.length > 0 ? d->tube.length : d->span + 2.0 * d->tube.outer_diameter;
  const double S = L / (double)d->tube.n_segments;
  return 2.0 * d->tube.youngs_modulus * I / ((double)d->tube.n_springs * ro * ro * S);
}

int fit_params_baseline(const fit_data *fd, fit_param *p)
{
  /* Bounds that hold every Table 2 set (copper and PVC) with room. kb is
   * bounded relative to the beam estimate of the file's tube: Table 2's
   * fitted kb lie between 0.35 and 0.9 of it, and a search over copper's
   * kb for a PVC tube would only cost (stiffer joints, smaller steps).
   * theta_b2 enters as its distance above theta_b, so that every x in the
   * box is a valid law (theta_b2 > theta_b). */
  const double d2r = 3.14159265358979323846 / 180.0;
  const double kb0 = fit_kb_beam(&fd->tests[0].def);
  const fit_param base[6] = {
      {-1, 0, -1, 0.15 * kb0, 2.5 * kb0, 1, "kb_N_m", 1.0},
      {-1, 1, -1, 1e-4, 1e4, 1, "p_ov_per_m2", 1.0},
      {-1, 2, -1, 0.1 * d2r, 4.0 * d2r, 0, "theta_b_deg", 1.0 / d2r},
      {-1, 3, -1, 20.0, 250.0, 0, "b", 1.0},
      {-1, 4, -1, 0.05 * d2r, 4.0 * d2r, 0, "theta_b2_deg", 1.0 / d2r},
      {-1, 5, -1, 2e-3, 0.2, 1, "b2_rad", 1.0},
  };
  memcpy(p, base, sizeof base);
  return 6;
}

int fit_params_factors(const fit_data *fd, size_t i, fit_param *p)
{
  /* a specimen stiffer or weaker than the family's median by up to five
   * times: the maize roots of the real data differ three- to fourfold */
  for (int k = 0; k < 2; k++) {
    p[k].ext = -2;
    p[k].which = k;
    p[k].test = (int)i;
    p[k].lo = 0.2;
    p[k].hi = 5.0;
    p[k].log_scale = 1;
    p[k].to_file = 1.0;
    snprintf(p[k].name, sizeof p[k].name, "%.40s.%s", fd->tests[i].t->name,
             k ? "threshold_factor" : "kb_factor");
  }
  return 2;
}

int fit_params_extension(int ext, fit_param *p)
{
  int n = tubedem_extension_param_count(ext);
  for (int k = 0; k < n; k++) {
    tubedem_extension_param_info pi;
    tubedem_extension_param(ext, k, &pi);
    p[k].ext = ext;
    p[k].which = k;
    p[k].test = -1;
    p[k].lo = pi.lo;
    p[k].hi = pi.hi;
    p[k].log_scale = pi.log_scale;
    p[k].to_file = 1.0 / pi.to_si;
    snprintf(p[k].name, sizeof p[k].name, "%s.%s", tubedem_extension_name(ext), pi.key);
  }
  return n;
}

double fit_value(const fit_param *p, double x)
{
  x = fmin(fmax(x, 0.0), 1.0);
  double v = p->log_scale ? p->lo * pow(p->hi / p->lo, x) : p->lo + x * (p->hi - p->lo);
  /* at x = 1 the map can land an ulp beyond hi (0.3 * pow(100 / 0.3, 1)),
   * which the model's own range check then refuses: a fit that ends on its
   * bound must still write a valid model */
  return fmin(fmax(v, p->lo), p->hi);
}

static double to_x(const fit_param *p, double v)
{
  double x = p->log_scale ? log(v / p->lo) / log(p->hi / p->lo) : (v - p->lo) / (p->hi - p->lo);
  if (!isfinite(x))
    x = 0;
  return fmin(fmax(x, 0.0), 1.0);
}

void fit_apply(const fit_param *p, int n, const double *x, const tubedem_model *base,
               tubedem_model *out, fit_factor *factors)
{
  *out = *base;
  double dtheta = out->bending.theta_b2 - out->bending.theta_b;
  int have_dtheta = 0;
  for (int k = 0; k < n; k++) {
    double v = fit_value(&p[k], x[k]);
    if (p[k].ext == -2) {
      if (factors) {
        if (p[k].which == 0)
          factors[p[k].test].k = v;
        else
          factors[p[k].test].t = v;
      }
    } else if (p[k].ext < 0) {
      switch (p[k].which) {
      case 0: out->bending.kb = v; break;
      case 1: out->bending.p_ov = v; break;
      case 2: out->bending.theta_b = v; break;
      case 3: out->bending.b = v; break;
      case 4:
        dtheta = v;
        have_dtheta = 1;
        break;
      case 5: out->bending.b2 = v; break;
      default: break;
      }
    } else {
      out->extensions |= 1u << p[k].ext;
      out->ext[p[k].ext][p[k].which] = v;
    }
  }
  (void)have_dtheta;
  out->bending.theta_b2 = out->bending.theta_b + dtheta;
}

void fit_extract(const fit_param *p, int n, const tubedem_model *m, const fit_factor *factors,
                 double *x)
{
  for (int k = 0; k < n; k++) {
    double v;
    if (p[k].ext == -2)
      v = factors ? (p[k].which ? factors[p[k].test].t : factors[p[k].test].k) : 1.0;
    else if (p[k].ext < 0) {
      const tubedem_bending_params *b = &m->bending;
      const double vals[6] = {b->kb, b->p_ov, b->theta_b, b->b, b->theta_b2 - b->theta_b, b->b2};
      v = vals[p[k].which];
    } else
      v = m->ext[p[k].ext][p[k].which];
    x[k] = to_x(&p[k], v);
  }
}
