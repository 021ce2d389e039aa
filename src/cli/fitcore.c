/*
 * The fitting machinery of the `tubedem` program: simulated curves on the
 * measured displacements, residuals, NLopt runs and the Gauss-Newton
 * uncertainty.
 */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <nlopt.h>

#include "cli.h"
#include "fit.h"

/* ------------------------------------------------------------------------ */
/* Data                                                                     */
/* ------------------------------------------------------------------------ */

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median_of(double *v, size_t n)
{
  if (!n)
    return NAN;
  qsort(v, n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double fit_estimate_noise(const tubedem_measurement *m)
{
  /* For white noise of deviation s on a curve that is smooth on the scale of
   * the sampling, the second difference F[i+1] - 2 F[i] + F[i-1] has
   * deviation s sqrt(6). The median of its magnitude (times 1.4826 for a
   * normal law) ignores the few samples at the buckle and at the turn, where
   * the curve itself bends sharply. */
  double *per = malloc((m->n_tests + 1) * sizeof *per);
  size_t np = 0;
  for (size_t i = 0; i < m->n_tests; i++) {
    const tubedem_measurement_test *t = &m->tests[i];
    if (t->n < 5)
      continue;
    double *d2 = malloc(t->n * sizeof *d2);
    size_t k = 0;
    for (size_t j = 1; j + 1 < t->n; j++)
      d2[k++] = fabs(t->force[j + 1] - 2.0 * t->force[j] + t->force[j - 1]);
    per[np++] = 1.4826 * median_of(d2, k) / sqrt(6.0);
    free(d2);
  }
  double s = np ? median_of(per, np) : NAN;
  free(per);
  return s;
}

int fit_data_init(fit_data *fd, const tubedem_measurement *m, tubedem_error *err)
{
  memset(fd, 0, sizeof *fd);
  fd->m = m;
  fd->n_tests = m->n_tests;
  fd->tests = calloc(m->n_tests, sizeof *fd->tests);
  if (!fd->tests) {
    tubedem_error_set(err, TUBEDEM_E_NOMEM, "out of memory");
    return -1;
  }
  for (size_t i = 0; i < m->n_tests; i++) {
    fit_test *ft = &fd->tests[i];
    ft->t = &m->tests[i];
    tubedem_bend_def_init(&ft->def, sizeof ft->def);
    if (tubedem_bend_def_from_measurement(m, i, 1, &ft->def, err) != TUBEDEM_OK)
      return -1;
    double dmax = -INFINITY;
    for (size_t j = 0; j < ft->t->n; j++)
      if (ft->t->displacement[j] > dmax) {
        dmax = ft->t->displacement[j];
        ft->i_turn = j;
      }
    double path = ft->def.max_travel +
                  (ft->def.unload_travel >= 0 ? ft->def.max_travel - ft->def.unload_travel : 0);
    ft->cap = (size_t)(path / ft->def.sample_travel) + 64;
    fd->n_total += ft->t->n;
  }
  if (m->noise > 0) {
    fd->noise = m->noise;
    fd->noise_from_header = 1;
  } else
    fd->noise = fit_estimate_noise(m);
  return 0;
}

void fit_data_free(fit_data *fd)
{
  free(fd->tests);
  memset(fd, 0, sizeof *fd);
}

/* y at q on a branch with non-decreasing x (n >= 1), clamped at the ends. */
double fit_interp(const double *x, const double *y, size_t n, double q)
{
  if (q <= x[0])
    return y[0];
  if (q >= x[n - 1])
    return y[n - 1];
  size_t lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (x[mid] <= q)
      lo = mid;
    else
      hi = mid;
  }
  double w = x[hi] > x[lo] ? (q - x[lo]) / (x[hi] - x[lo]) : 0.0;
  return y[lo] + w * (y[hi] - y[lo]);
}

/* A simulated curve as two branches of the machine's displacement: loading
 * (x non-decreasing) and unloading (reversed so that x grows). */
/* The rig extensions change only how travel maps to the machine's
 * displacement, never the simulation: runs are made without them and the
 * mapping is applied afterwards (which lets a fit optimise the rig's
 * parameters without new runs). */
static const unsigned RIG_EXTS = (1u << TUBEDEM_EXT_RIG_COMPLIANCE) | (1u << TUBEDEM_EXT_SEATING);

/* A run: travel and force per recorded sample, in caller-provided memory. */
typedef struct raw_run {
  size_t n;
  double *travel, *force;
} raw_run;

static int simulate_raw(const fit_test *ft, const tubedem_model *model, raw_run *r,
                        tubedem_error *err)
{
  tubedem_model m = *model;
  m.extensions &= ~RIG_EXTS;
  tubedem_bend_sample *s = malloc(ft->cap * sizeof *s);
  r->n = 0;
  if (!s)
    return -1;
  size_t n = 0;
  tubedem_status st =
      tubedem_model_bend_run(&m, &ft->def, ft->t->rate, s, ft->cap, &n, NULL, NULL, err);
  if (st == TUBEDEM_OK && n >= 2) {
    for (size_t j = 0; j < n; j++) {
      r->travel[j] = s[j].travel;
      r->force[j] = s[j].force;
    }
    r->n = n;
  }
  free(s);
  return r->n ? 0 : -1;
}

/* Predict test ft's forces from a run, through the model's rig: the
 * loading branch up to the largest travel (displacement made
 * non-decreasing: a rig compliance can make the recorded displacement step
 * back where the force drops fast, where the machine would snap through),
 * the unloading branch after it; below the end of the simulated unloading
 * the plunger has left the tube. work: 4 * cap doubles. */
static void predict_from_run(const raw_run *r, const tubedem_model *model, const fit_test *ft,
                             double *work, double *pred)
{
  const tubedem_measurement_test *t = ft->t;
  double *lx = work, *ly = work + ft->cap, *ux = work + 2 * ft->cap, *uy = work + 3 * ft->cap;
  size_t jt = 0, nl = 0, nu = 0;
  for (size_t j = 0; j < r->n; j++)
    if (r->travel[j] > r->travel[jt])
      jt = j;
  double fmax_ = 0, run = -INFINITY;
  for (size_t j = 0; j <= jt; j++) {
    fmax_ = fmax(fmax_, r->force[j]);
    run = fmax(run, tubedem_model_rig_displacement(model, r->travel[j], r->force[j], fmax_));
    lx[nl] = run;
    ly[nl++] = r->force[j];
  }
  for (size_t k = 0; k <= ft->i_turn && k < t->n; k++)
    pred[k] = fit_interp(lx, ly, nl, t->displacement[k]);
  if (ft->i_turn + 1 >= t->n)
    return;
  run = INFINITY;
  for (size_t j = jt; j < r->n; j++) {
    run = fmin(run, tubedem_model_rig_displacement(model, r->travel[j], r->force[j], fmax_));
    ux[nu] = run;
    uy[nu++] = r->force[j];
  }
  double lowest = ux[nu - 1], end_force = uy[nu - 1] > 0 ? uy[nu - 1] : 0.0;
  for (size_t a = 0, b = nu - 1; a < b; a++, b--) {
    double tx = ux[a], ty = uy[a];
    ux[a] = ux[b];
    uy[a] = uy[b];
    ux[b] = tx;
    uy[b] = ty;
  }
  for (size_t k = ft->i_turn + 1; k < t->n; k++)
    pred[k] = t->displacement[k] < lowest ? end_force : fit_interp(ux, uy, nu, t->displacement[k]);
}

int fit_predict_test(const fit_data *fd, size_t i, const tubedem_model *model, double *pred,
                     tubedem_error *err)
{
  const fit_test *ft = &fd->tests[i];
  double *buf = malloc(6 * ft->cap * sizeof *buf);
  raw_run r = {0, buf, buf + ft->cap};
  int rc = buf ? simulate_raw(ft, model, &r, err) : -1;
  if (rc == 0)
    predict_from_run(&r, model, ft, buf + 2 * ft->cap, pred);
  else
    memset(pred, 0, ft->t->n * sizeof *pred);
  free(buf);
  return rc;
}

/* Tests i and j give the same simulation with this model: the same scene
 * (tests at other rates share it in the accelerated mode, unless the model
 * is rate-dependent). */
static int same_run(const fit_data *fd, size_t i, size_t j, const tubedem_model *model)
{
  const tubedem_bend_def *a = &fd->tests[i].def, *b = &fd->tests[j].def;
  if ((model->extensions & (1u << TUBEDEM_EXT_VISCOELASTIC)) &&
      fd->tests[i].t->rate != fd->tests[j].t->rate)
    return 0;
  return a->span == b->span && a->max_travel == b->max_travel &&
         a->unload_travel == b->unload_travel && a->sample_travel == b->sample_travel &&
         a->tube.length == b->tube.length && a->rate == b->rate &&
         a->unload_stop_at_zero == b->unload_stop_at_zero && fd->tests[i].cap == fd->tests[j].cap;
}

/* Worker processes for one evaluation: TUBEDEM_JOBS, else the online CPUs.
 * Processes, not threads: the world's step may hold OpenMP constructs
 * (barriers) that would bind to a team of ours and couple the simulations
 * of different threads; separate processes cannot interfere, and the
 * results do not depend on their number. */
static int n_jobs(void)
{
  const char *e = getenv("TUBEDEM_JOBS");
  long n = e ? strtol(e, NULL, 10) : sysconf(_SC_NPROCESSORS_ONLN);
  return n < 1 ? 1 : n > 16 ? 16 : (int)n;
}

/* The runs of one evaluation: one per distinct scene, in worker processes,
 * into memory shared with them. */
typedef struct run_set {
  size_t nt;
  long *owner;   /* the test whose run serves test i, -1 if not used */
  size_t *roff;  /* offset of test i's run buffers (its cap) */
  raw_run *runs; /* per owner test */
  double *mem;   /* shared: travel and force buffers, then n per test */
  size_t bytes;
  int mapped;
} run_set;

static void run_set_free(run_set *rs)
{
  if (rs->mapped)
    munmap(rs->mem, rs->bytes);
  else
    free(rs->mem);
  free(rs->owner);
  free(rs->roff);
  free(rs->runs);
  memset(rs, 0, sizeof *rs);
}

/* Returns 0, or -1 if a run failed. */
static int run_set_make(const fit_data *fd, const tubedem_model *model, const int *mask,
                        run_set *rs)
{
  size_t nt = fd->n_tests;
  memset(rs, 0, sizeof *rs);
  rs->nt = nt;
  rs->owner = malloc(nt * sizeof *rs->owner);
  rs->roff = malloc((nt + 1) * sizeof *rs->roff);
  rs->runs = calloc(nt, sizeof *rs->runs);
  size_t *scene = malloc(nt * sizeof *scene), ns = 0;
  rs->roff[0] = 0;
  for (size_t i = 0; i < nt; i++)
    rs->roff[i + 1] = rs->roff[i] + 2 * fd->tests[i].cap;
  for (size_t i = 0; i < nt; i++) {
    rs->owner[i] = -1;
    if (mask && !mask[i])
      continue;
    rs->owner[i] = (long)i;
    for (size_t j = 0; j < i; j++)
      if (rs->owner[j] == (long)j && same_run(fd, i, j, model)) {
        rs->owner[i] = (long)j;
        break;
      }
    if (rs->owner[i] == (long)i)
      scene[ns++] = i;
  }
  rs->bytes = (rs->roff[nt] + nt) * sizeof(double);
  int jobs = n_jobs();
  if ((size_t)jobs > ns)
    jobs = (int)ns;
  void *shm = MAP_FAILED;
  if (jobs > 1)
    shm = mmap(NULL, rs->bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shm != MAP_FAILED) {
    rs->mem = shm;
    rs->mapped = 1;
  } else {
    jobs = 1;
    rs->mem = malloc(rs->bytes);
  }
  double *count = rs->mem + rs->roff[nt]; /* run lengths, as doubles; 0: failed */
  for (size_t i = 0; i < nt; i++) {
    rs->runs[i].travel = rs->mem + rs->roff[i];
    rs->runs[i].force = rs->mem + rs->roff[i] + fd->tests[i].cap;
    count[i] = 0;
  }
  pid_t pids[16];
  int started = 0;
  for (int k = 1; k < jobs; k++) {
    pid_t pid = fork();
    if (pid == 0) {
      for (size_t q = (size_t)k; q < ns; q += (size_t)jobs) {
        raw_run *r = &rs->runs[scene[q]];
        if (simulate_raw(&fd->tests[scene[q]], model, r, NULL) == 0)
          count[scene[q]] = (double)r->n;
      }
      _exit(0);
    }
    if (pid < 0) {
      /* no worker: the parent does this share too */
      for (size_t q = (size_t)k; q < ns; q += (size_t)jobs) {
        raw_run *r = &rs->runs[scene[q]];
        if (simulate_raw(&fd->tests[scene[q]], model, r, NULL) == 0)
          count[scene[q]] = (double)r->n;
      }
      continue;
    }
    pids[started++] = pid;
  }
  for (size_t q = 0; q < ns; q += (size_t)jobs) {
    raw_run *r = &rs->runs[scene[q]];
    if (simulate_raw(&fd->tests[scene[q]], model, r, NULL) == 0)
      count[scene[q]] = (double)r->n;
  }
  for (int k = 0; k < started; k++) {
    int status = 0;
    waitpid(pids[k], &status, 0); /* a worker that died leaves its counts at 0: failed */
  }
  int failed = 0;
  for (size_t q = 0; q < ns; q++) {
    size_t i = scene[q];
    rs->runs[i].n = (size_t)count[i];
    failed |= rs->runs[i].n == 0;
  }
  free(scene);
  return failed ? -1 : 0;
}

/* Residuals of the selected tests from a run set through model's rig. */
static double run_set_residuals(const fit_data *fd, const run_set *rs, const tubedem_model *model,
                                double *resid)
{
  size_t off = 0, maxcap = 0;
  for (size_t i = 0; i < fd->n_tests; i++)
    maxcap = fd->tests[i].cap > maxcap ? fd->tests[i].cap : maxcap;
  double *work = malloc(4 * maxcap * sizeof *work);
  double total = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    const tubedem_measurement_test *t = fd->tests[i].t;
    double *r = resid + off;
    off += t->n;
    if (rs->owner[i] < 0) {
      memset(r, 0, t->n * sizeof *r);
      continue;
    }
    predict_from_run(&rs->runs[rs->owner[i]], model, &fd->tests[i], work, r);
    for (size_t k = 0; k < t->n; k++) {
      r[k] = t->force[k] - r[k];
      total += r[k] * r[k];
    }
  }
  free(work);
  return total;
}

