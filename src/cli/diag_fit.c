/*
 * Fitting model forms for the diagnosis: the baseline from a start read off
 * the data (kb from the initial slope, the threshold from the peak) and a
 * global phase, a form with more extensions (their own parameters profiled
 * first), per-test specimen factors, held-out prediction and the BIC under
 * correlated noise.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "diag.h"

static const double DEG = 3.14159265358979323846 / 180.0;

void diag_fit_init(const diag *d, diag_fit *f)
{
  memset(f, 0, sizeof *f);
  tubedem_model_init(&f->model, sizeof f->model);
  f->resid = cli_calloc(d->fd->n_total, sizeof *f->resid);
  f->heldout_rmse = NAN;
}

void diag_fit_free(diag_fit *f)
{
  free(f->resid);
  free(f->heldout);
  free(f->factors);
  memset(f, 0, sizeof *f);
}

void diag_fit_copy(const diag *d, diag_fit *dst, const diag_fit *src)
{
  const size_t N = d->fd->n_total, nt = d->fd->n_tests;
  double *r = dst->resid;
  free(dst->heldout);
  free(dst->factors);
  *dst = *src;
  dst->resid = r ? r : cli_malloc(N * sizeof *r);
  memcpy(dst->resid, src->resid, N * sizeof *r);
  dst->heldout = NULL;
  if (src->heldout) {
    dst->heldout = cli_malloc(N * sizeof *dst->heldout);
    memcpy(dst->heldout, src->heldout, N * sizeof *dst->heldout);
  }
  dst->factors = NULL;
  if (src->factors) {
    dst->factors = cli_malloc(nt * sizeof *dst->factors);
    memcpy(dst->factors, src->factors, nt * sizeof *dst->factors);
  }
}

double diag_bic(const diag *d, double rss, int k)
{
  /* Gaussian errors of unknown variance, -2 ln L = n ln(RSS / n) + const,
   * with n the effective number of independent samples: a filtered signal
   * holds far fewer independent pieces of evidence than samples */
  const double n = (double)d->fd->n_total;
  const double ne = fit_noise_neff(&d->fd->noise, d->fd->n_total);
  return ne * log(rss / n) + (double)k * log(ne);
}

/* ------------------------------------------------------------------------ */
/* The start from the data                                                  */
/* ------------------------------------------------------------------------ */

/* The model's slope and peak on each test's own window and loading. */
static void model_features(diag *d, const tubedem_model *m, double *slope, double *peak)
{
  fit_data *fd = d->fd;
  double *r = cli_malloc(fd->n_total * sizeof *r);
  tubedem_model mm = *m;
  double rss = fit_residuals_ex(fd, &mm, NULL, NULL, r, 0);
  for (size_t i = 0, off = 0; i < fd->n_tests; off += fd->tests[i].t->n, i++) {
    const fit_test *ft = &fd->tests[i];
    const diag_features *f = &d->feat[i];
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0, pk = 0;
    for (size_t k = 0; k <= ft->i_turn; k++) {
      double x = ft->t->displacement[k], y = ft->t->force[k] - r[off + k];
      pk = fmax(pk, y);
      if (x < f->lo_d || x > f->hi_d)
        continue;
      sx += x, sy += y, sxx += x * x, sxy += x * y, n++;
    }
    double den = n * sxx - sx * sx;
    slope[i] = isfinite(rss) && n >= 3 && den > 0 ? (n * sxy - sx * sy) / den : NAN;
    peak[i] = isfinite(rss) ? pk : NAN;
  }
  free(r);
}

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median_finite(const double *v, size_t n)
{
  double *w = cli_malloc((n + 1) * sizeof *w);
  size_t m = 0;
  for (size_t i = 0; i < n; i++)
    if (isfinite(v[i]))
      w[m++] = v[i];
  double r = NAN;
  if (m) {
    qsort(w, m, sizeof *w, cmp_double);
    r = m % 2 ? w[m / 2] : 0.5 * (w[m / 2 - 1] + w[m / 2]);
  }
  free(w);
  return r;
}

