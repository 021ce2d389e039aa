/*
 * tubedem: the command-line program. Subcommands bend, fit, diagnose and
 * generate; `tubedem CMD --help` for each.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char *const main_help =
    "usage: tubedem COMMAND [OPTIONS]\n"
    "\n"
    "Discrete element simulation of bendable tubes (Leblicq et al. 2015): the\n"
    "three-point bending test, calibration against measured curves, and a\n"
    "diagnosis of what the model gets wrong.\n"
    "\n"
    "commands:\n"
    "  bend      simulate a bending test (from a measurement file or options)\n"
    "  fit       calibrate the six bending parameters to every test of a file\n"
    "  diagnose  fit, analyse the residuals, name the cause, extend the model\n"
    "  generate  make a synthetic measurement file with a hidden effect (tests)\n"
    "\n"
    "  tubedem COMMAND --help    help on one command\n"
    "  tubedem --version         the library's version\n"
    "\n"
    "Exit status: 0 success, 1 failure (file, simulation), 2 usage error.\n";

/* Parse a number option; returns 0 and a usage message on failure. */
int cli_number(const char *cmd, const char *opt, const char *text, double *out);
int cli_number(const char *cmd, const char *opt, const char *text, double *out)
{
  char *end = NULL;
  double v = text ? strtod(text, &end) : NAN;
  if (!text || end == text || *end || !isfinite(v)) {
    cli_usage_error(cmd, "%s '%s': expected a finite number", opt, text ? text : "");
    return 0;
  }
  *out = v;
  return 1;
}

/* ------------------------------------------------------------------------ */
/* bend                                                                     */
/* ------------------------------------------------------------------------ */

static const char *const bend_help =
    "usage: tubedem bend [--from FILE | --table2 N] [OPTIONS] -o OUT\n"
    "\n"
    "Simulate the three-point bending test and write the curve(s) in the\n"
    "measurement format (# tubedem-measurement 1).\n"
    "\n"
    "  --from FILE      simulate every test of a measurement file with its span,\n"
    "                   rate, largest displacement and unloading; header copied\n"
    "  --table2 N       tube and parameters of Table 2's set N (0..9)\n"
    "  --model FILE     a model file (fitted parameters and extensions); default:\n"
    "                   the Table 2 set, or Cu200-12.9\n"
    "  --span MM        span (without --from). Default 200\n"
    "  --rate MM_S      loading rate (without --from). Default 1\n"
    "  --travel MM      largest travel (without --from). Default 10\n"
    "  --unload MM      unload back to this travel (without --from). Default: none\n"
    "  --true-inertia   simulate at the true rate and inertia (slow); default is\n"
    "                   the accelerated quasi-static mode (inertia x1000, 10 mm/s)\n"
    "  -o, --output OUT the file to write (required; '-' for stdout)\n"
    "  --quiet          no progress on stderr\n"
    "  -h, --help       this help\n";

