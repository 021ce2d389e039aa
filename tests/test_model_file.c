/*
 * Model files (model_file.h) and the extension tables (extensions.h):
 * round trip, rejected inputs, checks, the rig displacement.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

#define assert_double_equal(a, b, tol) assert_true(fabs((double)(a) - (double)(b)) <= (tol))

static const double DEG = 3.14159265358979323846 / 180.0;

static const char *const good =
    "# tubedem-model 1\n"
    "# a comment\n"
    "law = combined\n"
    "kb_N_m = 242000\n"
    "p_ov_per_m2 = 0.0032\n"
    "theta_b_deg = 0.55\n"
    "b = 107.3\n"
    "theta_b2_deg = 1.06\n"
    "b2_rad = 0.032\n"
    "extensions = seating, rig_compliance\n"
    "seating.gap_mm = 0.4\n"
    "rig_compliance.compliance_mm_per_kN = 2\n";

static void test_parse_and_round_trip(void **state)
{
  (void)state;
  tubedem_model m, back;
  tubedem_error err;
  tubedem_model_init(&m, sizeof m);
  assert_int_equal(tubedem_model_parse(good, strlen(good), "good.model", &m, &err), TUBEDEM_OK);
  assert_double_equal(m.bending.kb, 242000, 0);
  assert_double_equal(m.bending.theta_b, 0.55 * DEG, 1e-15);
  assert_double_equal(m.bending.b2, 0.032, 0);
  assert_int_equal(m.extensions,
                   (1u << TUBEDEM_EXT_SEATING) | (1u << TUBEDEM_EXT_RIG_COMPLIANCE));
  assert_double_equal(m.ext[TUBEDEM_EXT_SEATING][0], 0.4e-3, 1e-18);
  /* a parameter not given takes its neutral value */
  tubedem_extension_param_info pi;
  assert_int_equal(tubedem_extension_param(TUBEDEM_EXT_SEATING, 1, &pi), TUBEDEM_OK);
  assert_double_equal(m.ext[TUBEDEM_EXT_SEATING][1], pi.neutral, 0);
  assert_double_equal(m.ext[TUBEDEM_EXT_RIG_COMPLIANCE][0], 2e-6, 1e-20);

  char path[] = "/tmp/tubedem_model_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(tubedem_model_write(&m, path, "line one\nline two", &err), TUBEDEM_OK);
  tubedem_model_init(&back, sizeof back);
  assert_int_equal(tubedem_model_read(path, &back, &err), TUBEDEM_OK);
  /* 10 significant digits: relative 1e-9 */
  assert_double_equal(back.bending.kb, m.bending.kb, 1e-9 * m.bending.kb);
  assert_double_equal(back.bending.theta_b2, m.bending.theta_b2, 1e-9 * m.bending.theta_b2);
  assert_int_equal(back.extensions, m.extensions);
  assert_double_equal(back.ext[TUBEDEM_EXT_SEATING][1], m.ext[TUBEDEM_EXT_SEATING][1],
                      1e-9 * m.ext[TUBEDEM_EXT_SEATING][1]);
  remove(path);
}

typedef struct bad_model {
  const char *text;
  int line;
  const char *expect;
} bad_model;

#define BASE                                                                                   \
  "law = combined\nkb_N_m = 1e5\np_ov_per_m2 = 0.003\ntheta_b_deg = 0.5\nb = 100\n"           \
  "theta_b2_deg = 1\nb2_rad = 0.03\n"

static const bad_model bad[] = {
    {"", 1, "first line"},
    {"# tubedem-model 2\n" BASE, 1, "version 2"},
    {"# tubedem-model 99999999999\n" BASE, 1, "version 99999999999:"},
    {"# tubedem-model 1x\n" BASE, 1, "expected exactly"},
    {"# tubedem-model 1\nkb_N_m = 0x10\n", 2, "decimal number"},
    {"# tubedem-model 1\nkb_N_m = inf\n", 2, "decimal number"},
    {"# tubedem-model 1\nkb_N_m = nan\n", 2, "decimal number"},
    {"tubedem model\n" BASE, 1, "expected exactly"},
    {"# tubedem-model 1\n" BASE "colour = red\n", 9, "unknown key 'colour'"},
    {"# tubedem-model 1\n" BASE "kb_N_m = 3\n", 9, "repeats"},
    {"# tubedem-model 1\nlaw = combined\nkb_N_m = nan\n", 3, "decimal number"},
    {"# tubedem-model 1\nlaw = linear\n", 2, "combined"},
    {"# tubedem-model 1\n" BASE "extensions = magic\n", 9, "extension 'magic'"},
    {"# tubedem-model 1\n" BASE "extensions = seating\nseating.gap_mm = 50\n", 10, "expected 0"},
    {"# tubedem-model 1\n" BASE "seating.gap_mm = 0.1\n", 10, "not in 'extensions'"},
    {"# tubedem-model 1\nlaw = combined\nkb_N_m = 1e5\n", 4, "missing key 'p_ov_per_m2'"},
    {"# tubedem-model 1\n" BASE "just words\n", 9, "key = value"},
};

