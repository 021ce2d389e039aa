/*
 * tubedem diagnose: baseline fit, residuals per test and phase against the
 * noise, candidate extensions fitted in turn and compared by BIC and by
 * held-out prediction, the cause(s) named, the extended model saved, the
 * gain measured, a JSON report and gnuplot plots.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "fit.h"


static const char *const diag_help =
    "usage: tubedem diagnose FILE [OPTIONS]\n"
    "\n"
    "1. Fit the paper's six parameters to every test (as 'tubedem fit').\n"
    "2. Residuals per test and per phase (pre-peak, peak, post-buckling,\n"
    "   unloading) against the noise: noise_N from the header, else estimated\n"
    "   from the data's second differences. A phase is 'systematic' when its\n"
    "   residuals exceed the noise with z > 3 (chi-square) and by 20%.\n"
    "3. Candidate extensions, each fitted with the six: rig_compliance, seating,\n"
    "   plastic_hinge (needs unloading), viscoelastic (needs two rates),\n"
    "   pre_peak_yield, support_friction, plastic_denting. Compared by BIC and\n"
    "   by held-out prediction (fit one span, predict the other; one rate the\n"
    "   other, or alternate tests, when there is one span).\n"
    "4. A cause is named when its BIC is lower by more than 10 and its\n"
    "   held-out RMSE lower by more than 3%; the best such one. With\n"
    "   --max-causes 2, a second when adding it to the first (refitted with the\n"
    "   same extra budget) passes the same tests again. Else: none.\n"
    "5. The extended model (or the baseline) is written as a model file.\n"
    "\n"
    "  -o, --output FILE  model file. Default: FILE.diagnosed.model\n"
    "  --json FILE        JSON report (causes, baseline, extended, parameters, ...)\n"
    "  --plots DIR        PNG plots by gnuplot: DIR/curves.png, DIR/residuals.png\n"
    "  --only IDS         comma-separated candidates to try (default: all)\n"
    "  --max-causes N     1 or 2 causes at most. Default 1 (see docs/diagnose.md)\n"
    "  --seed N           seed of the random starts. Default 1\n"
    "  --starts N         random starts of the baseline fit. Default 4\n"
    "  --evals N          evaluations per local run of the baseline. Default 120\n"
    "  --ext-evals N      evaluations per candidate fit. Default 60\n"
    "  --heldout-evals N  evaluations per held-out fit. Default 40\n"
    "  --locals N         local runs of the baseline fit. Default 2\n"
    "  --quiet            no progress on stderr\n"
    "  -h, --help         this help\n";

/* the rig extensions: fitted inside each evaluation (they change no run) */
static const unsigned RIG = (1u << TUBEDEM_EXT_RIG_COMPLIANCE) | (1u << TUBEDEM_EXT_SEATING);

enum { PH_PRE, PH_PEAK, PH_POST, PH_UNLOAD, PH_COUNT };
static const char *const phase_names[PH_COUNT] = {"pre-peak", "peak", "post-buckling",
                                                  "unloading"};

typedef struct phase_stat {
  size_t n;
  double bias, rms, z_bias, z_chi;
  int systematic;
} phase_stat;

typedef struct candidate {
  int ext;
  int tried;
  const char *skipped; /* why not tried */
  tubedem_model model;
  double rss, bic, dbic, heldout;
  int k;
} candidate;

/* Phase of every sample of test i: loading up to the largest displacement;
 * the peak is the stretch around the largest loading force where the force
 * stays within 10% of it. */
static void phases_of(const fit_data *fd, size_t i, int *ph)
{
  const tubedem_measurement_test *t = fd->tests[i].t;
  size_t it = fd->tests[i].i_turn, ip = 0;
  for (size_t k = 0; k <= it; k++)
    if (t->force[k] > t->force[ip])
      ip = k;
  double thr = 0.9 * t->force[ip];
  size_t a = ip, b = ip;
  while (a > 0 && t->force[a - 1] >= thr)
    a--;
  while (b < it && t->force[b + 1] >= thr)
    b++;
  for (size_t k = 0; k < t->n; k++)
    ph[k] = k > it ? PH_UNLOAD : k < a ? PH_PRE : k <= b ? PH_PEAK : PH_POST;
}

static void phase_stats(const double *r, const int *ph, size_t n, double sigma, phase_stat *out)
{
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
    /* Under pure noise of deviation sigma: the mean is N(0, sigma^2 / n) and
     * sum r^2 / sigma^2 is chi-square with n degrees of freedom (mean n,
     * variance 2n). */
    s->z_bias = s->bias / (sigma / sqrt(nn));
    s->z_chi = (ss[p] / (sigma * sigma) - nn) / sqrt(2.0 * nn);
    s->systematic = s->z_chi > 3.0 && s->rms > 1.2 * sigma;
  }
}

static double bic_of(double rss, size_t n, int k)
{
  /* Gaussian errors of unknown variance: -2 ln L = n ln(RSS / n) + const */
  return (double)n * log(rss / (double)n) + (double)k * log((double)n);
}