/* kb from the initial slopes: the model's compliance is a bending part
 * proportional to 1/kb plus the contacts' and dents' part c, so two runs
 * (kb0 and 2 kb0) give a and c of 1/K = a/kb + c per test, and the
 * measured K its kb. Then theta_b from the peaks: the model's peak against
 * the measured one over a grid of theta_b, interpolated in the logarithms,
 * and refined by two secant steps. */
static void start_from_data(diag *d, const fit_param *pb, tubedem_model *m)
{
  fit_data *fd = d->fd;
  const size_t nt = fd->n_tests;
  double *k1 = cli_malloc(nt * sizeof *k1), *k2 = cli_malloc(nt * sizeof *k2);
  double *pk = cli_malloc(nt * sizeof *pk), *kb = cli_malloc(nt * sizeof *kb);

  const double kb0 = 0.6 * fit_kb_beam(&fd->tests[0].def);
  tubedem_model_init(m, sizeof *m);
  m->bending.kb = kb0;
  m->bending.p_ov = 0.003;
  m->bending.theta_b = 3.5 * DEG; /* elastic over the slope's window */
  m->bending.b = 115;
  m->bending.theta_b2 = 6.0 * DEG;
  m->bending.b2 = 0.025;
  model_features(d, m, k1, pk);
  m->bending.kb = 2.0 * kb0;
  model_features(d, m, k2, pk);
  for (size_t i = 0; i < nt; i++) {
    double a = 2.0 * kb0 * (1.0 / k1[i] - 1.0 / k2[i]);
    double c = 2.0 / k2[i] - 1.0 / k1[i];
    double rest = 1.0 / d->feat[i].slope - c;
    kb[i] = a > 0 && rest > 0 ? a / rest : rest <= 0 ? pb[0].hi : NAN;
    d->kb_data[i] = kb[i];
  }
  double kbm = median_finite(kb, nt);
  m->bending.kb = isfinite(kbm) ? fmin(fmax(kbm, pb[0].lo), pb[0].hi) : kb0;
  cli_progress("  start: kb %.4g N/m from the initial slopes\n", m->bending.kb);
  /* the threshold: the peak force is not monotonic in theta_b alone (the
   * second phase of Eqs. 10-14 takes over at theta_b2), so the whole
   * residual decides: theta_b over a log grid with theta_b2 at 1.75 theta_b,
   * then theta_b2 over a grid of its distance above theta_b */
  double *r = cli_malloc(fd->n_total * sizeof *r);
  double best = INFINITY, tb_best = m->bending.theta_b, tb2_best = m->bending.theta_b2;
  for (int g = 0; g < 7; g++) {
    double tb = pb[2].lo * pow(pb[2].hi / pb[2].lo, (g + 0.5) / 7.0);
    m->bending.theta_b = tb;
    m->bending.theta_b2 = tb + fmin(0.75 * tb, pb[4].hi);
    double rss = fit_residuals(fd, m, NULL, r);
    if (rss < best) {
      best = rss;
      tb_best = m->bending.theta_b;
      tb2_best = m->bending.theta_b2;
    }
  }
  m->bending.theta_b = tb_best;
  for (int g = 0; g < 5; g++) {
    double dt = tb_best * (0.2 + 0.4 * g);
    m->bending.theta_b2 = tb_best + fmin(fmax(dt, pb[4].lo), pb[4].hi);
    double rss = fit_residuals(fd, m, NULL, r);
    if (rss < best) {
      best = rss;
      tb2_best = m->bending.theta_b2;
    }
  }
  m->bending.theta_b2 = tb2_best;
  free(r);
  cli_progress("  start: theta_b %.3g deg, theta_b2 %.3g deg from the residuals\n",
               m->bending.theta_b / DEG, m->bending.theta_b2 / DEG);
  free(k1);
  free(k2);
  free(pk);
  free(kb);
}

