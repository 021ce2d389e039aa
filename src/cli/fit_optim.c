/*
 * The optimiser of a fit: the objective (one evaluation simulates every
 * selected test), a global phase over the whole box (given starts, Table
 * 2's sets, a seeded Latin hypercube), and NLopt's bounded Nelder-Mead
 * restarted while it gains.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <nlopt.h>

#include "cli.h"
#include "fit.h"

typedef struct objective {
  fit_data *fd;
  const fit_param *p;
  int n;
  const tubedem_model *base;
  const int *mask;
  double *resid;
  double best;
  long calls;
  const char *what;
  unsigned profile;
  const fit_factor *factors0; /* the factors the fit starts from (NULL: none) */
  fit_factor *factors;        /* work copy, n_tests */
  fit_factor *best_factors;
  tubedem_model best_model; /* with the profiled rig parameters */
} objective;

static double objective_fn(unsigned n, const double *x, double *grad, void *data)
{
  objective *o = data;
  (void)grad; /* derivative-free algorithms only */
  tubedem_model m;
  if (o->factors)
    memcpy(o->factors, o->factors0, o->fd->n_tests * sizeof *o->factors);
  fit_apply(o->p, (int)n, x, o->base, &m, o->factors);
  /* TUBEDEM_TRACE=1: each evaluation's wall time and parameters on stderr,
   * for tuning budgets on a new machine */
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  double rss = fit_residuals_ex(o->fd, &m, o->factors, o->mask, o->resid, o->profile);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  if (getenv("TUBEDEM_TRACE"))
    fprintf(stderr, "eval %.3f s rss %g kb %g pov %g tb %g b %g tb2 %g b2 %g\n",
            (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec), rss,
            m.bending.kb, m.bending.p_ov, m.bending.theta_b * 57.29578, m.bending.b,
            m.bending.theta_b2 * 57.29578, m.bending.b2);
  if (!isfinite(rss))
    rss = 1e300; /* a failed run: a wall the optimiser stays away from */
  o->calls++;
  if (rss < o->best) {
    o->best = rss;
    o->best_model = m;
    if (o->factors)
      memcpy(o->best_factors, o->factors, o->fd->n_tests * sizeof *o->factors);
  }
  if (o->calls % 20 == 0)
    cli_progress("  %s: %ld evaluations, best RSS %.6g N^2\n", o->what, o->calls, o->best);
  return rss;
}

static double local_once(objective *o, double *x, int maxeval, double step0)
{
  /* Nelder-Mead (bounded, NLopt's): on these objectives, whose finest
   * scales are not smooth (the buckle's timing moves by whole steps), it
   * reached the noise floor where BOBYQA's quadratic models stalled in a
   * false minimum (a synthetic file: RSS 313 against 497 N^2, floor 304).
   * TUBEDEM_LOCAL=bobyqa or sbplx selects another for comparison. */
  const char *alg = getenv("TUBEDEM_LOCAL");
  nlopt_algorithm a = NLOPT_LN_NELDERMEAD;
  if (alg && !strcmp(alg, "bobyqa"))
    a = NLOPT_LN_BOBYQA;
  else if (alg && !strcmp(alg, "sbplx"))
    a = NLOPT_LN_SBPLX;
  nlopt_opt opt = nlopt_create(a, (unsigned)o->n);
  double lb[FIT_MAX_PARAMS], ub[FIT_MAX_PARAMS], step[FIT_MAX_PARAMS];
  for (int k = 0; k < o->n; k++) {
    lb[k] = 0;
    ub[k] = 1;
    /* a simplex that fits in the box: a step past the bound from a start on
     * it would be cut to nothing */
    step[k] = x[k] + step0 <= 1.0 ? step0 : -step0;
  }
  nlopt_set_lower_bounds(opt, lb);
  nlopt_set_upper_bounds(opt, ub);
  nlopt_set_initial_step(opt, step);
  nlopt_set_min_objective(opt, objective_fn, o);
  nlopt_set_maxeval(opt, maxeval);
  /* x is in [0, 1]: 1e-4 of a range is far below what the data resolve */
  nlopt_set_xtol_abs1(opt, 1e-4);
  nlopt_set_ftol_rel(opt, 1e-7);
  double f = INFINITY;
  nlopt_result r = nlopt_optimize(opt, x, &f);
  cli_progress("  %s: local run ended (NLopt code %d) at RSS %.6g N^2 after %ld evaluations\n",
               o->what, (int)r, f, o->calls);
  nlopt_destroy(opt);
  return f;
}

