/* The bending scene's quasi-static servo (tubedem_bend_def.servo): a run
 * ends in a number of steps its travel bounds, also when the tube never
 * comes to rest. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <math.h>
#include <cmocka.h>

#include "tubedem/tubedem.h"

/* A PVC tube 30.87 x 2.84 mm on a 630 mm span pressed 51 mm in the
 * accelerated mode: past about 40 mm it slides between the supports and
 * goes on moving, so the servo's hold is released by its time-out each
 * time. Held again at once, the plunger crept and the run had not ended
 * after 47 million steps (the time steps for the travel at the prescribed
 * pace: 17 000). It must end having pressed the whole travel, with at most
 * ten times the steps of the prescribed pace (holds before the tube got
 * restless and the starting ramps account for the rest). */
static void test_restless_tube_ends(void **st)
{
  (void)st;
  tubedem_bend_def d;
  assert_int_equal(tubedem_bend_def_init(&d, sizeof d), TUBEDEM_OK);
  d.span = 0.63;
  d.tube.outer_diameter = 0.03087;
  d.tube.wall = 0.002839;
  d.tube.youngs_modulus = 3.385e9;
  d.tube.poisson = 0.38;
  d.tube.mass_per_length = 0.35;
  d.max_travel = 0.051;
  d.sample_travel = 1e-4;
  assert_int_equal(tubedem_bend_def_accelerate(&d), TUBEDEM_OK);
  /* the scale of 1000 the accelerated mode used before it capped slow
   * tubes (test_accelerate_scale): at it this tube does slide through */
  d.tube.inertia_scale = 1000.0;
  enum { CAP = 1000 };
  tubedem_bend_sample *s = calloc(CAP, sizeof *s);
  assert_non_null(s);
  size_t n = 0;
  tubedem_bend_result r;
  r.struct_size = sizeof r;
  tubedem_error err;
  tubedem_status st_ = tubedem_bend_run(&d, s, CAP, &n, &r, &err);
  if (st_ != TUBEDEM_OK)
    fail_msg("tubedem_bend_run: %s", err.message);
  const double pace_steps = d.max_travel / (d.rate * r.dt);
  assert_true((double)r.steps < 10.0 * pace_steps);
  assert_true(n > 2);
  assert_true(fabs(s[n - 1].travel - d.max_travel) < 2.0 * d.sample_travel);
  free(s);
}

int main(void)
{
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_restless_tube_ends)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
