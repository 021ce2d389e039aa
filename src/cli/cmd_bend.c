/*
 * tubedem bend: simulated bending tests written in the measurement format,
 * from a measurement file's tests or from options.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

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
  tubedem_bend_sample *s = cli_malloc(cap * sizeof *s);
  double *disp = cli_malloc(cap * sizeof *disp), *time = cli_malloc(cap * sizeof *time);
  double *force = cli_malloc(cap * sizeof *force);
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
  /* bounds that keep a run finite: a plunger pushes a tube down by less
   * than the span before it has left the supports */
  if (span > 10e3)
    return cli_usage_error("bend", "--span %g: expected at most 10000 mm", span);
  if (travel > span)
    return cli_usage_error("bend", "--travel %g: expected at most the span, %g mm", travel, span);
  const char *const inputs[] = {from ? from : "", model_path ? model_path : "", NULL};
  int rc_same = cli_refuse_overwrite("bend", out_path, "output", inputs);
  if (rc_same)
    return rc_same;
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
      /* the specimen's own geometry goes with its curve; the simulation
       * starts at zero force, so no preload */
      tubedem_measurement_test *o = &out->tests[out->n_tests - 1];
      o->outer_diameter = in->tests[i].outer_diameter;
      o->wall = in->tests[i].wall;
      o->youngs_modulus = in->tests[i].youngs_modulus;
      o->tube_length = in->tests[i].tube_length;
    }
  } else {
    tubedem_bend_def d = base;
    d.span = span * 1e-3;
    d.max_travel = travel * 1e-3;
    d.unload_travel = unload >= 0 ? unload * 1e-3 : -1;
    d.unload_stop_at_zero = unload >= 0;
    d.sample_travel = fmin(d.max_travel / 200.0, 5e-5);
    if (!true_inertia)
      tubedem_bend_def_accelerate(&d);
    else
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