/* Held-out groups: by span when there are two or more, else by rate, else
 * alternate tests; 0 groups when there is one test. */
static int heldout_groups(const tubedem_measurement *m, int *group, const char **scheme)
{
  double vals[64];
  int nv = 0;
  for (int pass = 0; pass < 2; pass++) {
    nv = 0;
    for (size_t i = 0; i < m->n_tests; i++) {
      double v = pass == 0 ? m->tests[i].span : m->tests[i].rate;
      int g = -1;
      for (int k = 0; k < nv; k++)
        if (fabs(vals[k] - v) < 1e-9)
          g = k;
      if (g < 0 && nv < 64)
        vals[g = nv++] = v;
      group[i] = g;
    }
    if (nv >= 2) {
      *scheme = pass == 0 ? "by span: fit the other spans, predict this one"
                          : "by rate: fit the other rates, predict this one";
      return nv;
    }
  }
  if (m->n_tests < 2)
    return 0;
  for (size_t i = 0; i < m->n_tests; i++)
    group[i] = (int)(i % 2);
  *scheme = "alternate tests (one span, one rate)";
  return 2;
}

/* Held-out RMSE of a model form (parameters p from `fitted`): for each
 * group, refit on the others from `fitted` and predict the group. */
static double heldout_rmse(fit_data *fd, const fit_param *p, int n, const tubedem_model *fitted,
                           const int *group, int ng, const fit_options *base_opt,
                           const char *what)
{
  if (ng < 2)
    return NAN;
  int *mask = malloc(fd->n_tests * sizeof *mask), *pmask = malloc(fd->n_tests * sizeof *pmask);
  double *r = malloc(fd->n_total * sizeof *r);
  double total = 0;
  for (int g = 0; g < ng; g++) {
    for (size_t i = 0; i < fd->n_tests; i++) {
      mask[i] = group[i] != g;
      pmask[i] = group[i] == g;
    }
    tubedem_model m = *fitted;
    fit_options o = *base_opt;
    o.mask = mask;
    o.profile = fitted->extensions & RIG;
    char label[96];
    snprintf(label, sizeof label, "%s, held-out group %d", what, g + 1);
    fit_run(fd, p, n, &m, &o, 0, label);
    double rss = fit_residuals(fd, &m, pmask, r);
    total += rss;
  }
  free(mask);
  free(pmask);
  free(r);
  return sqrt(total / (double)fd->n_total);
}

static void overall_r2(const fit_data *fd, double rss, double *r2)
{
  double st = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    const tubedem_measurement_test *t = fd->tests[i].t;
    double mean = 0;
    for (size_t k = 0; k < t->n; k++)
      mean += t->force[k];
    mean /= (double)t->n;
    for (size_t k = 0; k < t->n; k++)
      st += (t->force[k] - mean) * (t->force[k] - mean);
  }
  *r2 = 1.0 - rss / st;
}

/* Parameters of a model form: the six, then each enabled extension's. */
static int form_params(const fit_data *fd, unsigned exts, fit_param *p)
{
  int n = fit_params_baseline(fd, p);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if (exts & (1u << e))
      n += fit_params_extension(e, p + n);
  return n;
}

/* Fit a model form from `from`: the new (fresh) extensions' first
 * parameter tried at three points of its range (their other parameters at
 * a middle value), the new parameters alone fitted from the best of these,
 * then all. The rig extensions' parameters are fitted inside every
 * evaluation instead (they change no run). */
static double fit_form(fit_data *fd, unsigned exts, const tubedem_model *from, unsigned fresh,
                       const fit_options *opt, tubedem_model *out, const char *what)
{
  fit_param p[FIT_MAX_PARAMS];
  int n = form_params(fd, exts & ~RIG, p);
  fit_options o = *opt;
  o.profile = exts & RIG;
  tubedem_model best = *from;
  best.extensions |= exts;
  unsigned sim_fresh = fresh & ~RIG;
  if (sim_fresh) {
    double best_rss = INFINITY;
    double *r = malloc(fd->n_total * sizeof *r);
    static const double grid[3] = {0.1, 0.35, 0.7};
    for (int gi = 0; gi < 3; gi++) {
      tubedem_model m = *from;
      m.extensions |= exts;
      for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
        if (!(sim_fresh & (1u << e)))
          continue;
        fit_param q[TUBEDEM_EXT_MAX_PARAMS];
        int nq = fit_params_extension(e, q);
        m.ext[e][0] = fit_value(&q[0], grid[gi]);
        for (int k = 1; k < nq; k++)
          m.ext[e][k] = fit_value(&q[k], 0.5);
      }
      double rss = fit_residuals_profiled(fd, &m, o.mask, r, o.profile);
      if (rss < best_rss) {
        best_rss = rss;
        best = m;
      }
    }
    free(r);
    fit_param q[FIT_MAX_PARAMS];
    int nq = 0;
    for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
      if (sim_fresh & (1u << e))
        nq += fit_params_extension(e, q + nq);
    fit_options o1 = o;
    o1.local_evals = 8 * nq + 8;
    fit_run(fd, q, nq, &best, &o1, 0, what);
  }
  /* A rig extension shifts the whole curve, which the baseline had bent its
   * six parameters to absorb: their best values with the rig may lie far
   * from the baseline's, so the Table 2 starts are scored again (cheap next
   * to the local run) besides the baseline optimum. */
  double rss = fit_run(fd, p, n, &best, &o, (fresh & RIG) != 0, what);
  *out = best;
  return rss;
}

