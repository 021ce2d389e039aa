/* tubedem_bend_def_accelerate()'s inertia scale: 1000 for the tubes the
 * accelerated mode is validated on, less for slow ones, whose snap must
 * then leave the tube on its supports. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <math.h>
#include <cmocka.h>

#include "tubedem/tubedem.h"

/* Table 2's ten configurations keep the scale of tests/test_accelerated_mode.c */
static void test_table2_keeps_1000(void **st)
{
  (void)st;
  for (int i = 0; i < TUBEDEM_BEND_TABLE2_COUNT; i++) {
    tubedem_bend_def d;
    assert_int_equal(tubedem_bend_def_init(&d, sizeof d), TUBEDEM_OK);
    assert_int_equal(tubedem_bend_def_table2(&d, i), TUBEDEM_OK);
    assert_int_equal(tubedem_bend_def_accelerate(&d), TUBEDEM_OK);
    assert_true(d.tube.inertia_scale == 1000.0);
  }
}

static void pvc_630(tubedem_bend_def *d)
{
  assert_int_equal(tubedem_bend_def_init(d, sizeof *d), TUBEDEM_OK);
  const double deg = 3.14159265358979323846 / 180.0;
  d->span = 0.63;
  d->tube.outer_diameter = 0.03087;
  d->tube.wall = 0.002839;
  d->tube.youngs_modulus = 3.385e9;
  d->tube.poisson = 0.38;
  d->tube.mass_per_length = 0.35;
  d->bending.kb = 2.512e5;
  d->bending.p_ov = 0.0688;
  d->bending.theta_b = 2.337 * deg;
  d->bending.b = 170.0;
  d->bending.theta_b2 = 3.758 * deg;
  d->bending.b2 = 0.0207;
  d->max_travel = 0.051;
  d->sample_travel = 5e-4;
}

/* A PVC tube 30.87 x 2.84 mm on a 630 mm span, a set that snaps at 33 mm
 * from 375 N. Its scaled first bending period is the cap, 0.34 s:
 * 2 pi sqrt(s M / k) with M the tube's mass and k = 48 E I / span^3,
 * within round-off. At the true inertia (0.5 mm/s) the tube keeps 32 to
 * 39 N after the snap, on its supports; at a scale of 1000 it fell between
 * them and the force was 0 from 34.5 mm on. Every sample after the snap
 * must carry at least a twentieth of the peak (19 N). */
static void test_slow_tube_scaled_down(void **st)
{
  (void)st;
  tubedem_bend_def d;
  pvc_630(&d);
  assert_int_equal(tubedem_bend_def_accelerate(&d), TUBEDEM_OK);
  const double pi = 3.14159265358979323846, D = d.tube.outer_diameter, di = D - 2 * d.tube.wall;
  const double I = pi / 64 * (D * D * D * D - di * di * di * di);
  const double k = 48 * d.tube.youngs_modulus * I / (d.span * d.span * d.span);
  const double M = d.tube.mass_per_length * (d.span + 2 * D);
  const double period = 2 * pi * sqrt(d.tube.inertia_scale * M / k);
  assert_true(d.tube.inertia_scale < 1000.0 && d.tube.inertia_scale > 1.0);
  assert_true(fabs(period - 0.34) < 1e-9);
  enum { CAP = 200 };
  tubedem_bend_sample *s = calloc(CAP, sizeof *s);
  assert_non_null(s);
  size_t n = 0;
  tubedem_bend_result r;
  r.struct_size = sizeof r;
  tubedem_error err;
  if (tubedem_bend_run(&d, s, CAP, &n, &r, &err) != TUBEDEM_OK)
    fail_msg("tubedem_bend_run: %s", err.message);
  assert_true(r.peak_force > 300.0);
  size_t after = 0;
  for (size_t i = 0; i < n; i++)
    if (s[i].travel > r.peak_travel + 1e-3) {
      after++;
      if (!(s[i].force > r.peak_force / 20.0))
        fail_msg("travel %.2f mm: force %.2f N after a peak of %.1f N: the tube left its supports",
                 s[i].travel * 1e3, s[i].force, r.peak_force);
    }
  assert_true(after > 20);
  free(s);
}

int main(void)
{
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_table2_keeps_1000),
                                     cmocka_unit_test(test_slow_tube_scaled_down)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