static int finish_fit(diag *d, diag_fit *f, int k)
{
  tubedem_model m = f->model;
  f->rss = fit_residuals_ex(d->fd, &m, f->factors, NULL, f->resid, 0);
  f->k = k;
  f->bic = isfinite(f->rss) ? diag_bic(d, f->rss, k) : INFINITY;
  return isfinite(f->rss) ? 0 : -1;
}

int diag_baseline(diag *d, diag_fit *out)
{
  fit_param pb[FIT_MAX_PARAMS];
  int nb = fit_params_baseline(d->fd, pb);
  tubedem_model start;
  cli_progress("tubedem diagnose: baseline\n");
  start_from_data(d, pb, &start);
  fit_options o = d->opt;
  o.more_starts = &start;
  o.n_more_starts = 1;
  out->model = start;
  out->exts = 0;
  fit_run(d->fd, pb, nb, &out->model, &o, 1, "baseline");
  return finish_fit(d, out, nb);
}

/* ------------------------------------------------------------------------ */
/* Forms                                                                    */
/* ------------------------------------------------------------------------ */

static int form_params(const fit_data *fd, unsigned exts, fit_param *p)
{
  int n = fit_params_baseline(fd, p);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if ((exts & (1u << e)) && e != TUBEDEM_EXT_SPECIMEN_VARIABILITY)
      n += fit_params_extension(e, p + n);
  return n;
}

static int rig_param_count(unsigned exts)
{
  int n = 0;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if (exts & FIT_RIG_EXTS & (1u << e))
      n += tubedem_extension_param_count(e);
  return n;
}

/* The new simulated extensions' own parameters over a grid of their range
 * (five points for one parameter, three by three for two), the rest as in
 * `m`; the best into m. */