/* The rig parameters (those of the rig extensions in `profile`) that fit a
 * run set best, by NLopt's bounded Nelder-Mead on interpolation alone. */
typedef struct rig_obj {
  const fit_data *fd;
  const run_set *rs;
  tubedem_model m;
  fit_param p[2 * TUBEDEM_EXT_MAX_PARAMS];
  int n;
  double *resid;
} rig_obj;

static double rig_fn(unsigned n, const double *x, double *grad, void *data)
{
  rig_obj *o = data;
  (void)grad;
  tubedem_model m;
  fit_apply(o->p, (int)n, x, &o->m, &m);
  return run_set_residuals(o->fd, o->rs, &m, o->resid);
}

static double profile_rig(const fit_data *fd, const run_set *rs, tubedem_model *model,
                          unsigned profile, double *resid)
{
  rig_obj o;
  o.fd = fd;
  o.rs = rs;
  o.m = *model;
  o.n = 0;
  o.resid = resid;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if (profile & (1u << e))
      o.n += fit_params_extension(e, o.p + o.n);
  double x[2 * TUBEDEM_EXT_MAX_PARAMS], lb[2 * TUBEDEM_EXT_MAX_PARAMS],
      ub[2 * TUBEDEM_EXT_MAX_PARAMS];
  fit_extract(o.p, o.n, model, x);
  for (int k = 0; k < o.n; k++) {
    lb[k] = 0;
    ub[k] = 1;
  }
  nlopt_opt opt = nlopt_create(NLOPT_LN_NELDERMEAD, (unsigned)o.n);
  nlopt_set_lower_bounds(opt, lb);
  nlopt_set_upper_bounds(opt, ub);
  nlopt_set_min_objective(opt, rig_fn, &o);
  nlopt_set_maxeval(opt, 80 * o.n); /* interpolation only: cheap next to one run */
  nlopt_set_xtol_abs1(opt, 1e-5);
  /* an explicit first simplex: NLopt's default step is scaled by x, and
   * from a rig parameter at 0 (its usual start: no rig) the simplex could
   * not leave the bound */
  nlopt_set_initial_step1(opt, 0.1);
  double f = INFINITY;
  nlopt_optimize(opt, x, &f);
  /* and a second start from the middle of the box: the residual is not
   * convex in the rig parameters (a gap against a force scale) */
  double x2[2 * TUBEDEM_EXT_MAX_PARAMS], f2 = INFINITY;
  for (int k = 0; k < o.n; k++)
    x2[k] = 0.5;
  nlopt_optimize(opt, x2, &f2);
  if (f2 < f)
    memcpy(x, x2, (size_t)o.n * sizeof *x);
  nlopt_destroy(opt);
  tubedem_model best;
  fit_apply(o.p, o.n, x, model, &best);
  *model = best;
  return run_set_residuals(fd, rs, model, resid);
}