/* The local method, restarted from its result while it still gains and the
 * budget lasts: the simulated objective is not smooth on the finest scales
 * (the buckle's timing moves by whole steps), which can stall a simplex
 * early; a fresh, smaller one often gets it going again. */
static double local_run(objective *o, double *x, int maxeval)
{
  long start = o->calls;
  double f = local_once(o, x, maxeval, 0.05); /* 5% of each range: a first guess's error */
  double step = 0.02;
  while (o->calls - start < maxeval - 2 * o->n - 2) {
    double y[FIT_MAX_PARAMS];
    memcpy(y, x, (size_t)o->n * sizeof *y);
    double g = local_once(o, y, maxeval - (int)(o->calls - start), step);
    int gained = g < f * (1.0 - 1e-3);
    if (g < f) {
      f = g;
      memcpy(x, y, (size_t)o->n * sizeof *y);
    }
    if (!gained)
      break;
    step *= 0.5;
  }
  return f;
}

/* A Latin hypercube of m points in [0, 1]^n: each coordinate's m strata
 * hit once, in a seeded random order, jittered within the stratum. */
static void latin_hypercube(int m, int n, uint64_t *rng, double *xs)
{
  int *perm = cli_malloc((size_t)m * sizeof *perm);
  if (!perm)
    return;
  for (int k = 0; k < n; k++) {
    for (int i = 0; i < m; i++)
      perm[i] = i;
    for (int i = m - 1; i > 0; i--) {
      int j = (int)(cli_rng_next(rng) % (uint64_t)(i + 1));
      int t = perm[i];
      perm[i] = perm[j];
      perm[j] = t;
    }
    for (int i = 0; i < m; i++)
      xs[(size_t)i * (size_t)n + (size_t)k] = (perm[i] + cli_rng_uniform(rng)) / (double)m;
  }
  free(perm);
}

/* Solve (A + mu diag(A) + eps I) d = -g by Cholesky (n small); 0 on success. */
static int damped_solve(int n, const double *A, const double *g, double mu, double *d)
{
  double L[FIT_MAX_PARAMS * FIT_MAX_PARAMS];
  double amax = 0;
  for (int i = 0; i < n; i++)
    amax = fmax(amax, A[i * n + i]);
  for (int i = 0; i < n; i++)
    for (int j = 0; j <= i; j++) {
      double s = A[i * n + j];
      /* Marquardt's scaling, floored at 1e-3 of the largest diagonal: a
       * direction the data hardly see (p_ov, Eq. 6's ovalisation, in this
       * test) must not get a step of the whole box */
      if (i == j)
        s += mu * fmax(A[i * n + i], 1e-3 * amax) + 1e-12 * amax + 1e-300;
      for (int k = 0; k < j; k++)
        s -= L[i * n + k] * L[j * n + k];
      if (i == j) {
        if (!(s > 0))
          return -1;
        L[i * n + i] = sqrt(s);
      } else
        L[i * n + j] = s / L[j * n + j];
    }
  double y[FIT_MAX_PARAMS];
  for (int i = 0; i < n; i++) {
    double s = -g[i];
    for (int k = 0; k < i; k++)
      s -= L[i * n + k] * y[k];
    y[i] = s / L[i * n + i];
  }
  for (int i = n - 1; i >= 0; i--) {
    double s = y[i];
    for (int k = i + 1; k < n; k++)
      s -= L[k * n + i] * d[k];
    d[i] = s / L[i * n + i];
  }
  return 0;
}

/* Levenberg-Marquardt in the unit box from x (in/out), f its RSS. The
 * residuals of the last evaluation are in o->resid. */
/* Forward differences of 3e-3 of each range: the simulated objective is
 * rough on finer scales (a step of 1e-4 moved the RSS of a near-optimal fit
 * by 5%), and 1e-2 already averages over the curvature. */
