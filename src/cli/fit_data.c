/*
 * The data a fit works on, and what the model predicts of it: the measured
 * tests prepared as bending tests, their preload and peak, simulated runs
 * (in worker processes, one per distinct scene), predictions through the
 * rig on the measured displacements, and residuals, with per-test specimen
 * factors and the rig's parameters fitted inside each evaluation.
 */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlopt.h>

#include "cli.h"
#include "fit.h"

/* ------------------------------------------------------------------------ */
/* Data                                                                     */
/* ------------------------------------------------------------------------ */

/* The force the machine was zeroed under: the median of the samples at the
 * test's smallest displacements (those within 0.2% of its largest one, at
 * most ten), kept when it stands out of the noise by three deviations. */
static double preload_of(const tubedem_measurement_test *t, size_t i_turn, double sigma)
{
  double dmax = t->displacement[i_turn], v[10];
  int n = 0;
  for (size_t k = 0; k <= i_turn && n < 10; k++)
    if (t->displacement[k] <= 0.002 * dmax)
      v[n++] = t->force[k];
  if (!n)
    return 0;
  for (int a = 1; a < n; a++)
    for (int b = a; b > 0 && v[b - 1] > v[b]; b--) {
      double x = v[b];
      v[b] = v[b - 1];
      v[b - 1] = x;
    }
  double f0 = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return f0 > 3.0 * sigma ? f0 : 0.0;
}

int fit_data_init(fit_data *fd, const tubedem_measurement *m, tubedem_error *err)
{
  memset(fd, 0, sizeof *fd);
  fd->m = m;
  fd->n_tests = m->n_tests;
  fd->tests = cli_calloc(m->n_tests, sizeof *fd->tests);
  if (!fd->tests) {
    tubedem_error_set(err, TUBEDEM_E_NOMEM, "out of memory");
    return -1;
  }
  fit_noise_estimate(m, &fd->noise);
  fd->noise_sd = fd->noise.sigma;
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
    for (size_t j = 0; j <= ft->i_turn; j++)
      if (ft->t->force[j] > ft->peak) {
        ft->peak = ft->t->force[j];
        ft->i_peak = j;
      }
    /* the file's preload_N column when it has one, else read off the data */
    ft->preload = isfinite(ft->t->preload) ? ft->t->preload
                                           : preload_of(ft->t, ft->i_turn, fd->noise_sd);
    double path = ft->def.max_travel +
                  (ft->def.unload_travel >= 0 ? ft->def.max_travel - ft->def.unload_travel : 0);
    double cap = path / ft->def.sample_travel + 64;
    if (!(cap < 1e8)) {
      tubedem_error_set(err, TUBEDEM_E_INVALID,
                        "test '%s': %.3g samples of the simulated curve: expected fewer than "
                        "1e8",
                        ft->t->name, cap);
      return -1;
    }
    ft->cap = (size_t)cap;
    fd->n_total += ft->t->n;
  }
  return 0;
}

void fit_data_free(fit_data *fd)
{
  free(fd->tests);
  memset(fd, 0, sizeof *fd);
}

size_t fit_offset(const fit_data *fd, size_t i)
{
  size_t off = 0;
  for (size_t k = 0; k < i; k++)
    off += fd->tests[k].t->n;
  return off;
}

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

void fit_specimen(const tubedem_model *family, const fit_factor *f, tubedem_model *specimen)
{
  *specimen = *family;
  if (!f || (f->k == 1.0 && f->t == 1.0))
    return;
  specimen->bending.kb *= f->k;
  specimen->bending.theta_b *= f->t;
  specimen->bending.theta_b2 *= f->t;
  /* a specimen's strength scales with its stiffness times its angles: the
   * yield moment with k t, the fracture angle with t */
  const int y = TUBEDEM_EXT_PRE_PEAK_YIELD, fr = TUBEDEM_EXT_FRACTURE;
  if (specimen->extensions & (1u << y)) {
    tubedem_extension_param_info pi;
    tubedem_extension_param(y, 0, &pi);
    specimen->ext[y][0] = fmin(fmax(specimen->ext[y][0] * f->k * f->t, pi.lo), pi.hi);
  }
  if (specimen->extensions & (1u << fr)) {
    tubedem_extension_param_info pi;
    tubedem_extension_param(fr, 0, &pi);
    specimen->ext[fr][0] = fmin(fmax(specimen->ext[fr][0] * f->t, pi.lo), pi.hi);
  }
}