static void profile_new(diag *d, unsigned fresh, tubedem_model *m, const fit_factor *factors,
                        unsigned profile)
{
  fit_param q[2 * TUBEDEM_EXT_MAX_PARAMS];
  int nq = 0;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if (fresh & (1u << e))
      nq += fit_params_extension(e, q + nq);
  if (!nq || nq > 2)
    return;
  static const double g1[5] = {0.1, 0.3, 0.5, 0.7, 0.9}, g2[3] = {0.2, 0.5, 0.8};
  const int npts = nq == 1 ? 5 : 9;
  double *r = cli_malloc(d->fd->n_total * sizeof *r);
  tubedem_model without = *m;
  without.extensions &= ~fresh;
  const double rss0 = fit_residuals_ex(d->fd, &without, factors, NULL, r, profile);
  double best = INFINITY, best_active = INFINITY;
  tubedem_model keep = *m, keep_active = *m;
  /* a yield moment is looked for where the data put it: below the
   * smallest moment at a test's peak (F S / 4 at the middle joint of a
   * three-point test), down to half of it; a grid over its whole range
   * (0.05 to 500 N m) steps 2.5-fold and can miss the peak's own decade */
  double yx[5];
  const int yield_only = fresh == (1u << TUBEDEM_EXT_PRE_PEAK_YIELD);
  if (yield_only) {
    double mmin = INFINITY;
    for (size_t i = 0; i < d->fd->n_tests; i++) {
      double mp = d->fd->tests[i].peak * d->fd->tests[i].def.span / 4.0;
      if (mp > 0 && mp < mmin)
        mmin = mp;
    }
    static const double fr[5] = {0.5, 0.65, 0.8, 0.9, 0.97};
    for (int g = 0; g < 5; g++)
      yx[g] = isfinite(mmin) && q[0].log_scale
                  ? fmin(fmax(log(fr[g] * mmin / q[0].lo) / log(q[0].hi / q[0].lo), 0.0), 1.0)
                  : g1[g];
  }
  /* a hinge takes a share h of the rotation past the onset 2 theta_b,
   * which delays the snap that the current fit placed where the data have
   * it (a synthetic hinge of 0.35 moved it from 4.8 to past 6 mm: the
   * start's RSS was 60 times the baseline's), slows the decay after it,
   * and lowers the force before the peak, which the current fit's earlier
   * onset had matched. Each h (nine of its range) is tried with the second
   * phase's angle past theta_b stretched by 1 / (1 - h) and b2 shortened by
   * (1 - h), which keep the snap and the drop near their place, and the
   * onset raised by 0 to 12%: on that file the best of these starts had 0.4
   * of the baseline's RSS, where the hinge alone had 8.6 times it. */
  static const double g9[9] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  static const double onset[5] = {1.0, 1.03, 1.06, 1.09, 1.12};
  const int hinge = fresh == (1u << TUBEDEM_EXT_PLASTIC_HINGE);
  const int nscale = hinge ? 5 : 1, ngrid = hinge ? 9 : npts;
  for (int gg = 0; gg < ngrid * nscale; gg++) {
    const int g = gg / nscale;
    double x[2] = {nq == 1 ? (yield_only ? yx[g] : hinge ? g9[g] : g1[g]) : g2[g / 3], g2[g % 3]};
    tubedem_model t;
    fit_apply(q, nq, x, m, &t, NULL);
    if (hinge) {
      const double h = t.ext[TUBEDEM_EXT_PLASTIC_HINGE][0], s = onset[gg % nscale];
      const double tb = t.bending.theta_b * s;
      t.bending.theta_b2 = tb + (t.bending.theta_b2 - t.bending.theta_b) / (1.0 - h);
      t.bending.theta_b = tb;
      t.bending.b2 *= 1.0 - h;
    }
    double rss = fit_residuals_ex(d->fd, &t, factors, NULL, r, profile);
    if (rss < best) {
      best = rss;
      keep = t;
    }
    /* a yield moment above every test's peak, or a fracture angle beyond
     * the travel, changes nothing: a start there is a plateau that no local
     * search leaves. The best point that changes the curves is kept
     * instead, unless none does; the local search may still return to the
     * plateau, where the candidate then changes nothing. */
    if (rss < best_active && fabs(rss - rss0) > 1e-9 * rss0) {
      best_active = rss;
      keep_active = t;
    }
  }
  free(r);
  *m = isfinite(best_active) ? keep_active : keep;
}

static void normalise_factors(const fit_data *fd, fit_factor *f, tubedem_model *m)
{
  /* the family's median specimen: the factors' geometric means are 1 */
  double lk = 0, lt = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    lk += log(f[i].k);
    lt += log(f[i].t);
  }
  double gk = exp(lk / (double)fd->n_tests), gt = exp(lt / (double)fd->n_tests);
  for (size_t i = 0; i < fd->n_tests; i++) {
    f[i].k /= gk;
    f[i].t /= gt;
  }
  fit_factor g = {gk, gt};
  tubedem_model s;
  fit_specimen(m, &g, &s);
  *m = s;
}

/* Specimen factors read off the data: kb's from each test's own initial
 * slope against the family's kb; the angles' from the peak, which a
 * yielding or buckling specimen reaches at a moment of its kb times its
 * angles, so its factor is the peak's ratio to the median peak over kb's
 * factor. Clamped to the factors' range. */
static void factors_from_data(const diag *d, const tubedem_model *m, fit_factor *f)
{
  const fit_data *fd = d->fd;
  const size_t nt = fd->n_tests;
  double *pk = cli_calloc(nt + 1, sizeof *pk);
  for (size_t i = 0; i < nt; i++)
    pk[i] = d->feat[i].peak;
  double pmed = median_finite(pk, nt);
  for (size_t i = 0; i < nt; i++) {
    double k = isfinite(d->kb_data[i]) && d->kb_data[i] > 0 ? d->kb_data[i] / m->bending.kb : 1.0;
    k = fmin(fmax(k, 0.2), 5.0);
    double t = pmed > 0 && pk[i] > 0 ? pk[i] / pmed / k : 1.0;
    f[i] = (fit_factor){k, fmin(fmax(t, 0.2), 5.0)};
  }
  free(pk);
}