static const double LM_H = 3e-3;
static double levenberg_marquardt(objective *o, double *x, double f, int iters)
{
  const size_t N = o->fd->n_total;
  const int n = o->n;
  double *r0 = cli_malloc(N * sizeof *r0), *J = cli_malloc(N * (size_t)n * sizeof *J);
  double A[FIT_MAX_PARAMS * FIT_MAX_PARAMS], g[FIT_MAX_PARAMS], d[FIT_MAX_PARAMS];
  double mu = 1e-2;
  f = objective_fn((unsigned)n, x, NULL, o);
  memcpy(r0, o->resid, N * sizeof *r0);
  for (int it = 0; it < iters; it++) {
    /* forward differences of 1e-3 of each range: far above round-off, far
     * below what the data resolve */
    for (int k = 0; k < n; k++) {
      double xk[FIT_MAX_PARAMS];
      memcpy(xk, x, (size_t)n * sizeof *x);
      double h = x[k] + LM_H <= 1.0 ? LM_H : -LM_H;
      xk[k] += h;
      objective_fn((unsigned)n, xk, NULL, o);
      for (size_t i = 0; i < N; i++)
        J[i * (size_t)n + (size_t)k] = (o->resid[i] - r0[i]) / h;
    }
    for (int a = 0; a < n; a++) {
      double s = 0;
      for (size_t i = 0; i < N; i++)
        s += J[i * (size_t)n + (size_t)a] * r0[i];
      g[a] = s;
      for (int b = 0; b <= a; b++) {
        double t = 0;
        for (size_t i = 0; i < N; i++)
          t += J[i * (size_t)n + (size_t)a] * J[i * (size_t)n + (size_t)b];
        A[a * n + b] = A[b * n + a] = t;
      }
    }
    int accepted = 0;
    double f1 = f;
    for (int tries = 0; tries < 6 && !accepted; tries++) {
      if (damped_solve(n, A, g, mu, d)) {
        mu *= 10;
        continue;
      }
      /* and no step beyond a fifth of any range: the model is far from
       * linear over more */
      double dmax = 0;
      for (int k = 0; k < n; k++)
        dmax = fmax(dmax, fabs(d[k]));
      double scale = dmax > 0.2 ? 0.2 / dmax : 1.0;
      double x1[FIT_MAX_PARAMS];
      for (int k = 0; k < n; k++)
        x1[k] = fmin(fmax(x[k] + scale * d[k], 0.0), 1.0);
      f1 = objective_fn((unsigned)n, x1, NULL, o);
      if (f1 < f) {
        accepted = 1;
        memcpy(x, x1, (size_t)n * sizeof *x);
        memcpy(r0, o->resid, N * sizeof *r0);
        mu = fmax(mu / 3.0, 1e-6);
      } else
        mu *= 4;
    }
    if (!accepted)
      break;
    double gain = f - f1;
    f = f1;
    if (gain < 1e-4 * f)
      break;
  }
  cli_progress("  %s: Levenberg-Marquardt ended at RSS %.6g N^2 after %ld evaluations\n", o->what,
               f, o->calls);
  free(r0);
  free(J);
  return f;
}