double fit_residuals(fit_data *fd, const tubedem_model *model, const int *mask, double *resid)
{
  tubedem_model m = *model;
  return fit_residuals_profiled(fd, &m, mask, resid, 0);
}

double fit_residuals_profiled(fit_data *fd, tubedem_model *model, const int *mask, double *resid,
                              unsigned profile)
{
  run_set rs;
  int bad = run_set_make(fd, model, mask, &rs);
  double rss;
  if (bad) {
    /* keep the residuals defined: the measured forces (a zero prediction) */
    size_t off = 0;
    for (size_t i = 0; i < fd->n_tests; i++) {
      memcpy(resid + off, fd->tests[i].t->force, fd->tests[i].t->n * sizeof(double));
      off += fd->tests[i].t->n;
    }
    rss = INFINITY;
  } else if (profile) {
    model->extensions |= profile;
    rss = profile_rig(fd, &rs, model, profile, resid);
  } else
    rss = run_set_residuals(fd, &rs, model, resid);
  run_set_free(&rs);
  fd->evals++;
  return rss;
}

void fit_test_stats(const fit_data *fd, const double *resid, size_t i, double *r2, double *rmse)
{
  size_t off = 0;
  for (size_t k = 0; k < i; k++)
    off += fd->tests[k].t->n;
  const tubedem_measurement_test *t = fd->tests[i].t;
  double mean = 0, ss = 0, st = 0;
  for (size_t k = 0; k < t->n; k++)
    mean += t->force[k];
  mean /= (double)t->n;
  for (size_t k = 0; k < t->n; k++) {
    ss += resid[off + k] * resid[off + k];
    st += (t->force[k] - mean) * (t->force[k] - mean);
  }
  *r2 = st > 0 ? 1.0 - ss / st : NAN;
  *rmse = sqrt(ss / (double)t->n);
}