/* ------------------------------------------------------------------------ */
/* Runs                                                                     */
/* ------------------------------------------------------------------------ */

/* A run: travel and force per recorded sample, in caller-provided memory.
 * The rig extensions change only how travel maps to the machine's
 * displacement, never the simulation: runs are made without them and the
 * mapping is applied afterwards, which lets a fit optimise the rig's
 * parameters without new runs. */
typedef struct raw_run {
  size_t n;
  double *travel, *force;
} raw_run;

static int simulate_raw(const fit_test *ft, const tubedem_model *model, raw_run *r,
                        tubedem_error *err)
{
  tubedem_model m = *model;
  m.extensions &= ~FIT_RIG_EXTS;
  tubedem_bend_sample *s = cli_malloc(ft->cap * sizeof *s);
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
 * the plunger has left the tube. A preload shifts the branches so that the
 * model's curve passes through it at zero displacement: the machine was
 * zeroed under that force. work: 4 * cap doubles. */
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
  double shift = 0;
  if (ft->preload > 0) {
    size_t j = 0;
    while (j + 1 < nl && ly[j + 1] < ft->preload)
      j++;
    if (j + 1 < nl && ly[j + 1] > ly[j])
      shift = lx[j] + (ft->preload - ly[j]) / (ly[j + 1] - ly[j]) * (lx[j + 1] - lx[j]);
    else
      shift = lx[j];
  }
  for (size_t j = 0; j < nl; j++)
    lx[j] -= shift;
  for (size_t k = 0; k <= ft->i_turn && k < t->n; k++)
    pred[k] = fit_interp(lx, ly, nl, t->displacement[k]);
  if (ft->i_turn + 1 >= t->n)
    return;
  run = INFINITY;
  for (size_t j = jt; j < r->n; j++) {
    run = fmin(run, tubedem_model_rig_displacement(model, r->travel[j], r->force[j], fmax_));
    ux[nu] = run - shift;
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
  double *buf = cli_malloc(6 * ft->cap * sizeof *buf);
  raw_run r = {0, buf, buf ? buf + ft->cap : NULL};
  int rc = buf ? simulate_raw(ft, model, &r, err) : -1;
  if (rc == 0)
    predict_from_run(&r, model, ft, buf + 2 * ft->cap, pred);
  else
    memset(pred, 0, ft->t->n * sizeof *pred);
  free(buf);
  return rc;
}

/* Tests i and j give the same simulation: the same scene and the same
 * specimen (tests at other rates share a run in the accelerated mode,
 * unless the model is rate-dependent). */
static int same_run(const fit_data *fd, size_t i, size_t j, const tubedem_model *mi,
                    const tubedem_model *mj)
{
  const tubedem_bend_def *a = &fd->tests[i].def, *b = &fd->tests[j].def;
  if ((mi->extensions & (1u << TUBEDEM_EXT_VISCOELASTIC)) &&
      fd->tests[i].t->rate != fd->tests[j].t->rate)
    return 0;
  if (memcmp(&mi->bending, &mj->bending, sizeof mi->bending) != 0 ||
      mi->extensions != mj->extensions || memcmp(mi->ext, mj->ext, sizeof mi->ext) != 0)
    return 0;
  return a->span == b->span && a->max_travel == b->max_travel &&
         a->unload_travel == b->unload_travel && a->sample_travel == b->sample_travel &&
         a->tube.length == b->tube.length && a->rate == b->rate &&
         a->tube.outer_diameter == b->tube.outer_diameter && a->tube.wall == b->tube.wall &&
         a->tube.youngs_modulus == b->tube.youngs_modulus &&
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

/* The runs of one evaluation: one per distinct scene and specimen, in
 * worker processes, into memory shared with them. */
typedef struct run_set {
  size_t nt;
  long *owner;           /* the test whose run serves test i, -1 if not used */
  size_t *roff;          /* offset of test i's run buffers (its cap) */
  raw_run *runs;         /* per owner test */
  tubedem_model *models; /* per test: its specimen */
  double *mem;           /* shared: travel and force buffers, then n per test */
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
  free(rs->models);
  memset(rs, 0, sizeof *rs);
}

static void run_share(const fit_data *fd, run_set *rs, const size_t *scene, size_t ns, size_t k,
                      size_t jobs, double *count)
{
  for (size_t q = k; q < ns; q += jobs) {
    size_t i = scene[q];
    raw_run *r = &rs->runs[i];
    if (simulate_raw(&fd->tests[i], &rs->models[i], r, NULL) == 0)
      count[i] = (double)r->n;
  }
}

/* Returns 0, or -1 if a run failed (or memory ran out). */
static int run_set_make(const fit_data *fd, const tubedem_model *model, const fit_factor *factors,
                        const int *mask, run_set *rs)
{
  size_t nt = fd->n_tests;
  memset(rs, 0, sizeof *rs);
  rs->nt = nt;
  rs->owner = cli_malloc(nt * sizeof *rs->owner);
  rs->roff = cli_malloc((nt + 1) * sizeof *rs->roff);
  rs->runs = cli_calloc(nt, sizeof *rs->runs);
  rs->models = cli_malloc(nt * sizeof *rs->models);
  size_t *scene = cli_malloc(nt * sizeof *scene), ns = 0;
  if (!rs->owner || !rs->roff || !rs->runs || !rs->models || !scene) {
    free(scene);
    return -1;
  }
  rs->roff[0] = 0;
  for (size_t i = 0; i < nt; i++) {
    rs->roff[i + 1] = rs->roff[i] + 2 * fd->tests[i].cap;
    fit_specimen(model, factors ? &factors[i] : NULL, &rs->models[i]);
  }
  for (size_t i = 0; i < nt; i++) {
    rs->owner[i] = -1;
    if (mask && !mask[i])
      continue;
    rs->owner[i] = (long)i;
    for (size_t j = 0; j < i; j++)
      if (rs->owner[j] == (long)j && same_run(fd, i, j, &rs->models[i], &rs->models[j])) {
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
    rs->mem = cli_malloc(rs->bytes);
    if (!rs->mem) {
      free(scene);
      return -1;
    }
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
      run_share(fd, rs, scene, ns, (size_t)k, (size_t)jobs, count);
      _exit(0);
    }
    if (pid < 0) /* no worker: the parent does this share too */
      run_share(fd, rs, scene, ns, (size_t)k, (size_t)jobs, count);
    else
      pids[started++] = pid;
  }
  run_share(fd, rs, scene, ns, 0, (size_t)jobs, count);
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

/* Residuals of the selected tests from a run set through the model's rig
 * (the rig is the family's: shared by every specimen). */
static double run_set_residuals(const fit_data *fd, const run_set *rs, const tubedem_model *model,
                                double *resid)
{
  size_t off = 0, maxcap = 0;
  for (size_t i = 0; i < fd->n_tests; i++)
    maxcap = fd->tests[i].cap > maxcap ? fd->tests[i].cap : maxcap;
  double *work = cli_malloc(4 * maxcap * sizeof *work);
  if (!work)
    return INFINITY;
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
  fit_apply(o->p, (int)n, x, &o->m, &m, NULL);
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
  fit_extract(o.p, o.n, model, NULL, x);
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
  fit_apply(o.p, o.n, x, model, &best, NULL);
  *model = best;
  return run_set_residuals(fd, rs, model, resid);
}

double fit_residuals_ex(fit_data *fd, tubedem_model *model, const fit_factor *factors,
                        const int *mask, double *resid, unsigned profile)
{
  run_set rs;
  int bad = run_set_make(fd, model, factors, mask, &rs);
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

double fit_residuals(fit_data *fd, const tubedem_model *model, const int *mask, double *resid)
{
  tubedem_model m = *model;
  return fit_residuals_ex(fd, &m, NULL, mask, resid, 0);
}

double fit_residuals_profiled(fit_data *fd, tubedem_model *model, const int *mask, double *resid,
                              unsigned profile)
{
  return fit_residuals_ex(fd, model, NULL, mask, resid, profile);
}

void fit_test_stats(const fit_data *fd, const double *resid, size_t i, size_t upto, double *r2,
                    double *rmse)
{
  size_t off = fit_offset(fd, i);
  const tubedem_measurement_test *t = fd->tests[i].t;
  size_t n = upto && upto < t->n ? upto : t->n;
  double mean = 0, ss = 0, st = 0;
  for (size_t k = 0; k < n; k++)
    mean += t->force[k];
  mean /= (double)n;
  for (size_t k = 0; k < n; k++) {
    ss += resid[off + k] * resid[off + k];
    st += (t->force[k] - mean) * (t->force[k] - mean);
  }
  *r2 = st > 0 ? 1.0 - ss / st : NAN;
  *rmse = sqrt(ss / (double)n);
}
