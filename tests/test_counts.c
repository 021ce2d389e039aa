/*
 * Counts made from doubles are checked before any cast: defs whose travel,
 * rate or sample spacing would give a sample count or a step count beyond
 * what the run can hold are refused at once with the field named (they ran
 * forever, and the casts were undefined), and tubedem_bend_sample_count()
 * gives the capacity that holds a whole curve.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <tubedem/tubedem.h>

static void expect_invalid(tubedem_status s, const tubedem_error *err, const char *field)
{
  if (s != TUBEDEM_E_INVALID || !strstr(err->message, field))
    fail_msg("status %d, message '%s': expected TUBEDEM_E_INVALID naming %s", (int)s,
             err->message, field);
}

static void test_bend_counts(void **state)
{
  (void)state;
  tubedem_bend_def d;
  tubedem_bend_def_init(&d, sizeof d);
  tubedem_bend_def_table2(&d, 0);
  tubedem_error err;
  size_t n = 0;
  assert_int_equal(tubedem_bend_sample_count(&d, &n, &err), TUBEDEM_OK);
  assert_int_equal(n, 502); /* 10 mm every 0.02 mm, and both ends */
  /* a travel of 1e300 m: refused before anything runs */
  time_t t0 = time(NULL);
  d.max_travel = 1e300;
  expect_invalid(tubedem_bend_sample_count(&d, &n, &err), &err, "sample_travel");
  expect_invalid(tubedem_bend_run(&d, NULL, 0, NULL, NULL, &err), &err, "sample_travel");
  /* a rate of 1e-300 m/s, and one of 1e-9 m/s (3e11 steps of the paper's
   * dt over 1 mm): more than TUBEDEM_BEND_MAX_STEPS */
  tubedem_bend_def_table2(&d, 0);
  d.max_travel = 1e-3;
  d.rate = 1e-300;
  expect_invalid(tubedem_bend_run(&d, NULL, 0, NULL, NULL, &err), &err, "rate");
  d.rate = 1e-9;
  expect_invalid(tubedem_bend_run(&d, NULL, 0, NULL, NULL, &err), &err, "rate");
  assert_true(time(NULL) - t0 < 30);
  /* a real run records no more than the count says */
  tubedem_bend_def_init(&d, sizeof d);
  tubedem_bend_def_table2(&d, 0);
  d.max_travel = 5e-4;
  d.unload_travel = 2e-4;
  d.tube.inertia_scale = 1000;
  d.rate = 0.01;
  d.sample_travel = 1e-5;
  assert_int_equal(tubedem_bend_sample_count(&d, &n, &err), TUBEDEM_OK);
  assert_int_equal(n, 82); /* 0.8 mm of path every 0.01 mm, and both ends */
  tubedem_bend_sample *s = calloc(n + 10, sizeof *s);
  size_t got = 0;
  if (tubedem_bend_run(&d, s, n + 10, &got, NULL, &err) != TUBEDEM_OK)
    fail_msg("%s", err.message);
  print_message("counted %zu, recorded %zu\n", n, got);
  assert_true(got <= n && got + 2 >= n);
  free(s);
}

static void test_bulk_counts(void **state)
{
  (void)state;
  tubedem_bulk_def d;
  tubedem_bulk_def_init(&d, sizeof d);
  tubedem_bulk *b = NULL;
  tubedem_error err;
  d.box_side = 1e12;
  expect_invalid(tubedem_bulk_create(&d, &b, &err), &err, "box_side");
  assert_null(b);
  tubedem_bulk_def_init(&d, sizeof d);
  d.sample_travel = 1e10;
  expect_invalid(tubedem_bulk_create(&d, &b, &err), &err, "sample_travel");
  assert_null(b);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_bend_counts),
      cmocka_unit_test(test_bulk_counts),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
