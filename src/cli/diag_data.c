/*
 * What the measured curves show by themselves, and how residuals are read:
 * initial slope, toe and peak of each test, sudden force drops, the phases
 * of a test, residual statistics against correlated noise, and the groups
 * of tests held out in turn.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diag.h"

const char *const diag_phase_names[PH_COUNT] = {"pre-peak", "peak", "post-buckling", "unloading"};

/* A sudden drop of the measured force while loading: within a window of
 * samples (1% of the loading samples, at least 2) the force falls from
 * above 30% of the test's peak by more than 15% of itself and by more than
 * eight noise deviations. The largest such drop of the test is kept. A
 * tube that buckles and snaps through shows one as well; whether the model
 * makes it is for the fit to say. */
static void find_drop(const fit_data *fd, size_t i, diag_features *f)
{
  const fit_test *ft = &fd->tests[i];
  const tubedem_measurement_test *t = ft->t;
  const size_t nl = ft->i_turn + 1;
  size_t w = nl / 100;
  if (w < 2)
    w = 2;
  double best = 0;
  for (size_t k = 1; k < nl; k++) {
    size_t j0 = k > w ? k - w : 0, jm = j0;
    for (size_t j = j0; j < k; j++)
      if (t->force[j] > t->force[jm])
        jm = j;
    double fall = t->force[jm] - t->force[k];
    if (t->force[jm] > 0.3 * ft->peak && fall > 0.15 * t->force[jm] && fall > 8.0 * fd->noise_sd &&
        fall > best) {
      /* keep the first sample of this drop, not its deepest point */
      size_t first = jm + 1;
      while (first < k && t->force[jm] - t->force[first] <= 0.15 * t->force[jm])
        first++;
      best = fall;
      f->drop = 1;
      f->i_drop = first;
      f->d_drop = t->displacement[jm];
      f->drop_from = t->force[jm];
      double lowest = t->force[k];
      for (size_t q = k; q < nl && q < k + w; q++)
        lowest = fmin(lowest, t->force[q]);
      f->drop_to = lowest;
    }
  }
}

int diag_drops_modelled(const fit_data *fd, const diag_features *feat, const double *resid)
{
  int any = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    if (!feat[i].drop)
      continue;
    any = 1;
    const fit_test *ft = &fd->tests[i];
    const double *force = ft->t->force, *r = resid + fit_offset(fd, i);
    const size_t nl = ft->i_turn + 1, w = nl / 100 < 2 ? 2 : nl / 100;
    const size_t k = feat[i].i_drop;
    const size_t lo = k > 2 * w ? k - 2 * w : 0, hi = k + 2 * w < nl ? k + 2 * w : nl - 1;
    double before = -INFINITY, after = INFINITY;
    for (size_t j = lo; j <= k && j < nl; j++)
      before = fmax(before, force[j] - r[j]);
    for (size_t j = k; j <= hi; j++)
      after = fmin(after, force[j] - r[j]);
    if (!(before - after >= 0.5 * (feat[i].drop_from - feat[i].drop_to)))
      return 0;
  }
  return any;
}

int diag_on_bound(double v, const tubedem_extension_param_info *pi, int *upper)
{
  const double tol_hi = 1e-6 * (pi->log_scale ? pi->hi : pi->hi - pi->lo);
  const double tol_lo = 1e-6 * (pi->log_scale ? pi->lo : pi->hi - pi->lo);
  *upper = v >= pi->hi - tol_hi;
  return *upper || v <= pi->lo + tol_lo;
}

int diag_stands_in(const tubedem_model *m, int e)
{
  for (int k = 0; k < tubedem_extension_param_count(e); k++) {
    tubedem_extension_param_info pi;
    int upper;
    if (tubedem_extension_param(e, k, &pi) != TUBEDEM_OK || !diag_on_bound(m->ext[e][k], &pi, &upper))
      continue;
    const double b = upper ? pi.hi : pi.lo;
    const int fraction = pi.lo == 0.0 && pi.hi == 1.0 && !pi.log_scale;
    /* a seating toe taken up at its least force is a plain gap (zero
     * force, then the curve): a limit of the shape, not a strength that
     * wanted more */
    const int sharp_gap = e == TUBEDEM_EXT_SEATING && k == 1 && !upper;
    if (b != pi.neutral && !fraction && !sharp_gap)
      return 1;
  }
  return 0;
}

void diag_features_of(const fit_data *fd, diag_features *feat)
{
  for (size_t i = 0; i < fd->n_tests; i++) {
    const fit_test *ft = &fd->tests[i];
    const tubedem_measurement_test *t = ft->t;
    diag_features *f = &feat[i];
    memset(f, 0, sizeof *f);
    f->peak = ft->peak;
    f->d_peak = t->displacement[ft->i_peak];
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    f->lo_d = INFINITY;
    f->hi_d = -INFINITY;
    for (size_t k = 0; k < ft->i_peak; k++) {
      double y = t->force[k], x = t->displacement[k];
      if (y < 0.1 * ft->peak || y > 0.4 * ft->peak)
        continue;
      sx += x, sy += y, sxx += x * x, sxy += x * y, n++;
      f->lo_d = fmin(f->lo_d, x);
      f->hi_d = fmax(f->hi_d, x);
    }
    double den = n * sxx - sx * sx;
    if (n >= 3 && den > 0) {
      f->slope = (n * sxy - sx * sy) / den;
      double b = (sy - f->slope * sx) / n;
      f->toe = f->slope > 0 ? -b / f->slope : 0;
    } else {
      f->slope = NAN;
      f->toe = 0;
    }
    find_drop(fd, i, f);
  }
}

