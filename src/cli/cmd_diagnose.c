/*
 * tubedem diagnose: what the simulation gets wrong about a measurement file,
 * the cause named, the model extended and the gain measured. Options and
 * the order of the work; the work itself is diag_*.c.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "diag.h"
#include "fit.h"

static const char *const diag_help =
    "usage: tubedem diagnose FILE [OPTIONS]\n"
    "\n"
    "1. The noise: noise_N of the header, else estimated about a local smoother\n"
    "   (filtered and quantised signals included), with its correlation.\n"
    "2. The baseline: the paper's six parameters, from a start read off the data\n"
    "   (kb from the initial slope, theta_b from the peak), a global phase (Table\n"
    "   2's sets and a Latin hypercube of the box), then local Nelder-Mead runs.\n"
    "3. Residuals per test and phase (pre-peak, peak, post-buckling, unloading):\n"
    "   systematic when z > 3 (chi-square, correlated noise) and RMS > 1.2 noise.\n"
    "4. While systematic: every candidate the data can show, fitted on top of the\n"
    "   current model (its own parameters profiled first): rig_compliance,\n"
    "   seating, plastic_hinge (needs unloading), viscoelastic (two rates),\n"
    "   pre_peak_yield, plastic_denting, contact_stiffness, fracture (a force\n"
    "   drop), specimen_variability (replicate tests). Named: the lowest BIC among\n"
    "   those that lower it by 10 and predict held-out tests (other spans, rates,\n"
    "   or alternate tests) better than the current model, z > 2. Repeated for a\n"
    "   second and third cause.\n"
    "5. The answer: the causes, 'none' (the residuals are noise), or\n"
    "   'unexplained' (a systematic misfit that no candidate explains), with\n"
    "   where; tests the model cannot follow are 'outside the model's domain'.\n"
    "\n"
    "  -o, --output FILE  model file. Default: FILE.diagnosed.model\n"
    "  --json FILE        JSON report (causes, unexplained, tests, population, ...)\n"
    "  --plots DIR        PNG plots by gnuplot: DIR/curves.png, DIR/residuals.png\n"
    "  --only IDS         comma-separated candidates to try (default: all)\n"
    "  --max-causes N     1 to 3 causes at most. Default 3\n"
    "  --seed N           seed of the global phase. Default 1\n"
    "  --starts N         Latin hypercube points of the global phase. Default 12\n"
    "  --evals N          evaluations per local run of the baseline. Default 150\n"
    "  --locals N         local runs of the baseline. Default 2\n"
    "  --ext-evals N      evaluations per candidate fit. Default 60\n"
    "  --heldout-evals N  evaluations per held-out refit. Default 30\n"
    "  --quiet            no progress on stderr\n"
    "  -h, --help         this help\n";

int cmd_diagnose(int argc, char **argv)
{
  const char *file = NULL, *out_path = NULL, *json_path = NULL, *plot_dir = NULL, *only = NULL;
  fit_options opt = {.seed = 1, .starts = 12, .local_evals = 150, .n_local = 2, .lm_iters = 8};
  double ext_evals = 60, ho_evals = 30, max_causes = 3, lm_iters = 5;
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
      if (max_causes != 1 && max_causes != 2 && max_causes != 3)
        return cli_usage_error("diagnose", "--max-causes %s: expected 1, 2 or 3", argv[i]);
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
    size_t len = strlen(only);
    char *buf = cli_malloc(len + 1);
    if (!buf)
      return 1;
    memcpy(buf, only, len + 1);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
      int e = tubedem_extension_find(tok);
      if (e < 0) {
        int rc = cli_usage_error("diagnose", "--only: unknown candidate '%s'", tok);
        free(buf);
        return rc;
      }
      allowed |= 1u << e;
    }
    free(buf);
  }
  char *def_out = NULL;
  if (!out_path) {
    size_t len = strlen(file) + sizeof ".diagnosed.model";
    def_out = cli_malloc(len);
    if (!def_out)
      return 1;
    snprintf(def_out, len, "%s.diagnosed.model", file);
    out_path = def_out;
  }
  {
    const char *const inputs[] = {file, NULL};
    int rs = cli_refuse_overwrite("diagnose", out_path, "model file", inputs);
    if (!rs && json_path)
      rs = cli_refuse_overwrite("diagnose", json_path, "--json", inputs);
    if (!rs && json_path && cli_same_file(json_path, out_path))
      rs = cli_usage_error("diagnose", "--json '%s' and the model file '%s' are one file",
                           json_path, out_path);
    if (rs) {
      free(def_out);
      return rs;
    }
  }
  tubedem_error err;
  tubedem_measurement *m = NULL;
  if (tubedem_measurement_read(file, &m, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem diagnose: %s\n", err.message);
    free(def_out);
    return 1;
  }
  fit_data fd;
  if (fit_data_init(&fd, m, &err)) {
    fprintf(stderr, "tubedem diagnose: %s\n", err.message);
    fit_data_free(&fd);
    tubedem_measurement_destroy(m);
    free(def_out);
    return 1;
  }
  int rc = 1;
  diag d;
  memset(&d, 0, sizeof d);
  d.fd = &fd;
  d.opt = opt;
  d.ext_evals = (int)ext_evals;
  d.ho_evals = (int)ho_evals;
  d.lm_iters = (int)lm_iters;
  d.group = cli_malloc(m->n_tests * sizeof *d.group);
  d.feat = cli_calloc(m->n_tests, sizeof *d.feat);
  d.kb_data = cli_malloc(m->n_tests * sizeof *d.kb_data);
  for (size_t i = 0; d.kb_data && i < m->n_tests; i++)
    d.kb_data[i] = NAN;
  diag_outcome o;
  memset(&o, 0, sizeof o);
  if (!d.group || !d.feat || !d.kb_data) {
    fprintf(stderr, "tubedem diagnose: out of memory\n");
    goto done;
  }
  d.n_groups = diag_heldout_groups(m, d.group, &d.scheme);
  diag_features_of(&fd, d.feat);
  cli_progress("tubedem diagnose: %zu tests, %zu samples, noise %.3g N (%s), correlation %.2f\n",
               m->n_tests, fd.n_total, fd.noise_sd, fd.noise.from_header ? "header" : "estimated",
               fd.noise.rho);
  if (diag_run(&d, allowed, (int)max_causes, &o)) {
    fprintf(stderr, "tubedem diagnose: the baseline simulation failed\n");
    goto done;
  }
  {
    char comment[800];
    snprintf(comment, sizeof comment,
             "written by tubedem diagnose from %.500s\nRMSE %.4g N (baseline %.4g N), BIC change "
             "%.1f",
             file, sqrt(o.final.rss / (double)fd.n_total),
             sqrt(o.baseline.rss / (double)fd.n_total), o.final.bic - o.baseline.bic);
    if (tubedem_model_write(&o.final.model, out_path, comment, &err) != TUBEDEM_OK) {
      fprintf(stderr, "tubedem diagnose: %s\n", err.message);
      goto done;
    }
  }
  diag_print(stdout, &d, &o, file, out_path);
  if (json_path && diag_json(json_path, &d, &o, file))
    goto done;
  if (plot_dir && diag_plots(plot_dir, &d, &o))
    goto done;
  rc = 0;
done:
  diag_outcome_free(&d, &o);
  free(d.group);
  free(d.feat);
  free(d.kb_data);
  fit_data_free(&fd);
  tubedem_measurement_destroy(m);
  free(def_out);
  return rc;
}