static void test_rejections(void **state)
{
  (void)state;
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    tubedem_model m, before;
    tubedem_error err;
    tubedem_model_init(&m, sizeof m);
    before = m;
    tubedem_status s = tubedem_model_parse(bad[i].text, strlen(bad[i].text), "x.model", &m, &err);
    char where[32];
    snprintf(where, sizeof where, "x.model:%d:", bad[i].line);
    if (s != TUBEDEM_E_PARSE || !strstr(err.message, where) || !strstr(err.message, bad[i].expect))
      fprintf(stderr, "case %zu: status %d '%s'\n", i, (int)s, err.message);
    assert_int_equal(s, TUBEDEM_E_PARSE);
    assert_non_null(strstr(err.message, where));
    assert_non_null(strstr(err.message, bad[i].expect));
    assert_memory_equal(&m, &before, sizeof m); /* untouched */
  }
  /* theta_b2 below theta_b is a model error, named */
  const char *t = "# tubedem-model 1\nlaw = combined\nkb_N_m = 1e5\np_ov_per_m2 = 0\n"
                  "theta_b_deg = 2\nb = 100\ntheta_b2_deg = 1\nb2_rad = 0.03\n";
  tubedem_model m;
  tubedem_error err;
  tubedem_model_init(&m, sizeof m);
  assert_int_equal(tubedem_model_parse(t, strlen(t), "y.model", &m, &err), TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "theta_b2"));
}

static void test_extension_tables(void **state)
{
  (void)state;
  static const char *const ids[] = {"rig_compliance", "seating", "plastic_hinge",
                                    "viscoelastic",   "pre_peak_yield", "support_friction",
                                    "plastic_denting", "contact_stiffness", "fracture",
                                    "specimen_variability"};
  assert_int_equal(TUBEDEM_EXT_COUNT, 10);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    assert_string_equal(tubedem_extension_name(e), ids[e]); /* stable identifiers */
    assert_int_equal(tubedem_extension_find(ids[e]), e);
    assert_non_null(tubedem_extension_summary(e));
    int n = tubedem_extension_param_count(e);
    assert_true(n >= 1 && n <= TUBEDEM_EXT_MAX_PARAMS);
    for (int k = 0; k < n; k++) {
      tubedem_extension_param_info pi;
      assert_int_equal(tubedem_extension_param(e, k, &pi), TUBEDEM_OK);
      assert_true(pi.lo < pi.hi && pi.neutral >= pi.lo && pi.neutral <= pi.hi);
      assert_true(!pi.log_scale || pi.lo > 0);
    }
  }
  assert_null(tubedem_extension_name(TUBEDEM_EXT_COUNT));
  assert_int_equal(tubedem_extension_find("friction"), -1);
  tubedem_extension_param_info pi;
  assert_int_equal(tubedem_extension_param(0, 5, &pi), TUBEDEM_E_INVALID);
}

static void test_rig_displacement(void **state)
{
  (void)state;
  tubedem_model m;
  tubedem_model_init(&m, sizeof m);
  assert_double_equal(tubedem_model_rig_displacement(&m, 1e-3, 100, 100), 1e-3, 0);
  m.extensions = 1u << TUBEDEM_EXT_RIG_COMPLIANCE;
  m.ext[TUBEDEM_EXT_RIG_COMPLIANCE][0] = 2e-6; /* 2 mm/kN */
  assert_double_equal(tubedem_model_rig_displacement(&m, 1e-3, 100, 100), 1.2e-3, 1e-15);
  m.extensions |= 1u << TUBEDEM_EXT_SEATING;
  m.ext[TUBEDEM_EXT_SEATING][0] = 0.5e-3;
  m.ext[TUBEDEM_EXT_SEATING][1] = 5.0;
  /* the toe taken up once stays, whatever the force does afterwards */
  double d = tubedem_model_rig_displacement(&m, 1e-3, 0, 100);
  assert_double_equal(d, 1e-3 + 0.5e-3 * (1 - exp(-20.0)), 1e-15);
  tubedem_error err;
  m.ext[TUBEDEM_EXT_SEATING][0] = -1;
  assert_int_equal(tubedem_model_check(&m, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "seating.gap_mm"));
}

static void test_def_from_measurement(void **state)
{
  (void)state;
  const char *text = "# tubedem-measurement 1\n# outer_diameter_mm = 16\n# wall_mm = 1.49\n"
                     "# youngs_modulus_Pa = 3.38e9\n# mass_per_m_kg = 0.094\n"
                     "# support_radius_mm = 10\n# plunger_radius_mm = 12\n"
                     "test,span_mm,rate_mm_s,displacement_mm,force_N\n"
                     "a,200,1,0,0\na,200,1,5,50\na,200,1,8,40\na,200,1,6,20\n"
                     "b,300,2,0,0\nb,300,2,4,30\n";
  tubedem_measurement *ms = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_measurement_parse(text, strlen(text), "m.csv", &ms, &err), TUBEDEM_OK);
  tubedem_bend_def d;
  tubedem_bend_def_init(&d, sizeof d);
  assert_int_equal(tubedem_bend_def_from_measurement(ms, 0, 1, &d, &err), TUBEDEM_OK);
  assert_double_equal(d.span, 0.2, 1e-15);
  assert_double_equal(d.max_travel, 8e-3, 1e-15);
  assert_true(d.unload_travel >= 0 && d.unload_stop_at_zero); /* it unloads to 6 mm */
  assert_double_equal(d.plunger_radius, 12e-3, 1e-15);
  assert_double_equal(d.tube.inertia_scale, 1000, 0);
  assert_int_equal(tubedem_bend_def_from_measurement(ms, 1, 0, &d, &err), TUBEDEM_OK);
  assert_true(d.unload_travel < 0);          /* loading only */
  assert_double_equal(d.rate, 2e-3, 1e-18); /* true rate without acceleration */
  assert_int_equal(tubedem_bend_def_from_measurement(ms, 2, 0, &d, &err), TUBEDEM_E_INVALID);
  tubedem_measurement_destroy(ms);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse_and_round_trip), cmocka_unit_test(test_rejections),
      cmocka_unit_test(test_extension_tables),     cmocka_unit_test(test_rig_displacement),
      cmocka_unit_test(test_def_from_measurement),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