/* ------------------------------------------------------------------------ */
/* Parameters                                                               */
/* ------------------------------------------------------------------------ */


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
      {-1, 0, 0.15 * kb0, 2.5 * kb0, 1, "kb_N_m", 1.0},
      {-1, 1, 1e-4, 1e4, 1, "p_ov_per_m2", 1.0},
      {-1, 2, 0.1 * d2r, 4.0 * d2r, 0, "theta_b_deg", 1.0 / d2r},
      {-1, 3, 20.0, 250.0, 0, "b", 1.0},
      {-1, 4, 0.05 * d2r, 4.0 * d2r, 0, "theta_b2_deg", 1.0 / d2r},
      {-1, 5, 2e-3, 0.2, 1, "b2_rad", 1.0},
  };
  memcpy(p, base, sizeof base);
  return 6;
}

int fit_params_extension(int ext, fit_param *p)
{
  int n = tubedem_extension_param_count(ext);
  for (int k = 0; k < n; k++) {
    tubedem_extension_param_info pi;
    tubedem_extension_param(ext, k, &pi);
    p[k].ext = ext;
    p[k].which = k;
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
               tubedem_model *out)
{
  *out = *base;
  double dtheta = out->bending.theta_b2 - out->bending.theta_b;
  int have_dtheta = 0;
  for (int k = 0; k < n; k++) {
    double v = fit_value(&p[k], x[k]);
    if (p[k].ext < 0) {
      switch (p[k].which) {
      case 0: out->bending.kb = v; break;
      case 1: out->bending.p_ov = v; break;
      case 2: out->bending.theta_b = v; break;
      case 3: out->bending.b = v; break;
      case 4: dtheta = v; have_dtheta = 1; break;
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

void fit_extract(const fit_param *p, int n, const tubedem_model *m, double *x)
{
  for (int k = 0; k < n; k++) {
    double v;
    if (p[k].ext < 0) {
      const tubedem_bending_params *b = &m->bending;
      const double vals[6] = {b->kb, b->p_ov, b->theta_b, b->b, b->theta_b2 - b->theta_b, b->b2};
      v = vals[p[k].which];
    } else
      v = m->ext[p[k].ext][p[k].which];
    x[k] = to_x(&p[k], v);
  }
}

/* ------------------------------------------------------------------------ */
/* Optimisation                                                             */
/* ------------------------------------------------------------------------ */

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
  tubedem_model best_model; /* with the profiled rig parameters */
} objective;

static double objective_fn(unsigned n, const double *x, double *grad, void *data)
{
  objective *o = data;
  (void)grad; /* derivative-free algorithms only */
  tubedem_model m;
  fit_apply(o->p, (int)n, x, o->base, &m);
  /* TUBEDEM_TRACE=1: each evaluation's wall time and parameters on stderr,
   * for tuning budgets on a new machine */
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  double rss = fit_residuals_profiled(o->fd, &m, o->mask, o->resid, o->profile);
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
  }
  if (o->calls % 10 == 0)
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
  double *lb = malloc((size_t)o->n * sizeof *lb), *ub = malloc((size_t)o->n * sizeof *ub);
  double *step = malloc((size_t)o->n * sizeof *step);
  for (int k = 0; k < o->n; k++) {
    lb[k] = 0;
    ub[k] = 1;
    step[k] = step0;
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
  free(lb);
  free(ub);
  free(step);
  return f;
}

/* The local method, restarted from its result while it still gains and the budget
 * lasts: the simulated objective is not smooth on the finest scales (the
 * buckle's timing moves by whole steps), which can stall a trust region
 * early; a fresh, smaller initial step often gets it going again. */
static double local_run(objective *o, double *x, int maxeval)
{
  long start = o->calls;
  double f = local_once(o, x, maxeval, 0.05); /* 5% of each range: a first guess's error */
  double step = 0.02;
  while (o->calls - start < maxeval - 2 * o->n - 2) {
    double *y = malloc((size_t)o->n * sizeof *y);
    memcpy(y, x, (size_t)o->n * sizeof *y);
    double g = local_once(o, y, maxeval - (int)(o->calls - start), step);
    int gained = g < f * (1.0 - 1e-3);
    if (g < f) {
      f = g;
      memcpy(x, y, (size_t)o->n * sizeof *y);
    }
    free(y);
    if (!gained)
      break;
    step *= 0.5;
  }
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
  o.resid = malloc(fd->n_total * sizeof(double));
  o.best = INFINITY;
  o.what = what;
  o.profile = opt->profile;
  nlopt_srand(opt->seed); /* BOBYQA is deterministic; this pins any randomised method */
  double *best_x = malloc((size_t)n * sizeof *best_x);
  double best_f = INFINITY;
  fit_extract(p, n, model, best_x);
  if (!multistart) {
    best_f = local_run(&o, best_x, opt->local_evals);
  } else {
    /* Starts: the model as given, the ten sets of Table 2 (their baseline
     * parameters), and seeded random points of the box. Each is evaluated
     * once; local runs go from the best few. */
    /* With a rig profiled, also the model as given with kb raised: a rig's
     * compliance in series was absorbed by the fit without it into a softer
     * tube, and from the softer tube a local run rarely climbs back (the
     * profile then finds no compliance worth having). Raising kb by 1.1,
     * 1.25 and 1.5 stands for a rig taking 9, 20 and 33 % of the apparent
     * compliance. */
    static const double kb_raise[3] = {1.1, 1.25, 1.5};
    const int n_raise = opt->profile ? 3 : 0;
    int n_starts = 1 + TUBEDEM_BEND_TABLE2_COUNT + n_raise + opt->starts;
    double *xs = malloc((size_t)n_starts * (size_t)n * sizeof *xs);
    double *fs = malloc((size_t)n_starts * sizeof *fs);
    uint64_t rng = 0x7475626564656dull ^ (uint64_t)opt->seed;
    int ns = 0;
    fit_extract(p, n, model, xs);
    ns = 1;
    for (int r = 0; r < TUBEDEM_BEND_TABLE2_COUNT; r++, ns++) {
      tubedem_bend_def d;
      tubedem_bend_def_init(&d, sizeof d);
      tubedem_bend_def_table2(&d, r);
      tubedem_model m = *model;
      m.bending = d.bending;
      /* Table 2's kb belongs to its own tube: carry over its ratio to the
       * beam estimate instead */
      m.bending.kb *= fit_kb_beam(&fd->tests[0].def) / fit_kb_beam(&d);
      fit_extract(p, n, &m, xs + (size_t)ns * (size_t)n);
    }
    for (int r = 0; r < n_raise; r++, ns++) {
      tubedem_model m = *model;
      m.bending.kb *= kb_raise[r];
      fit_extract(p, n, &m, xs + (size_t)ns * (size_t)n);
    }
    for (int r = 0; r < opt->starts; r++, ns++)
      for (int k = 0; k < n; k++)
        xs[(size_t)ns * (size_t)n + (size_t)k] = cli_rng_uniform(&rng);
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
  tubedem_model out;
  fit_apply(p, n, best_x, model, &out);
  if (opt->profile && isfinite(o.best)) {
    out = o.best_model; /* its rig parameters came from inside the evaluations */
    best_f = o.best;
  }
  *model = out;
  free(best_x);
  free(o.resid);
  return best_f;
}

/* Eigen-decomposition of a symmetric n x n matrix by cyclic Jacobi
 * rotations (n is at most a dozen here): a in, eigenvalues w, vectors v
 * (columns). */
static void jacobi_eigen(int n, double *a, double *w, double *v)
{
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      v[i * n + j] = i == j;
  for (int sweep = 0; sweep < 100; sweep++) {
    double off = 0;
    for (int i = 0; i < n; i++)
      for (int j = i + 1; j < n; j++)
        off += a[i * n + j] * a[i * n + j];
    if (off < 1e-30)
      break;
    for (int p = 0; p < n; p++)
      for (int q = p + 1; q < n; q++) {
        double apq = a[p * n + q];
        if (fabs(apq) < 1e-300)
          continue;
        double theta = 0.5 * (a[q * n + q] - a[p * n + p]) / apq;
        double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; k++) {
          double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; k++) {
          double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        for (int k = 0; k < n; k++) {
          double vkp = v[k * n + p], vkq = v[k * n + q];
          v[k * n + p] = c * vkp - s * vkq;
          v[k * n + q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < n; i++)
    w[i] = a[i * n + i];
}

int fit_uncertainty(fit_data *fd, const fit_param *p, int n, const tubedem_model *model,
                    const int *mask, double *value, double *sd, double *corr)
{
  size_t N = fd->n_total, used = 0;
  for (size_t i = 0; i < fd->n_tests; i++)
    if (!mask || mask[i])
      used += fd->tests[i].t->n;
  double *x0 = malloc((size_t)n * sizeof *x0);
  double *r0 = malloc(N * sizeof *r0);
  double *J = malloc(N * (size_t)n * sizeof *J);
  fit_extract(p, n, model, x0);
  double rss = fit_residuals(fd, model, mask, r0);
  int rc = isfinite(rss) ? 0 : -1;
  /* Forward differences of the residuals in x (each range mapped to [0, 1]):
   * a step of 2e-3 of a range changes the curve far more than round-off and
   * keeps the linearisation local. */
  const double h = 2e-3;
  for (int k = 0; k < n && rc == 0; k++) {
    double *x = malloc((size_t)n * sizeof *x);
    memcpy(x, x0, (size_t)n * sizeof *x);
    double hk = x0[k] + h <= 1.0 ? h : -h;
    x[k] += hk;
    tubedem_model m;
    fit_apply(p, n, x, model, &m);
    double *rk = malloc(N * sizeof *rk);
    if (!isfinite(fit_residuals(fd, &m, mask, rk)))
      rc = -1;
    /* d(prediction)/dx = -d(residual)/dx; the sign cancels in J^T J */
    for (size_t i = 0; i < N; i++)
      J[i * (size_t)n + (size_t)k] = (rk[i] - r0[i]) / hk;
    free(rk);
    free(x);
  }
  /* A = J^T J; covariance of x = s^2 A^-1, s^2 = RSS / (N - n) */
  double *A = calloc((size_t)n * (size_t)n, sizeof *A);
  double *w = malloc((size_t)n * sizeof *w), *V = malloc((size_t)n * (size_t)n * sizeof *V);
  double *C = calloc((size_t)n * (size_t)n, sizeof *C);
  for (size_t i = 0; i < N; i++)
    for (int a = 0; a < n; a++)
      for (int b = 0; b < n; b++)
        A[a * n + b] += J[i * (size_t)n + (size_t)a] * J[i * (size_t)n + (size_t)b];
  jacobi_eigen(n, A, w, V);
  double wmax = 0;
  for (int k = 0; k < n; k++)
    wmax = fmax(wmax, w[k]);
  double s2 = used > (size_t)n ? rss / (double)(used - (size_t)n) : NAN;
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      double acc = 0;
      for (int k = 0; k < n; k++) {
        /* a direction the data do not constrain gets a huge, not a small,
         * variance: its eigenvalue is floored, never dropped */
        double wk = fmax(w[k], 1e-14 * wmax + 1e-300);
        acc += V[a * n + k] * V[b * n + k] / wk;
      }
      C[a * n + b] = s2 * acc;
    }
  /* reported values: v = T dx, T diagonal (dv/dx) except theta_b2 =
   * theta_b + dtheta */
  double *T = calloc((size_t)n * (size_t)n, sizeof *T);
  int ib = -1;
  for (int k = 0; k < n; k++)
    if (p[k].ext < 0 && p[k].which == 2)
      ib = k;
  for (int k = 0; k < n; k++) {
    double v = fit_value(&p[k], x0[k]);
    double dvdx = p[k].log_scale ? v * log(p[k].hi / p[k].lo) : p[k].hi - p[k].lo;
    T[k * n + k] = dvdx * p[k].to_file;
    value[k] = v * p[k].to_file;
    if (p[k].ext < 0 && p[k].which == 4 && ib >= 0) {
      double vb = fit_value(&p[ib], x0[ib]);
      double db = p[ib].hi - p[ib].lo;
      T[k * n + ib] = db * p[k].to_file;
      value[k] = (v + vb) * p[k].to_file;
    }
  }
  double *CV = calloc((size_t)n * (size_t)n, sizeof *CV);
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      double acc = 0;
      for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
          acc += T[a * n + i] * C[i * n + j] * T[b * n + j];
      CV[a * n + b] = acc;
    }
  for (int a = 0; a < n; a++)
    sd[a] = sqrt(fmax(CV[a * n + a], 0.0));
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++)
      corr[a * n + b] = sd[a] > 0 && sd[b] > 0 ? CV[a * n + b] / (sd[a] * sd[b]) : NAN;
  free(x0);
  free(r0);
  free(J);
  free(A);
  free(w);
  free(V);
  free(C);
  free(T);
  free(CV);
  return rc;
}

/* ------------------------------------------------------------------------ */
/* JSON                                                                     */
/* ------------------------------------------------------------------------ */