/* The named causes' parameters that sit on a bound of their fitting range
 * (within a millionth of the range, or of the bound itself on a log scale):
 * a fit that wanted to go further may be using the extension for an effect
 * it does not describe. */
typedef struct bound_hit {
  int e, k, upper;
  tubedem_extension_param_info pi;
} bound_hit;

static int bounds_hit(const tubedem_model *m, unsigned named, bound_hit *hit)
{
  int n = 0;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(named & (1u << e)))
      continue;
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      if (tubedem_extension_param(e, k, &pi) != TUBEDEM_OK)
        continue;
      double v = m->ext[e][k];
      double tol_hi = 1e-6 * (pi.log_scale ? pi.hi : pi.hi - pi.lo);
      double tol_lo = 1e-6 * (pi.log_scale ? pi.lo : pi.hi - pi.lo);
      int upper = v >= pi.hi - tol_hi;
      if (upper || v <= pi.lo + tol_lo)
        hit[n++] = (bound_hit){e, k, upper, pi};
    }
  }
  return n;
}

static void print_params(FILE *f, const tubedem_model *m)
{
  const double deg = 180.0 / 3.14159265358979323846;
  fprintf(f, "    kb = %.5g N/m, p_ov = %.4g 1/m^2, theta_b = %.4g deg, b = %.4g, theta_b2 = %.4g "
             "deg, b2 = %.4g rad\n",
          m->bending.kb, m->bending.p_ov, m->bending.theta_b * deg, m->bending.b,
          m->bending.theta_b2 * deg, m->bending.b2);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(m->extensions & (1u << e)))
      continue;
    fprintf(f, "    %s:", tubedem_extension_name(e));
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      fprintf(f, " %s = %.4g", pi.key, m->ext[e][k] / pi.to_si);
    }
    fprintf(f, "\n");
  }
}

static void json_model(FILE *f, const tubedem_model *m, const char *indent)
{
  const double deg = 180.0 / 3.14159265358979323846;
  fprintf(f, "{\n%s  \"kb_N_m\": ", indent);
  json_number(f, m->bending.kb);
  fprintf(f, ",\n%s  \"p_ov_per_m2\": ", indent);
  json_number(f, m->bending.p_ov);
  fprintf(f, ",\n%s  \"theta_b_deg\": ", indent);
  json_number(f, m->bending.theta_b * deg);
  fprintf(f, ",\n%s  \"b\": ", indent);
  json_number(f, m->bending.b);
  fprintf(f, ",\n%s  \"theta_b2_deg\": ", indent);
  json_number(f, m->bending.theta_b2 * deg);
  fprintf(f, ",\n%s  \"b2_rad\": ", indent);
  json_number(f, m->bending.b2);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(m->extensions & (1u << e)))
      continue;
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      fprintf(f, ",\n%s  \"%s.%s\": ", indent, tubedem_extension_name(e), pi.key);
      json_number(f, m->ext[e][k] / pi.to_si);
    }
  }
  fprintf(f, "\n%s}", indent);
}