void diag_phases_of(const fit_data *fd, size_t i, int *ph)
{
  /* loading up to the largest displacement; the peak is the stretch around
   * the largest loading force where the force stays within 10% of it */
  const tubedem_measurement_test *t = fd->tests[i].t;
  size_t it = fd->tests[i].i_turn, ip = fd->tests[i].i_peak;
  double thr = 0.9 * t->force[ip];
  size_t a = ip, b = ip;
  while (a > 0 && t->force[a - 1] >= thr)
    a--;
  while (b < it && t->force[b + 1] >= thr)
    b++;
  for (size_t k = 0; k < t->n; k++)
    ph[k] = k > it ? PH_UNLOAD : k < a ? PH_PRE : k <= b ? PH_PEAK : PH_POST;
}

void diag_phase_stats(const fit_data *fd, const double *r, const int *ph, size_t n, phase_stat *out)
{
  const double sigma = fd->noise_sd;
  /* Under pure noise of deviation sigma and lag-1 correlation rho: the
   * mean's variance is sigma^2 / n times (1 + rho) / (1 - rho), and
   * sum r^2 / sigma^2 has mean n and variance 2 n (1 + rho^2) / (1 - rho^2). */
  const double infl_mean = (1.0 + fd->noise.rho) / (1.0 - fd->noise.rho);
  const double infl_chi = fit_noise_chi2_inflation(&fd->noise);
  memset(out, 0, PH_COUNT * sizeof *out);
  double ss[PH_COUNT] = {0};
  for (size_t k = 0; k < n; k++) {
    out[ph[k]].n++;
    out[ph[k]].bias += r[k];
    ss[ph[k]] += r[k] * r[k];
  }
  for (int p = 0; p < PH_COUNT; p++) {
    phase_stat *s = &out[p];
    if (!s->n)
      continue;
    double nn = (double)s->n;
    s->bias /= nn;
    s->rms = sqrt(ss[p] / nn);
    s->z_bias = s->bias / (sigma * sqrt(infl_mean / nn));
    s->z_chi = (ss[p] / (sigma * sigma) - nn) / sqrt(2.0 * nn * infl_chi);
    s->systematic = s->z_chi > 3.0 && s->rms > 1.2 * sigma;
  }
}

int diag_heldout_groups(const tubedem_measurement *m, int *group, const char **scheme)
{
  /* by span when there are two or more, else by rate, else alternate tests;
   * no groups for a single test */
  double vals[64];
  int nv = 0;
  for (int pass = 0; pass < 2; pass++) {
    nv = 0;
    for (size_t i = 0; i < m->n_tests; i++) {
      double v = pass == 0 ? m->tests[i].span : m->tests[i].rate;
      int g = -1;
      for (int k = 0; k < nv; k++)
        if (fabs(vals[k] - v) <= 1e-9 * fabs(v))
          g = k;
      if (g < 0) {
        if (nv == 64)
          g = 63;
        else
          vals[g = nv++] = v;
      }
      group[i] = g;
    }
    if (nv >= 2) {
      *scheme = pass == 0 ? "by span: fit the other spans, predict this one"
                          : "by rate: fit the other rates, predict this one";
      return nv;
    }
  }
  if (m->n_tests < 2) {
    *scheme = "none (one test)";
    return 0;
  }
  for (size_t i = 0; i < m->n_tests; i++)
    group[i] = (int)(i % 2);
  *scheme = "alternate tests (one span, one rate)";
  return 2;
}

int diag_n_rates(const fit_data *fd)
{
  int n = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    int seen = 0;
    for (size_t j = 0; j < i; j++)
      seen |= fabs(fd->tests[j].t->rate - fd->tests[i].t->rate) <= 1e-9 * fd->tests[i].t->rate;
    n += !seen;
  }
  return n;
}

int diag_any_unload(const fit_data *fd)
{
  for (size_t i = 0; i < fd->n_tests; i++)
    if (fd->tests[i].i_turn + 1 < fd->tests[i].t->n)
      return 1;
  return 0;
}

int diag_replicates(const fit_data *fd)
{
  int best = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    int n = 0;
    for (size_t j = 0; j < fd->n_tests; j++)
      n += fabs(fd->tests[j].t->span - fd->tests[i].t->span) <= 1e-9 * fd->tests[i].t->span &&
           fabs(fd->tests[j].t->rate - fd->tests[i].t->rate) <= 1e-9 * fd->tests[i].t->rate;
    if (n > best)
      best = n;
  }
  return best;
}
