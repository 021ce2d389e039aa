/* ctest-labels: long physics */
/*
 * The whole bulk scene at N = 100 (about 10^5 steps): the pile settles by
 * the RMS-speed criterion before the time limit, lower than it was placed
 * and no lower than a single close-packed layer; the plate then compresses
 * it to half its height, and the force it meets grows from nothing to well
 * above the pile's weight.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <unistd.h>

#include "mini_pile.h"

static void test_full_run(void **st)
{
  (void)st;
  tubedem_bulk_def d;
  TH_ASSERT_OK(tubedem_bulk_def_init(&d, sizeof d));
  d.threads = 2;
  tubedem_bulk *b = NULL;
  tubedem_error err;
  if (tubedem_bulk_create(&d, &b, &err) != TUBEDEM_OK)
    fail_msg("%s", err.message);
  tubedem_world *w = tubedem_bulk_get_world(b);
  tubedem_status s = tubedem_bulk_advance(b, 2000000, NULL);
  if (s != TUBEDEM_OK)
    fail_msg("advance: %s", tubedem_world_last_error(w));
  tubedem_bulk_info info;
  TH_ASSERT_OK(tubedem_bulk_get_info(b, &info));
  print_message("settled=%d at t = %.3f s (RMS %.3g m/s), pile %.4f m (placed top %.4f m), plate "
                "%.4f m, %zu samples, %llu steps\n",
                info.settled, info.settle_time, info.rms_speed, info.pile_height, info.initial_top,
                info.plate_height, info.n_samples,
                (unsigned long long)tubedem_world_get_step_count(w));
  assert_int_equal(info.phase, TUBEDEM_BULK_DONE);
  assert_int_equal(info.settled, 1);
  assert_true(info.settle_time < d.settle_time_max);
  assert_true(info.pile_height < info.initial_top);
  assert_true(info.pile_height > d.diameter_max); /* more than one layer of the thickest tubes */
  assert_true(info.plate_height <= info.plate_target);

  size_t n = info.n_samples;
  tubedem_bulk_sample *x = malloc(n * sizeof *x);
  TH_ASSERT_OK(tubedem_bulk_get_samples(b, x, n));
  /* weight of the pile: the total of the gravity masses */
  size_t nt;
  TH_ASSERT_OK(tubedem_world_get_tubes(w, NULL, 0, &nt));
  tubedem_tube_id *ids = malloc(nt * sizeof *ids);
  TH_ASSERT_OK(tubedem_world_get_tubes(w, ids, nt, &nt));
  double weight = 0;
  for (size_t i = 0; i < nt; i++) {
    tubedem_tube_info ti;
    TH_ASSERT_OK(tubedem_tube_get_info(w, ids[i], &ti));
    weight += 9.81 * ti.gravity_mass * ti.n_segments;
  }
  free(ids);
  double first = 0, last = 0;
  size_t q = n / 10;
  assert_true(q >= 5);
  for (size_t i = 0; i < q; i++) {
    first += x[i].force / (double)q;
    last += x[n - 1 - i].force / (double)q;
  }
  print_message("weight %.3g N; mean plate force over the first and last tenth %.3g N, %.3g N\n",
                weight, first, last);
  /* The plate starts 1 mm above the pile's highest point and the first
   * sample covers 0.2 mm of travel (1 ms), in which a settled tube (RMS
   * 0.05 m/s) rises by about 0.05 mm: it carries no load. At half height
   * the pile pushes back with many times its weight, and far more than
   * while the plate was only touching its top. */
  assert_true(x[0].force < 0.01 * weight);
  assert_true(last > 5.0 * weight);
  assert_true(last > 10.0 * first);
  for (size_t i = 0; i < n; i++)
    assert_true(isfinite(x[i].force));
  free(x);
  tubedem_bulk_destroy(b);
}

int main(int argc, char **argv)
{
  (void)argc;
  mini_pile_passive_wait(argv);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_full_run),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