static int plots(const char *dir, fit_data *fd, const double *rb, const double *re,
                 const char *ext_label)
{
  if (strchr(dir, '\'') || strchr(dir, '"')) {
    fprintf(stderr, "tubedem diagnose: --plots directory with a quote: not supported\n");
    return -1;
  }
  mkdir(dir, 0777);
  char path[4096];
  snprintf(path, sizeof path, "%s/diagnose.dat", dir);
  FILE *f = fopen(path, "w");
  if (!f) {
    fprintf(stderr, "tubedem diagnose: cannot write %s\n", path);
    return -1;
  }
  size_t off = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    const tubedem_measurement_test *t = fd->tests[i].t;
    fprintf(f, "# test %s\n", t->name);
    for (size_t k = 0; k < t->n; k++)
      fprintf(f, "%.6g %.6g %.6g %.6g %.6g %.6g\n", t->displacement[k] * 1e3, t->force[k],
              t->force[k] - rb[off + k], t->force[k] - re[off + k], rb[off + k], re[off + k]);
    fprintf(f, "\n\n");
    off += t->n;
  }
  fclose(f);
  snprintf(path, sizeof path, "%s/diagnose.gp", dir);
  f = fopen(path, "w");
  if (!f)
    return -1;
  int nt = (int)fd->n_tests;
  int cols = nt > 1 ? 2 : 1, rows = (nt + cols - 1) / cols;
  fprintf(f, "set terminal pngcairo size %d,%d font 'sans,10'\n", 600 * cols, 380 * rows);
  fprintf(f, "set termoption noenhanced\n"); /* test names hold underscores */
  fprintf(f, "set output '%s/curves.png'\nset multiplot layout %d,%d\n", dir, rows, cols);
  fprintf(f, "set xlabel 'displacement (mm)'\nset ylabel 'force (N)'\nset key top right\n");
  for (int i = 0; i < nt; i++)
    fprintf(f,
            "set title '%s: span %.0f mm, %.3g mm/s'\n"
            "plot '%s/diagnose.dat' index %d using 1:2 with points pt 7 ps 0.3 lc rgb '#888888' "
            "title 'measured', '' index %d using 1:3 with lines lw 2 lc rgb '#d62728' title "
            "'baseline', '' index %d using 1:4 with lines lw 2 dt 2 lc rgb '#1f77b4' title '%s'\n",
            fd->tests[i].t->name, fd->tests[i].t->span * 1e3, fd->tests[i].t->rate * 1e3, dir, i,
            i, i, ext_label);
  fprintf(f, "unset multiplot\n");
  fprintf(f, "set output '%s/residuals.png'\nset multiplot layout %d,%d\n", dir, rows, cols);
  fprintf(f, "set ylabel 'measured - model (N)'\n");
  for (int i = 0; i < nt; i++)
    fprintf(f,
            "set title '%s: residuals'\n"
            "plot '%s/diagnose.dat' index %d using 1:5 with points pt 7 ps 0.3 lc rgb '#d62728' "
            "title 'baseline', '' index %d using 1:6 with points pt 7 ps 0.3 lc rgb '#1f77b4' "
            "title '%s', 0 with lines lc rgb 'black' notitle\n",
            fd->tests[i].t->name, dir, i, i, ext_label);
  fprintf(f, "unset multiplot\n");
  fclose(f);
  char cmd[4200];
  snprintf(cmd, sizeof cmd, "gnuplot '%s'", path);
  if (system(cmd) != 0) {
    fprintf(stderr, "tubedem diagnose: gnuplot failed on %s (is gnuplot installed?)\n", path);
    return -1;
  }
  return 0;
}