/* Specimen factors: each test's two factors alone (its own runs only),
 * then the shared parameters with the factors held; `rounds` times. */
static void fit_factors(diag *d, const fit_param *p, int n, diag_fit *f, int rounds,
                        const char *what)
{
  fit_data *fd = d->fd;
  int *mask = cli_calloc(fd->n_tests, sizeof *mask);
  for (int round = 0; round < rounds; round++) {
    for (size_t i = 0; i < fd->n_tests; i++) {
      fit_param q[2];
      fit_params_factors(fd, i, q);
      memset(mask, 0, fd->n_tests * sizeof *mask);
      mask[i] = 1;
      fit_options o = d->opt;
      o.mask = mask;
      o.profile = 0; /* the rig is the family's, held here */
      o.factors = f->factors;
      /* from the data's start, Levenberg-Marquardt alone: three steps of
       * three one-test runs each */
      o.local_evals = 0;
      o.lm_iters = 3;
      tubedem_model m = f->model;
      char label[96];
      snprintf(label, sizeof label, "%s, %s", what, fd->tests[i].t->name);
      fit_run(fd, q, 2, &m, &o, 0, label);
    }
    normalise_factors(fd, f->factors, &f->model);
    fit_options o = d->opt;
    o.factors = f->factors;
    o.profile = f->exts & FIT_RIG_EXTS;
    o.local_evals = d->ext_evals;
    o.lm_iters = d->lm_iters;
    fit_run(fd, p, n, &f->model, &o, 0, what);
  }
  free(mask);
}

int diag_fit_form(diag *d, const diag_fit *from, unsigned add, int variability, diag_fit *out,
                  const char *what)
{
  fit_data *fd = d->fd;
  diag_fit_copy(d, out, from);
  free(out->heldout);
  out->heldout = NULL;
  out->heldout_rmse = NAN;
  unsigned exts = from->exts | add;
  if (variability)
    exts |= 1u << TUBEDEM_EXT_SPECIMEN_VARIABILITY;
  out->exts = exts;
  out->model.extensions |= exts;
  fit_param p[FIT_MAX_PARAMS];
  int n = form_params(fd, exts & ~FIT_RIG_EXTS, p);
  const unsigned profile = exts & FIT_RIG_EXTS;
  unsigned fresh = add & ~FIT_RIG_EXTS & ~(1u << TUBEDEM_EXT_SPECIMEN_VARIABILITY);
  profile_new(d, fresh, &out->model, out->factors, profile);
  if (variability || out->variability) {
    /* new factors: twice over each test and the shared parameters; once
     * over when another candidate is added (held factors fitted for a model
     * without it hide what it does: a yield moment changes every test's
     * peak, which the factors had been bent to give) */
    int rounds = !out->factors ? 2 : 1;
    out->variability = 1;
    if (!out->factors) {
      out->factors = cli_malloc(fd->n_tests * sizeof *out->factors);
      factors_from_data(d, &out->model, out->factors);
    }
    fit_factors(d, p, n, out, rounds, what);
  } else {
    fit_options o = d->opt;
    o.profile = profile;
    o.local_evals = d->ext_evals;
    o.lm_iters = d->lm_iters;
    /* a rig newly added shifts the whole curve, which the current fit had
     * bent its six parameters to absorb: the Table 2 starts and raised kb
     * are scored again (cheap next to the local run) */
    int multi = (add & FIT_RIG_EXTS) != 0;
    o.starts = 0;
    o.n_local = 1;
    fit_run(fd, p, n, &out->model, &o, multi, what);
  }
  int k = n + rig_param_count(exts) + (out->variability ? 2 * ((int)fd->n_tests - 1) : 0);
  if (out->variability) {
    /* the model file carries the population: the factors' spread as
     * coefficients of variation of a lognormal law */
    double sk = 0, st = 0;
    for (size_t i = 0; i < fd->n_tests; i++) {
      sk += log(out->factors[i].k) * log(out->factors[i].k);
      st += log(out->factors[i].t) * log(out->factors[i].t);
    }
    double nn = fd->n_tests > 1 ? (double)fd->n_tests - 1.0 : 1.0;
    out->model.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][0] = fmin(sqrt(expm1(sk / nn)), 2.0);
    out->model.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][1] = fmin(sqrt(expm1(st / nn)), 2.0);
  }
  return finish_fit(d, out, k);
}

