/*
 * tubedem fit: the paper's six parameters fitted to every test of a
 * measurement file, with their uncertainty; the options the fit shares with
 * the diagnosis.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fit.h"

static const char *const fit_help =
    "usage: tubedem fit FILE [OPTIONS]\n"
    "\n"
    "Calibrate the paper's six parameters (kb, p_ov, theta_b, b, theta_b2, b2)\n"
    "to every test of a measurement file at once (least squares on the force at\n"
    "the measured displacements, accelerated quasi-static simulations). NLopt's\n"
    "bounded Nelder-Mead, restarted while it gains, from the best of the Table 2\n"
    "sets (kb scaled to this tube) and seeded random starts.\n"
    "Prints per-test R^2 and RMSE, each parameter with its standard error\n"
    "(Gauss-Newton covariance scaled by the residual variance) and the\n"
    "correlation matrix; writes the model file.\n"
    "\n"
    "  -o, --output FILE  model file to write. Default: FILE.model\n"
    "  --seed N           seed of the random starts. Default 1\n"
    "  --starts N         random starts besides Table 2's. Default 6\n"
    "  --evals N          evaluations per local run. Default 250\n"
    "  --locals N         local runs from the best starts. Default 1\n"
    "  --start MODEL      a model file to start from (one more start, or with\n"
    "                     --starts 0 and --locals 1 a refinement of it)\n"
    "  --json FILE        the figures as JSON too\n"
    "  --quiet            no progress on stderr\n"
    "  -h, --help         this help\n";

int fit_parse_common(const char *cmd, int argc, char **argv, int *i, fit_options *opt, int *handled)
{
  const char *a = argv[*i];
  double v;
  *handled = 1;
  if (!strcmp(a, "--quiet")) {
    cli_quiet = 1;
    return 0;
  }
  int which = !strcmp(a, "--seed")     ? 0
              : !strcmp(a, "--starts") ? 1
              : !strcmp(a, "--evals")  ? 2
              : !strcmp(a, "--locals") ? 3
                                       : -1;
  if (which < 0) {
    *handled = 0;
    return 0;
  }
  if (*i + 1 >= argc)
    return cli_usage_error(cmd, "%s needs a value", a);
  if (!cli_number(cmd, a, argv[++*i], &v))
    return EXIT_USAGE;
  if (v != floor(v) || v < 0 || v > 1e6 || (which >= 2 && v < 1))
    return cli_usage_error(cmd, "%s %s: expected a whole number%s", a, argv[*i],
                           which >= 2 ? " >= 1" : " >= 0");
  if (which == 0)
    opt->seed = (unsigned)v;
  else if (which == 1)
    opt->starts = (int)v;
  else if (which == 2)
    opt->local_evals = (int)v;
  else
    opt->n_local = (int)v;
  return 0;
}

int cmd_fit(int argc, char **argv)
{
  const char *file = NULL, *out_path = NULL, *json_path = NULL, *start_path = NULL;
  fit_options opt = {.seed = 1, .starts = 6, .local_evals = 250, .n_local = 1, .lm_iters = 8};
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int handled;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(fit_help, stdout);
      return 0;
    }
    int rc = fit_parse_common("fit", argc, argv, &i, &opt, &handled);
    if (rc)
      return rc;
    if (handled)
      continue;
    if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && i + 1 < argc)
      out_path = argv[++i];
    else if (!strcmp(a, "--json") && i + 1 < argc)
      json_path = argv[++i];
    else if (!strcmp(a, "--start") && i + 1 < argc)
      start_path = argv[++i];
    else if (a[0] == '-' && a[1])
      return cli_usage_error("fit", "unknown option or missing value: '%s'", a);
    else if (!file)
      file = a;
    else
      return cli_usage_error("fit", "one measurement file only ('%s' and '%s')", file, a);
  }
  if (!file)
    return cli_usage_error("fit", "no measurement file");
  char *def_out = NULL;
  if (!out_path) {
    size_t len = strlen(file) + sizeof ".model";
    def_out = cli_malloc(len);
    snprintf(def_out, len, "%s.model", file);
    out_path = def_out;
  }
  {
    const char *const inputs[] = {file, start_path ? start_path : "", NULL};
    int rs = cli_refuse_overwrite("fit", out_path, "model file", inputs);
    if (!rs && json_path)
      rs = cli_refuse_overwrite("fit", json_path, "--json", inputs);
    if (!rs && json_path && cli_same_file(json_path, out_path))
      rs = cli_usage_error("fit", "--json '%s' and the model file '%s' are one file", json_path,
                           out_path);
    if (rs) {
      free(def_out);
      return rs;
    }
  }
  tubedem_error err;
  tubedem_measurement *m = NULL;
  if (tubedem_measurement_read(file, &m, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem fit: %s\n", err.message);
    free(def_out);
    return 1;
  }
  fit_data fd;
  if (fit_data_init(&fd, m, &err)) {
    fprintf(stderr, "tubedem fit: %s\n", err.message);
    tubedem_measurement_destroy(m);
    free(def_out);
    return 1;
  }
  fit_param p[FIT_MAX_PARAMS];
  int n = fit_params_baseline(&fd, p);
  tubedem_model model;
  tubedem_model_init(&model, sizeof model);
  if (start_path && tubedem_model_read(start_path, &model, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem fit: %s\n", err.message);
    fit_data_free(&fd);
    tubedem_measurement_destroy(m);
    free(def_out);
    return 1;
  }
  if (model.extensions) {
    fprintf(stderr, "tubedem fit: %s has extensions; fit fits the baseline (use diagnose)\n",
            start_path);
    fit_data_free(&fd);
    tubedem_measurement_destroy(m);
    free(def_out);
    return 1;
  }
  cli_progress("tubedem fit: %zu tests, %zu samples\n", m->n_tests, fd.n_total);
  double rss = fit_run(&fd, p, n, &model, &opt, 1, "fit");
  int rc = 1;
  double *resid = cli_malloc(fd.n_total * sizeof *resid);
  double value[FIT_MAX_PARAMS], sd[FIT_MAX_PARAMS], corr[FIT_MAX_PARAMS * FIT_MAX_PARAMS];
  if (!isfinite(rss) || !isfinite(fit_residuals(&fd, &model, NULL, resid)) ||
      fit_uncertainty(&fd, p, n, &model, NULL, NULL, value, sd, corr)) {
    fprintf(stderr, "tubedem fit: a simulation failed at the best parameters\n");
    goto done;
  }
  printf("tubedem fit %s: %zu tests, %zu samples, %ld simulations of the set\n", file, m->n_tests,
         fd.n_total, fd.evals);
  printf("\n%-12s %8s %8s %10s %10s\n", "test", "span_mm", "rate", "R^2", "RMSE_N");
  for (size_t i = 0; i < m->n_tests; i++) {
    double r2, rmse;
    fit_test_stats(&fd, resid, i, 0, &r2, &rmse);
    printf("%-12s %8.1f %8.3g %10.4f %10.4g\n", m->tests[i].name, m->tests[i].span * 1e3,
           m->tests[i].rate * 1e3, r2, rmse);
  }
  printf("overall RMSE %.4g N (noise %s %.3g N)\n", sqrt(rss / (double)fd.n_total),
         fd.noise.from_header ? "from the header" : "estimated", fd.noise_sd);
  printf("\n%-14s %14s %14s\n", "parameter", "value", "std. error");
  for (int k = 0; k < n; k++)
    printf("%-14s %14.6g %14.3g\n", p[k].name, value[k], sd[k]);
  printf("\ncorrelation\n%-14s", "");
  for (int k = 0; k < n; k++)
    printf(" %8.8s", p[k].name);
  printf("\n");
  for (int a = 0; a < n; a++) {
    printf("%-14s", p[a].name);
    for (int b = 0; b < n; b++)
      printf(" %8.3f", corr[a * n + b]);
    printf("\n");
  }
  char comment[512];
  snprintf(comment, sizeof comment, "fitted by tubedem fit to %s (%zu tests), RMSE %.4g N", file,
           m->n_tests, sqrt(rss / (double)fd.n_total));
  if (tubedem_model_write(&model, out_path, comment, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem fit: %s\n", err.message);
    goto done;
  }
  printf("\nmodel written to %s\n", out_path);
  if (json_path) {
    tubedem_file *f = cli_file_open("fit", json_path);
    if (!f)
      goto done;
    tubedem_file_printf(f, "{\n  \"file\": ");
    json_string(f, file);
    tubedem_file_printf(f, ",\n  \"rmse\": ");
    json_number(f, sqrt(rss / (double)fd.n_total));
    tubedem_file_printf(f, ",\n  \"tests\": [");
    for (size_t i = 0; i < m->n_tests; i++) {
      double r2, rmse;
      fit_test_stats(&fd, resid, i, 0, &r2, &rmse);
      tubedem_file_printf(f, "%s\n    {\"name\": ", i ? "," : "");
      json_string(f, m->tests[i].name);
      tubedem_file_printf(f, ", \"r2\": ");
      json_number(f, r2);
      tubedem_file_printf(f, ", \"rmse\": ");
      json_number(f, rmse);
      tubedem_file_printf(f, "}");
    }
    tubedem_file_printf(f, "\n  ],\n  \"parameters\": {");
    for (int k = 0; k < n; k++) {
      tubedem_file_printf(f, "%s\n    ", k ? "," : "");
      json_string(f, p[k].name);
      tubedem_file_printf(f, ": {\"value\": ");
      json_number(f, value[k]);
      tubedem_file_printf(f, ", \"sd\": ");
      json_number(f, sd[k]);
      tubedem_file_printf(f, "}");
    }
    tubedem_file_printf(f, "\n  },\n  \"correlation\": [");
    for (int a = 0; a < n; a++) {
      tubedem_file_printf(f, "%s\n    [", a ? "," : "");
      for (int b = 0; b < n; b++) {
        tubedem_file_printf(f, "%s", b ? ", " : "");
        json_number(f, corr[a * n + b]);
      }
      tubedem_file_printf(f, "]");
    }
    tubedem_file_printf(f, "\n  ]\n}\n");
    if (cli_file_commit("fit", f))
      goto done;
  }
  rc = 0;
done:
  free(resid);
  free(def_out);
  fit_data_free(&fd);
  tubedem_measurement_destroy(m);
  return rc;
}