int cmd_diagnose(int argc, char **argv)
{
  const char *file = NULL, *out_path = NULL, *json_path = NULL, *plot_dir = NULL, *only = NULL;
  fit_options opt = {1, 4, 120, 2, NULL, 0};
  double ext_evals = 60, ho_evals = 40, max_causes = 1;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int handled;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(diag_help, stdout);
      return 0;
    }
    int rc = fit_parse_common("diagnose", argc, argv, &i, &opt, &handled);
    if (rc)
      return rc;
    if (handled)
      continue;
    int more = i + 1 < argc;
    if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && more)
      out_path = argv[++i];
    else if (!strcmp(a, "--json") && more)
      json_path = argv[++i];
    else if (!strcmp(a, "--plots") && more)
      plot_dir = argv[++i];
    else if (!strcmp(a, "--only") && more)
      only = argv[++i];
    else if (!strcmp(a, "--max-causes") && more) {
      if (!cli_number("diagnose", a, argv[++i], &max_causes))
        return EXIT_USAGE;
      if (max_causes != 1 && max_causes != 2)
        return cli_usage_error("diagnose", "--max-causes %s: expected 1 or 2", argv[i]);
    } else if ((!strcmp(a, "--ext-evals") || !strcmp(a, "--heldout-evals")) && more) {
      double v;
      if (!cli_number("diagnose", a, argv[++i], &v))
        return EXIT_USAGE;
      if (v < 1 || v > 1e6 || v != floor(v))
        return cli_usage_error("diagnose", "%s %s: expected a whole number >= 1", a, argv[i]);
      if (!strcmp(a, "--ext-evals"))
        ext_evals = v;
      else
        ho_evals = v;
    } else if (a[0] == '-' && a[1])
      return cli_usage_error("diagnose", "unknown option or missing value: '%s'", a);
    else if (!file)
      file = a;
    else
      return cli_usage_error("diagnose", "one measurement file only ('%s' and '%s')", file, a);
  }
  if (!file)
    return cli_usage_error("diagnose", "no measurement file");
  unsigned allowed = (1u << TUBEDEM_EXT_COUNT) - 1;
  if (only) {
    allowed = 0;
    char buf[512];
    snprintf(buf, sizeof buf, "%s", only);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
      int e = tubedem_extension_find(tok);
      if (e < 0)
        return cli_usage_error("diagnose", "--only: unknown extension '%s'", tok);
      allowed |= 1u << e;
    }
  }
  char def_out[4096];
  if (!out_path) {
    snprintf(def_out, sizeof def_out, "%s.diagnosed.model", file);
    out_path = def_out;
  }
  tubedem_error err;
  tubedem_measurement *m = NULL;
  if (tubedem_measurement_read(file, &m, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem diagnose: %s\n", err.message);
    return 1;
  }
  fit_data fd;
  if (fit_data_init(&fd, m, &err)) {
    fprintf(stderr, "tubedem diagnose: %s\n", err.message);
    tubedem_measurement_destroy(m);
    return 1;
  }
  int rc = 1;
  const size_t N = fd.n_total;
  const double sigma = fd.noise;
  double *rb = malloc(N * sizeof *rb), *re = malloc(N * sizeof *re);
  int *ph = malloc(N * sizeof *ph), *group = malloc(m->n_tests * sizeof *group);
  candidate cand[TUBEDEM_EXT_COUNT];
  memset(cand, 0, sizeof cand);
  phase_stat(*pst)[PH_COUNT] = calloc(m->n_tests, sizeof *pst);

  /* 1. baseline */
  cli_progress("tubedem diagnose: %zu tests, %zu samples, noise %.3g N (%s)\n", m->n_tests, N,
               sigma, fd.noise_from_header ? "header" : "estimated");
  fit_param pb[FIT_MAX_PARAMS];
  int nb = fit_params_baseline(&fd, pb);
  tubedem_model base;
  tubedem_model_init(&base, sizeof base);
  fit_run(&fd, pb, nb, &base, &opt, 1, "baseline");
  fit_options lopt = opt;
  lopt.local_evals = (int)ext_evals;
  /* the same polishing budget as every candidate gets, so that a candidate
   * does not win by the extra optimisation alone */
  double rss_b = fit_run(&fd, pb, nb, &base, &lopt, 0, "baseline polish");
  if (!isfinite(rss_b) || !isfinite(fit_residuals(&fd, &base, NULL, rb))) {
    fprintf(stderr, "tubedem diagnose: the baseline simulation failed\n");
    goto done;
  }
  double bic_b = bic_of(rss_b, N, nb);
  fit_options hopt = opt;
  hopt.local_evals = (int)ho_evals;
  const char *scheme = "none (one test)";
  int ng = heldout_groups(m, group, &scheme);
  double ho_b = heldout_rmse(&fd, pb, nb, &base, group, ng, &hopt, "baseline");

  /* 2. residuals per test and phase */
  {
    size_t off = 0;
    for (size_t i = 0; i < m->n_tests; i++) {
      phases_of(&fd, i, ph + off);
      phase_stats(rb + off, ph + off, m->tests[i].n, sigma, pst[i]);
      off += m->tests[i].n;
    }
  }

  /* 3. candidates */
  int n_rates = 0, any_unload = 0;
  {
    double rates[64];
    for (size_t i = 0; i < m->n_tests; i++) {
      int found = 0;
      for (int k = 0; k < n_rates; k++)
        found |= fabs(rates[k] - m->tests[i].rate) < 1e-12;
      if (!found && n_rates < 64)
        rates[n_rates++] = m->tests[i].rate;
      any_unload |= fd.tests[i].i_turn + 1 < m->tests[i].n;
    }
  }
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    candidate *c = &cand[e];
    c->ext = e;
    if (!(allowed & (1u << e))) {
      c->skipped = "not asked for (--only)";
      continue;
    }
    if (e == TUBEDEM_EXT_VISCOELASTIC && n_rates < 2) {
      c->skipped = "needs tests at two or more rates: at one rate it is kb";
      continue;
    }
    if (e == TUBEDEM_EXT_PLASTIC_HINGE && !any_unload) {
      c->skipped = "needs unloading: a permanent set shows only there";
      continue;
    }
    c->tried = 1;
    c->k = nb + tubedem_extension_param_count(e);
    cli_progress("tubedem diagnose: candidate %s\n", tubedem_extension_name(e));
    c->rss = fit_form(&fd, 1u << e, &base, 1u << e, &lopt, &c->model, tubedem_extension_name(e));
    c->bic = isfinite(c->rss) ? bic_of(c->rss, N, c->k) : INFINITY;
    c->dbic = c->bic - bic_b;
    c->heldout = NAN;
    /* held-out prediction only where the BIC already favours the candidate:
     * it can only confirm, never rescue, and it costs two fits */
    if (c->dbic < -10) {
      fit_param p[FIT_MAX_PARAMS];
      int n = form_params(&fd, (1u << e) & ~RIG, p);
      c->heldout =
          heldout_rmse(&fd, p, n, &c->model, group, ng, &hopt, tubedem_extension_name(e));
    }
  }
  /* 4. the decision */
  unsigned named = 0;
  tubedem_model ext_model = base;
  double rss_e = rss_b, bic_e = bic_b, ho_e = ho_b;
  int best = -1;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    candidate *c = &cand[e];
    int passes = c->tried && c->dbic < -10 &&
                 (ng < 2 || (isfinite(c->heldout) && c->heldout < 0.97 * ho_b));
    if (passes && (best < 0 || c->bic < cand[best].bic))
      best = e;
  }
  if (best >= 0) {
    named = 1u << best;
    ext_model = cand[best].model;
    rss_e = cand[best].rss;
    bic_e = cand[best].bic;
    ho_e = cand[best].heldout;
    /* a second cause: the next best that passed on its own, added to the first */
    int second = -1;
    for (int e = 0; e < TUBEDEM_EXT_COUNT && max_causes > 1; e++) {
      candidate *c = &cand[e];
      if (e == best || !c->tried || !(c->dbic < -10))
        continue;
      if (ng >= 2 && !(isfinite(c->heldout) && c->heldout < 0.97 * ho_b))
        continue;
      if (second < 0 || c->bic < cand[second].bic)
        second = e;
    }
    if (second >= 0) {
      /* The pair gets another local run; so does the winner alone first, so
       * that the pair is judged by what the second extension adds, not by
       * the extra optimisation. */
      tubedem_model polished;
      double rss1 = fit_form(&fd, 1u << best, &cand[best].model, 0, &lopt, &polished, "winner");
      if (rss1 < rss_e) {
        fit_param p[FIT_MAX_PARAMS];
        int n = form_params(&fd, (1u << best) & ~RIG, p);
        ext_model = polished;
        rss_e = rss1;
        bic_e = bic_of(rss1, N, cand[best].k);
        ho_e = heldout_rmse(&fd, p, n, &polished, group, ng, &hopt, "winner");
      }
      cli_progress("tubedem diagnose: %s with %s\n", tubedem_extension_name(best),
                   tubedem_extension_name(second));
      tubedem_model both;
      unsigned form = (1u << best) | (1u << second);
      double rss2 = fit_form(&fd, form, &ext_model, 1u << second, &lopt, &both, "pair");
      int k2 = nb + tubedem_extension_param_count(best) + tubedem_extension_param_count(second);
      double bic2 = bic_of(rss2, N, k2);
      double ho2 = NAN;
      if (bic2 - bic_e < -10) {
        fit_param p[FIT_MAX_PARAMS];
        int n = form_params(&fd, form & ~RIG, p);
        ho2 = heldout_rmse(&fd, p, n, &both, group, ng, &hopt, "pair");
      }
      if (bic2 - bic_e < -10 && (ng < 2 || (isfinite(ho2) && ho2 < 0.97 * ho_e))) {
        named = form;
        ext_model = both;
        rss_e = rss2;
        bic_e = bic2;
        ho_e = ho2;
      }
    }
  }
  if (!isfinite(fit_residuals(&fd, &ext_model, NULL, re))) {
    fprintf(stderr, "tubedem diagnose: the extended simulation failed\n");
    goto done;
  }
  /* uncertainty of the final model's parameters */
  fit_param pe[FIT_MAX_PARAMS];
  int ne = form_params(&fd, ext_model.extensions, pe);
  double val[FIT_MAX_PARAMS], sd[FIT_MAX_PARAMS], corr[FIT_MAX_PARAMS * FIT_MAX_PARAMS];
  int unc_ok = fit_uncertainty(&fd, pe, ne, &ext_model, NULL, val, sd, corr) == 0;
  bound_hit hit[TUBEDEM_EXT_COUNT * TUBEDEM_EXT_MAX_PARAMS];
  const int n_hit = bounds_hit(&ext_model, named, hit);
  double r2b, r2e;
  overall_r2(&fd, rss_b, &r2b);
  overall_r2(&fd, rss_e, &r2e);

  /* 5. the model file */
  {
    char comment[600];
    snprintf(comment, sizeof comment,
             "written by tubedem diagnose from %s\nRMSE %.4g N (baseline %.4g N), BIC change "
             "%.1f",
             file, sqrt(rss_e / (double)N), sqrt(rss_b / (double)N), bic_e - bic_b);
    if (tubedem_model_write(&ext_model, out_path, comment, &err) != TUBEDEM_OK) {
      fprintf(stderr, "tubedem diagnose: %s\n", err.message);
      goto done;
    }
  }

  /* 6. summary */
  printf("tubedem diagnose %s\n", file);
  printf("  %zu tests, %zu samples; noise %.3g N (%s)\n", m->n_tests, N, sigma,
         fd.noise_from_header ? "noise_N of the header"
                              : "estimated from second differences of the force");
  printf("\nbaseline (the paper's six parameters), %ld simulations of the set so far:\n",
         fd.evals);
  print_params(stdout, &base);
  printf("  R^2 %.5f, RMSE %.4g N (%.2f x noise), held-out RMSE %.4g N [%s]\n", r2b,
         sqrt(rss_b / (double)N), sqrt(rss_b / (double)N) / sigma, ho_b, scheme);
  printf("\nwhere the baseline is off (residual = measured - model; systematic: z > 3 and "
         "RMS > 1.2 x noise):\n");
  printf("  %-10s %-14s %6s %10s %10s %8s %8s  %s\n", "test", "phase", "n", "bias_N", "rms_N",
         "z_bias", "z_chi2", "verdict");
  for (size_t i = 0; i < m->n_tests; i++)
    for (int p = 0; p < PH_COUNT; p++) {
      phase_stat *s = &pst[i][p];
      if (!s->n)
        continue;
      printf("  %-10s %-14s %6zu %10.3g %10.3g %8.1f %8.1f  %s\n", m->tests[i].name,
             phase_names[p], s->n, s->bias, s->rms, s->z_bias, s->z_chi,
             s->systematic ? (s->bias > 0 ? "systematic: model too low"
                                          : s->bias < 0 ? "systematic: model too high"
                                                        : "systematic")
                           : "noise");
    }
  printf("\ncandidates (BIC change < -10 and held-out RMSE 3%% lower to be named):\n");
  printf("  %-18s %10s %10s %12s  %s\n", "id", "RMSE_N", "dBIC", "heldout_N", "");
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    candidate *c = &cand[e];
    if (!c->tried) {
      printf("  %-18s %10s %10s %12s  skipped: %s\n", tubedem_extension_name(e), "-", "-", "-",
             c->skipped);
      continue;
    }
    printf("  %-18s %10.4g %10.1f %12.4g  %s\n", tubedem_extension_name(e),
           sqrt(c->rss / (double)N), c->dbic, c->heldout,
           (named & (1u << e)) ? "NAMED" : "");
  }
  printf("\ncauses:");
  if (!named)
    printf(" none\n  none: the baseline's residuals are explained by no candidate better than "
           "by noise (no BIC drop of 10 with a held-out gain).\n");
  else {
    printf("\n");
    for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
      if (named & (1u << e))
        printf("  %s: %s (BIC %.1f, held-out RMSE %.4g -> %.4g N).\n", tubedem_extension_name(e),
               tubedem_extension_summary(e), cand[e].dbic, ho_b, cand[e].heldout);
  }
  for (int h = 0; h < n_hit; h++) {
    const bound_hit *x = &hit[h];
    printf("  note: %s.%s = %.4g is on the %s bound of its range (%.4g ... %.4g): the fit wanted "
           "to go further, so the extension may stand in for an effect it does not describe; "
           "read this cause with care (compare --only with the runner-up, or --max-causes 2)\n",
           tubedem_extension_name(x->e), x->pi.key, ext_model.ext[x->e][x->k] / x->pi.to_si,
           x->upper ? "upper" : "lower", x->pi.lo / x->pi.to_si, x->pi.hi / x->pi.to_si);
  }
  printf("\nextended model:\n");
  print_params(stdout, &ext_model);
  printf("  R^2 %.5f -> %.5f, RMSE %.4g -> %.4g N, held-out RMSE %.4g -> %.4g N, BIC change "
         "%.1f\n",
         r2b, r2e, sqrt(rss_b / (double)N), sqrt(rss_e / (double)N), ho_b, ho_e, bic_e - bic_b);
  printf("  per test (R^2, RMSE_N): ");
  for (size_t i = 0; i < m->n_tests; i++) {
    double a2, ar, b2, br;
    fit_test_stats(&fd, rb, i, &a2, &ar);
    fit_test_stats(&fd, re, i, &b2, &br);
    printf("%s%s %.4f/%.3g -> %.4f/%.3g", i ? "; " : "", m->tests[i].name, a2, ar, b2, br);
  }
  printf("\n");
  if (unc_ok) {
    printf("  standard errors:");
    for (int k = 0; k < ne; k++)
      printf(" %s %.4g +- %.2g;", pe[k].name, val[k], sd[k]);
    printf("\n");
  }
  printf("  model written to %s\n", out_path);

  /* 7. JSON */
  if (json_path) {
    FILE *f = fopen(json_path, "w");
    if (!f) {
      fprintf(stderr, "tubedem diagnose: cannot write %s\n", json_path);
      goto done;
    }
    fprintf(f, "{\n  \"file\": ");
    json_string(f, file);
    fprintf(f, ",\n  \"noise_N\": ");
    json_number(f, sigma);
    fprintf(f, ",\n  \"noise_source\": \"%s\",\n  \"heldout_scheme\": ",
            fd.noise_from_header ? "header" : "estimated");
    json_string(f, scheme);
    fprintf(f, ",\n  \"causes\": [");
    if (!named)
      fprintf(f, "\"none\"");
    for (int e = 0, k = 0; e < TUBEDEM_EXT_COUNT; e++)
      if (named & (1u << e))
        fprintf(f, "%s\"%s\"", k++ ? ", " : "", tubedem_extension_name(e));
    fprintf(f, "],\n  \"explanations\": {");
    if (!named)
      fprintf(f, "\n    \"none\": \"no candidate lowers the BIC by 10 with a held-out gain of "
                 "3%%: the baseline is adequate at this noise\"");
    for (int e = 0, k = 0; e < TUBEDEM_EXT_COUNT; e++)
      if (named & (1u << e)) {
        fprintf(f, "%s\n    \"%s\": ", k++ ? "," : "", tubedem_extension_name(e));
        json_string(f, tubedem_extension_summary(e));
      }
    fprintf(f, "\n  },\n  \"at_bound\": [");
    for (int h = 0; h < n_hit; h++)
      fprintf(f, "%s\"%s.%s\"", h ? ", " : "", tubedem_extension_name(hit[h].e), hit[h].pi.key);
    fprintf(f, "],\n  \"baseline\": {\"r2\": ");
    json_number(f, r2b);
    fprintf(f, ", \"rmse\": ");
    json_number(f, sqrt(rss_b / (double)N));
    fprintf(f, ", \"heldout_rmse\": ");
    json_number(f, ho_b);
    fprintf(f, ", \"bic\": ");
    json_number(f, bic_b);
    fprintf(f, ", \"parameters\": ");
    json_model(f, &base, "    ");
    fprintf(f, "},\n  \"extended\": {\"r2\": ");
    json_number(f, r2e);
    fprintf(f, ", \"rmse\": ");
    json_number(f, sqrt(rss_e / (double)N));
    fprintf(f, ", \"heldout_rmse\": ");
    json_number(f, ho_e);
    fprintf(f, ", \"bic\": ");
    json_number(f, bic_e);
    fprintf(f, ", \"parameters\": ");
    json_model(f, &ext_model, "    ");
    fprintf(f, "},\n  \"delta_bic\": ");
    json_number(f, bic_e - bic_b);
    fprintf(f, ",\n  \"parameters\": {");
    for (int k = 0; k < ne; k++) {
      fprintf(f, "%s\n    ", k ? "," : "");
      json_string(f, pe[k].name);
      fprintf(f, ": {\"value\": ");
      json_number(f, unc_ok ? val[k] : NAN);
      fprintf(f, ", \"sd\": ");
      json_number(f, unc_ok ? sd[k] : NAN);
      fprintf(f, "}");
    }
    fprintf(f, "\n  },\n  \"candidates\": [");
    for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
      candidate *c = &cand[e];
      fprintf(f, "%s\n    {\"id\": \"%s\", \"tried\": %s", e ? "," : "",
              tubedem_extension_name(e), c->tried ? "true" : "false");
      if (!c->tried) {
        fprintf(f, ", \"skipped\": ");
        json_string(f, c->skipped);
      } else {
        fprintf(f, ", \"rmse\": ");
        json_number(f, sqrt(c->rss / (double)N));
        fprintf(f, ", \"delta_bic\": ");
        json_number(f, c->dbic);
        fprintf(f, ", \"heldout_rmse\": ");
        json_number(f, c->heldout);
        fprintf(f, ", \"named\": %s, \"parameters\": ", (named & (1u << e)) ? "true" : "false");
        json_model(f, &c->model, "      ");
      }
      fprintf(f, "}");
    }
    fprintf(f, "\n  ],\n  \"tests\": [");
    for (size_t i = 0; i < m->n_tests; i++) {
      double a2, ar, b2, br;
      fit_test_stats(&fd, rb, i, &a2, &ar);
      fit_test_stats(&fd, re, i, &b2, &br);
      fprintf(f, "%s\n    {\"name\": ", i ? "," : "");
      json_string(f, m->tests[i].name);
      fprintf(f, ", \"span_mm\": %.6g, \"rate_mm_s\": %.6g", m->tests[i].span * 1e3,
              m->tests[i].rate * 1e3);
      fprintf(f, ", \"baseline\": {\"r2\": ");
      json_number(f, a2);
      fprintf(f, ", \"rmse\": ");
      json_number(f, ar);
      fprintf(f, "}, \"extended\": {\"r2\": ");
      json_number(f, b2);
      fprintf(f, ", \"rmse\": ");
      json_number(f, br);
      fprintf(f, "}, \"phases\": [");
      int k = 0;
      for (int p = 0; p < PH_COUNT; p++) {
        phase_stat *s = &pst[i][p];
        if (!s->n)
          continue;
        fprintf(f, "%s{\"phase\": \"%s\", \"n\": %zu, \"bias_N\": ", k++ ? ", " : "",
                phase_names[p], s->n);
        json_number(f, s->bias);
        fprintf(f, ", \"rms_N\": ");
        json_number(f, s->rms);
        fprintf(f, ", \"z_bias\": ");
        json_number(f, s->z_bias);
        fprintf(f, ", \"z_chi2\": ");
        json_number(f, s->z_chi);
        fprintf(f, ", \"systematic\": %s}", s->systematic ? "true" : "false");
      }
      fprintf(f, "]}");
    }
    fprintf(f, "\n  ]\n}\n");
    fclose(f);
  }
  /* 8. plots */
  if (plot_dir) {
    char label[160] = "";
    if (!named)
      snprintf(label, sizeof label, "extended (= baseline)");
    else
      for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
        if (named & (1u << e))
          snprintf(label + strlen(label), sizeof label - strlen(label), "%s%s",
                   label[0] ? " + " : "extended: ", tubedem_extension_name(e));
    if (plots(plot_dir, &fd, rb, re, label))
      goto done;
  }
  rc = 0;
done:
  free(pst);
  free(rb);
  free(re);
  free(ph);
  free(group);
  fit_data_free(&fd);
  tubedem_measurement_destroy(m);
  return rc;
}