/* ------------------------------------------------------------------------ */
/* Held-out prediction                                                      */
/* ------------------------------------------------------------------------ */

void diag_heldout(diag *d, diag_fit *f, const char *what)
{
  fit_data *fd = d->fd;
  f->heldout_rmse = NAN;
  if (d->n_groups < 2 || f->variability)
    return; /* a held-out specimen's own factors are unknown */
  if (!f->heldout)
    f->heldout = cli_malloc(fd->n_total * sizeof *f->heldout);
  fit_param p[FIT_MAX_PARAMS];
  int n = form_params(fd, f->exts & ~FIT_RIG_EXTS, p);
  int *train = cli_malloc(fd->n_tests * sizeof *train), *test = cli_malloc(fd->n_tests * sizeof *test);
  double *r = cli_malloc(fd->n_total * sizeof *r);
  double total = 0;
  int ok = 1;
  for (int g = 0; g < d->n_groups && ok; g++) {
    for (size_t i = 0; i < fd->n_tests; i++) {
      train[i] = d->group[i] != g;
      test[i] = d->group[i] == g;
    }
    tubedem_model m = f->model;
    fit_options o = d->opt;
    o.mask = train;
    o.profile = f->exts & FIT_RIG_EXTS;
    o.local_evals = d->ho_evals;
    char label[96];
    snprintf(label, sizeof label, "%s, held-out group %d", what, g + 1);
    fit_run(fd, p, n, &m, &o, 0, label);
    double rss = fit_residuals(fd, &m, test, r);
    ok = isfinite(rss);
    total += rss;
    for (size_t i = 0, off = 0; i < fd->n_tests; off += fd->tests[i].t->n, i++)
      if (test[i])
        memcpy(f->heldout + off, r + off, fd->tests[i].t->n * sizeof *r);
  }
  if (ok)
    f->heldout_rmse = sqrt(total / (double)fd->n_total);
  free(train);
  free(test);
  free(r);
}

int diag_heldout_better(const diag *d, const diag_fit *a, const diag_fit *b, double *z)
{
  *z = NAN;
  if (!a->heldout || !b->heldout || !(b->heldout_rmse < a->heldout_rmse))
    return 0;
  const fit_data *fd = d->fd;
  /* The gain sum (ra^2 - rb^2) over the held-out samples, against what the
   * noise alone makes of it: with ra - rb = delta, the gain's noise part is
   * 2 delta e, of variance 4 sigma^2 sum delta^2 (times (1 + rho) / (1 - rho)
   * for correlated noise). A systematic part that b removes counts fully; a
   * difference the noise could make does not. */
  double gain = 0, dd = 0;
  for (size_t k = 0; k < fd->n_total; k++) {
    double ra = a->heldout[k], rb = b->heldout[k];
    gain += ra * ra - rb * rb;
    dd += (ra - rb) * (ra - rb);
  }
  const double infl = (1.0 + fd->noise.rho) / (1.0 - fd->noise.rho);
  const double sd = 2.0 * fd->noise_sd * sqrt(infl * dd);
  *z = sd > 0 ? gain / sd : (gain > 0 ? INFINITY : 0);
  return *z > 2.0;
}