double fit_run(fit_data *fd, const fit_param *p, int n, tubedem_model *model,
               const fit_options *opt, int multistart, const char *what)
{
  objective o;
  memset(&o, 0, sizeof o);
  o.fd = fd;
  o.p = p;
  o.n = n;
  o.base = model;
  o.mask = opt->mask;
  o.resid = cli_malloc(fd->n_total * sizeof(double));
  o.best = INFINITY;
  o.what = what;
  o.profile = opt->profile;
  if (opt->factors) {
    o.factors0 = opt->factors;
    o.factors = cli_malloc(fd->n_tests * sizeof *o.factors);
    o.best_factors = cli_malloc(fd->n_tests * sizeof *o.best_factors);
    memcpy(o.best_factors, opt->factors, fd->n_tests * sizeof *o.best_factors);
  }
  nlopt_srand(opt->seed); /* pins any randomised method */
  double best_x[FIT_MAX_PARAMS];
  double best_f = INFINITY;
  fit_extract(p, n, model, opt->factors, best_x);
  if (!multistart) {
    if (opt->local_evals > 0)
      best_f = local_run(&o, best_x, opt->local_evals);
    else
      best_f = objective_fn((unsigned)n, best_x, NULL, &o);
  } else {
    /* Starts: the model as given, the caller's, the ten sets of Table 2
     * (their baseline parameters, kb carried over by its ratio to the beam
     * estimate), with a rig profiled the model as given with kb raised, and
     * a Latin hypercube over the whole box. Each is evaluated once; local
     * runs go from the best few. */
    /* With a rig profiled, the model's kb raised: a rig's compliance in
     * series was absorbed by the fit without it into a softer tube, and from
     * the softer tube a local run rarely climbs back. Raising kb by 1.1,
     * 1.25 and 1.5 stands for a rig taking 9, 20 and 33% of the apparent
     * compliance. */
    static const double kb_raise[3] = {1.1, 1.25, 1.5};
    const int n_raise = opt->profile ? 3 : 0;
    const int has_base = p[0].ext == -1; /* the six are among the parameters */
    int n_starts =
        1 + opt->n_more_starts + (has_base ? TUBEDEM_BEND_TABLE2_COUNT : 0) + n_raise + opt->starts;
    double *xs = cli_malloc((size_t)n_starts * (size_t)n * sizeof *xs);
    double *fs = cli_malloc((size_t)n_starts * sizeof *fs);
    uint64_t rng = 0x7475626564656dull ^ (uint64_t)opt->seed;
    int ns = 0;
    fit_extract(p, n, model, opt->factors, xs);
    ns = 1;
    for (int r = 0; r < opt->n_more_starts; r++, ns++)
      fit_extract(p, n, &opt->more_starts[r], opt->factors, xs + (size_t)ns * (size_t)n);
    for (int r = 0; has_base && r < TUBEDEM_BEND_TABLE2_COUNT; r++, ns++) {
      tubedem_bend_def d;
      tubedem_bend_def_init(&d, sizeof d);
      tubedem_bend_def_table2(&d, r);
      tubedem_model m = *model;
      m.bending = d.bending;
      m.bending.kb *= fit_kb_beam(&fd->tests[0].def) / fit_kb_beam(&d);
      fit_extract(p, n, &m, opt->factors, xs + (size_t)ns * (size_t)n);
    }
    for (int r = 0; r < n_raise; r++, ns++) {
      tubedem_model m = *model;
      m.bending.kb *= kb_raise[r];
      fit_extract(p, n, &m, opt->factors, xs + (size_t)ns * (size_t)n);
    }
    if (opt->starts > 0) {
      latin_hypercube(opt->starts, n, &rng, xs + (size_t)ns * (size_t)n);
      ns += opt->starts;
    }
    for (int s = 0; s < ns; s++)
      fs[s] = objective_fn((unsigned)n, xs + (size_t)s * (size_t)n, NULL, &o);
    cli_progress("  %s: %d starts evaluated, best RSS %.6g N^2\n", what, ns, o.best);
    for (int l = 0; l < opt->n_local && l < ns; l++) {
      int bi = -1;
      for (int s = 0; s < ns; s++)
        if (fs[s] < INFINITY && (bi < 0 || fs[s] < fs[bi]))
          bi = s;
      if (bi < 0)
        break;
      double *x = xs + (size_t)bi * (size_t)n;
      fs[bi] = INFINITY; /* used */
      double f = local_run(&o, x, opt->local_evals);
      if (f < best_f) {
        best_f = f;
        memcpy(best_x, x, (size_t)n * sizeof *x);
      }
    }
    free(xs);
    free(fs);
  }
  if (opt->lm_iters > 0 && isfinite(best_f))
    best_f = levenberg_marquardt(&o, best_x, best_f, opt->lm_iters);
  tubedem_model out;
  fit_apply(p, n, best_x, model, &out, NULL);
  if (isfinite(o.best)) {
    /* the best evaluation seen, with the rig's parameters found inside it */
    out = o.best_model;
    best_f = o.best;
    if (opt->factors)
      memcpy(opt->factors, o.best_factors, fd->n_tests * sizeof *opt->factors);
  }
  *model = out;
  free(o.resid);
  free(o.factors);
  free(o.best_factors);
  return best_f;
}