static int bend_one(const tubedem_model *model, const tubedem_bend_def *def, double rate_true,
                    const char *name, tubedem_measurement *out)
{
  size_t cap = (size_t)(2.0 * def->max_travel / def->sample_travel) + 64;
  tubedem_bend_sample *s = malloc(cap * sizeof *s);
  double *disp = malloc(cap * sizeof *disp), *time = malloc(cap * sizeof *time);
  double *force = malloc(cap * sizeof *force);
  size_t n = 0;
  tubedem_error err;
  int rc = 1;
  if (!s || !disp || !time || !force) {
    fprintf(stderr, "tubedem bend: out of memory\n");
    goto done;
  }
  if (tubedem_model_bend_run(model, def, rate_true, s, cap, &n, disp, NULL, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem bend: test '%s': %s\n", name, err.message);
    goto done;
  }
  /* time as the machine would record it at the true rate: path / rate */
  double path = 0;
  for (size_t i = 0; i < n; i++) {
    if (i)
      path += fabs(s[i].travel - s[i - 1].travel);
    time[i] = path / rate_true;
    force[i] = s[i].force;
  }
  if (tubedem_measurement_add_test(out, name, def->span, rate_true, n, time, disp, force, &err) !=
      TUBEDEM_OK) {
    fprintf(stderr, "tubedem bend: %s\n", err.message);
    goto done;
  }
  rc = 0;
done:
  free(s);
  free(disp);
  free(time);
  free(force);
  return rc;
}

int cmd_bend(int argc, char **argv)
{
  const char *from = NULL, *model_path = NULL, *out_path = NULL;
  double span = 200, rate = 1, travel = 10, unload = -1;
  int table = -1, true_inertia = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    double v;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(bend_help, stdout);
      return 0;
    } else if (!strcmp(a, "--quiet"))
      cli_quiet = 1;
    else if (!strcmp(a, "--true-inertia"))
      true_inertia = 1;
    else if (!strcmp(a, "--from") && more)
      from = argv[++i];
    else if (!strcmp(a, "--model") && more)
      model_path = argv[++i];
    else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && more)
      out_path = argv[++i];
    else if (!strcmp(a, "--table2") && more) {
      if (!cli_number("bend", a, argv[++i], &v))
        return EXIT_USAGE;
      if (v != floor(v) || v < 0 || v >= TUBEDEM_BEND_TABLE2_COUNT)
        return cli_usage_error("bend", "--table2 %s: expected 0..9", argv[i]);
      table = (int)v;
    } else if ((!strcmp(a, "--span") || !strcmp(a, "--rate") || !strcmp(a, "--travel") ||
                !strcmp(a, "--unload")) &&
               more) {
      if (!cli_number("bend", a, argv[++i], &v))
        return EXIT_USAGE;
      if (!strcmp(a, "--span"))
        span = v;
      else if (!strcmp(a, "--rate"))
        rate = v;
      else if (!strcmp(a, "--travel"))
        travel = v;
      else
        unload = v;
    } else
      return cli_usage_error("bend", "unknown option or missing value: '%s'", a);
  }
  if (!out_path)
    return cli_usage_error("bend", "no output file: give -o OUT");
  if (from && table >= 0)
    return cli_usage_error("bend", "--from and --table2 exclude each other");
  if (!(span > 0) || !(rate > 0) || !(travel > 0) || (unload >= travel))
    return cli_usage_error("bend", "expected --span, --rate, --travel > 0 and --unload < --travel");
  tubedem_error err;
  tubedem_model model;
  tubedem_model_init(&model, sizeof model);
  tubedem_bend_def base;
  tubedem_bend_def_init(&base, sizeof base);
  if (table >= 0) {
    tubedem_bend_def_table2(&base, table);
    model.bending = base.bending;
  }
  if (model_path && tubedem_model_read(model_path, &model, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem bend: %s\n", err.message);
    return 1;
  }
  tubedem_measurement *in = NULL, *out = NULL;
  int rc = 1;
  if (from && tubedem_measurement_read(from, &in, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem bend: %s\n", err.message);
    return 1;
  }
  if (tubedem_measurement_create(&out) != TUBEDEM_OK)
    goto done;
  if (in) {
    /* the same header: the simulated curves belong to the same specimens */
    out->outer_diameter = in->outer_diameter;
    out->wall = in->wall;
    out->youngs_modulus = in->youngs_modulus;
    out->poisson = in->poisson;
    out->mass_per_length = in->mass_per_length;
    out->support_radius = in->support_radius;
    out->plunger_radius = in->plunger_radius;
    out->friction_support = in->friction_support;
    out->tube_length = in->tube_length;
    tubedem_measurement_set_material(out, in->material);
    for (size_t i = 0; i < in->n_extra; i++)
      tubedem_measurement_set_extra(out, in->extra[i].key, in->extra[i].value, NULL);
    tubedem_measurement_set_extra(out, "simulated_by", "tubedem bend", NULL);
    for (size_t i = 0; i < in->n_tests; i++) {
      tubedem_bend_def d;
      tubedem_bend_def_init(&d, sizeof d);
      if (tubedem_bend_def_from_measurement(in, i, !true_inertia, &d, &err) != TUBEDEM_OK) {
        fprintf(stderr, "tubedem bend: %s\n", err.message);
        goto done;
      }
      cli_progress("tubedem bend: test %s (%zu of %zu)\n", in->tests[i].name, i + 1,
                   in->n_tests);
      if (bend_one(&model, &d, in->tests[i].rate, in->tests[i].name, out))
        goto done;
    }
  } else {
    tubedem_bend_def d = base;
    d.span = span * 1e-3;
    d.max_travel = travel * 1e-3;
    d.unload_travel = unload >= 0 ? unload * 1e-3 : -1;
    d.unload_stop_at_zero = unload >= 0;
    d.sample_travel = fmin(d.max_travel / 200.0, 5e-5);
    if (!true_inertia) {
      d.tube.inertia_scale = 1000;
      d.rate = 0.01;
      d.unload_ramp = 3e-4;
    } else
      d.rate = rate * 1e-3;
    /* the header of the simulated tube */
    tubedem_tube_info info;
    tubedem_joint_law *law = NULL;
    tubedem_tube_def td = d.tube;
    td.length = td.length > 0 ? td.length : d.span + 2.0 * td.outer_diameter;
    if (tubedem_joint_law_create(tubedem_joint_law_type_combined(), &model.bending, NULL, &law,
                                 &err) != TUBEDEM_OK) {
      fprintf(stderr, "tubedem bend: %s\n", err.message);
      goto done;
    }
    td.law = law;
    tubedem_status st = tubedem_tube_derive(&td, &info, &err);
    tubedem_joint_law_destroy(law);
    if (st != TUBEDEM_OK) {
      fprintf(stderr, "tubedem bend: %s\n", err.message);
      goto done;
    }
    out->outer_diameter = d.tube.outer_diameter;
    out->wall = d.tube.wall;
    out->youngs_modulus = d.tube.youngs_modulus;
    out->poisson = d.tube.poisson;
    out->mass_per_length = info.gravity_mass * (double)info.n_segments / td.length;
    out->support_radius = d.support_radius;
    out->plunger_radius = d.plunger_radius;
    out->friction_support = d.friction_support;
    if (table >= 0)
      tubedem_measurement_set_material(out, tubedem_bend_table2_label(table));
    tubedem_measurement_set_extra(out, "simulated_by", "tubedem bend", NULL);
    if (bend_one(&model, &d, rate * 1e-3, "sim", out))
      goto done;
  }
  if (!strcmp(out_path, "-"))
    out_path = "/dev/stdout";
  if (tubedem_measurement_write(out, out_path, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem bend: %s\n", err.message);
    goto done;
  }
  rc = 0;
done:
  tubedem_measurement_destroy(in);
  tubedem_measurement_destroy(out);
  return rc;
}

/* ------------------------------------------------------------------------ */
/* fit                                                                      */
/* ------------------------------------------------------------------------ */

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

int fit_parse_common(const char *cmd, int argc, char **argv, int *i, fit_options *opt,
                     int *handled);
int fit_parse_common(const char *cmd, int argc, char **argv, int *i, fit_options *opt,
                     int *handled)
{
  const char *a = argv[*i];
  double v;
  *handled = 1;
  if (!strcmp(a, "--quiet")) {
    cli_quiet = 1;
    return 0;
  }
  int which = !strcmp(a, "--seed") ? 0 : !strcmp(a, "--starts") ? 1
                                     : !strcmp(a, "--evals")    ? 2
                                     : !strcmp(a, "--locals")   ? 3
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
  fit_options opt = {1, 6, 250, 1, NULL, 0};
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
  char def_out[4096];
  if (!out_path) {
    snprintf(def_out, sizeof def_out, "%s.model", file);
    out_path = def_out;
  }
  tubedem_error err;
  tubedem_measurement *m = NULL;
  if (tubedem_measurement_read(file, &m, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem fit: %s\n", err.message);
    return 1;
  }
  fit_data fd;
  if (fit_data_init(&fd, m, &err)) {
    fprintf(stderr, "tubedem fit: %s\n", err.message);
    tubedem_measurement_destroy(m);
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
    return 1;
  }
  if (model.extensions) {
    fprintf(stderr, "tubedem fit: %s has extensions; fit fits the baseline (use diagnose)\n",
            start_path);
    fit_data_free(&fd);
    tubedem_measurement_destroy(m);
    return 1;
  }
  cli_progress("tubedem fit: %zu tests, %zu samples\n", m->n_tests, fd.n_total);
  double rss = fit_run(&fd, p, n, &model, &opt, 1, "fit");
  int rc = 1;
  double *resid = malloc(fd.n_total * sizeof *resid);
  double value[FIT_MAX_PARAMS], sd[FIT_MAX_PARAMS], corr[FIT_MAX_PARAMS * FIT_MAX_PARAMS];
  if (!isfinite(rss) || !isfinite(fit_residuals(&fd, &model, NULL, resid)) ||
      fit_uncertainty(&fd, p, n, &model, NULL, value, sd, corr)) {
    fprintf(stderr, "tubedem fit: a simulation failed at the best parameters\n");
    goto done;
  }
  printf("tubedem fit %s: %zu tests, %zu samples, %ld simulations of the set\n", file,
         m->n_tests, fd.n_total, fd.evals);
  printf("\n%-12s %8s %8s %10s %10s\n", "test", "span_mm", "rate", "R^2", "RMSE_N");
  for (size_t i = 0; i < m->n_tests; i++) {
    double r2, rmse;
    fit_test_stats(&fd, resid, i, &r2, &rmse);
    printf("%-12s %8.1f %8.3g %10.4f %10.4g\n", m->tests[i].name, m->tests[i].span * 1e3,
           m->tests[i].rate * 1e3, r2, rmse);
  }
  printf("overall RMSE %.4g N (noise %s %.3g N)\n", sqrt(rss / (double)fd.n_total),
         fd.noise_from_header ? "from the header" : "estimated", fd.noise);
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
    FILE *f = fopen(json_path, "w");
    if (!f) {
      fprintf(stderr, "tubedem fit: cannot write %s\n", json_path);
      goto done;
    }
    fprintf(f, "{\n  \"file\": ");
    json_string(f, file);
    fprintf(f, ",\n  \"rmse\": ");
    json_number(f, sqrt(rss / (double)fd.n_total));
    fprintf(f, ",\n  \"tests\": [");
    for (size_t i = 0; i < m->n_tests; i++) {
      double r2, rmse;
      fit_test_stats(&fd, resid, i, &r2, &rmse);
      fprintf(f, "%s\n    {\"name\": ", i ? "," : "");
      json_string(f, m->tests[i].name);
      fprintf(f, ", \"r2\": ");
      json_number(f, r2);
      fprintf(f, ", \"rmse\": ");
      json_number(f, rmse);
      fprintf(f, "}");
    }
    fprintf(f, "\n  ],\n  \"parameters\": {");
    for (int k = 0; k < n; k++) {
      fprintf(f, "%s\n    ", k ? "," : "");
      json_string(f, p[k].name);
      fprintf(f, ": {\"value\": ");
      json_number(f, value[k]);
      fprintf(f, ", \"sd\": ");
      json_number(f, sd[k]);
      fprintf(f, "}");
    }
    fprintf(f, "\n  },\n  \"correlation\": [");
    for (int a = 0; a < n; a++) {
      fprintf(f, "%s\n    [", a ? "," : "");
      for (int b = 0; b < n; b++) {
        fprintf(f, "%s", b ? ", " : "");
        json_number(f, corr[a * n + b]);
      }
      fprintf(f, "]");
    }
    fprintf(f, "\n  ]\n}\n");
    fclose(f);
  }
  rc = 0;
done:
  free(resid);
  fit_data_free(&fd);
  tubedem_measurement_destroy(m);
  return rc;
}

/* ------------------------------------------------------------------------ */

int main(int argc, char **argv)
{
  if (argc < 2) {
    fputs(main_help, stderr);
    return EXIT_USAGE;
  }
  const char *c = argv[1];
  static char help_opt[] = "--help";
  char *sub[3] = {NULL, help_opt, NULL};
  if (!strcmp(c, "-h") || !strcmp(c, "--help") || !strcmp(c, "help")) {
    if (!strcmp(c, "help") && argc > 2) {
      /* "tubedem help fit" is "tubedem fit --help" */
      sub[0] = argv[2];
      argv = sub;
      argc = 2;
      c = argv[0];
    } else {
      fputs(main_help, stdout);
      return 0;
    }
  } else {
    argv++;
    argc--;
  }
  if (!strcmp(c, "--version")) {
    printf("tubedem %s\n", tubedem_version());
    return 0;
  }
  if (!strcmp(c, "bend"))
    return cmd_bend(argc, argv);
  if (!strcmp(c, "fit"))
    return cmd_fit(argc, argv);
  if (!strcmp(c, "diagnose"))
    return cmd_diagnose(argc, argv);
  if (!strcmp(c, "generate"))
    return cmd_generate(argc, argv);
  fprintf(stderr, "tubedem: unknown command '%s'\n\n%s", c, main_help);
  return EXIT_USAGE;
}
