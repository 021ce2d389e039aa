/* ctest-labels: long physics */
/*
 * The accelerated quasi-static mode the fits use
 * (tubedem_bend_def_from_measurement(), accelerated) against the paper's
 * test itself: 1 mm/s with the true inertia, past the buckle. Four Table 2
 * configurations (copper and PVC, 200 and 300 mm) to 12 mm of travel; a
 * true-inertia curve takes about 15 s.
 *
 * Tolerances, from the ten configurations measured when the servo and the
 * plunger offset were made (bend.h): the peak within +0.1 to +0.7%; the
 * travel at which the force first falls to half the peak within 0.1 mm;
 * the RMS difference before the peak 0.2 to 0.5% of it, and after the drop
 * 0.2 to 1.5% for copper and PVC at 300 mm, 4 to 5% for PVC at 200 mm (its
 * post-buckle rise is a little steeper). Asserted with room: 1%, 0.2 mm,
 * 1% and 6%. Without the servo and the offset the drop came 0.2 to 2.4 mm
 * late, and the RMS after it was 20 to 35% of the peak.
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

#include <tubedem/tubedem.h>

enum { CAP = 20000 };

typedef struct curve {
  size_t n;
  double travel[CAP], force[CAP];
} curve;

static curve TRUE_C, ACC_C;

/* A measurement of one loading test of Table 2's configuration `cfg`. */
static tubedem_measurement *table2_test(int cfg)
{
  tubedem_bend_def d;
  tubedem_bend_def_init(&d, sizeof d);
  tubedem_bend_def_table2(&d, cfg);
  tubedem_measurement *m = NULL;
  assert_int_equal(tubedem_measurement_create(&m), TUBEDEM_OK);
  m->outer_diameter = d.tube.outer_diameter;
  m->wall = d.tube.wall;
  m->youngs_modulus = d.tube.youngs_modulus;
  m->poisson = d.tube.poisson;
  const double ro = 0.5 * d.tube.outer_diameter, ri = ro - d.tube.wall;
  m->mass_per_length = d.tube.density * 3.14159265358979323846 * (ro * ro - ri * ri);
  m->support_radius = d.support_radius;
  m->plunger_radius = d.plunger_radius;
  m->friction_support = d.friction_support;
  enum { NS = 121 };
  double t[NS], x[NS], f[NS];
  for (int i = 0; i < NS; i++) {
    x[i] = 1e-4 * i; /* to 12 mm */
    t[i] = x[i] / 1e-3;
    f[i] = 0;
  }
  tubedem_error err;
  assert_int_equal(tubedem_measurement_add_test(m, "t", d.span, 1e-3, NS, t, x, f, &err),
                   TUBEDEM_OK);
  return m;
}

static void run(const tubedem_measurement *m, int cfg, int accelerated, curve *c)
{
  tubedem_bend_def d;
  tubedem_bend_def_init(&d, sizeof d);
  tubedem_error err;
  assert_int_equal(tubedem_bend_def_from_measurement(m, 0, accelerated, &d, &err), TUBEDEM_OK);
  tubedem_bend_def t2;
  tubedem_bend_def_init(&t2, sizeof t2);
  tubedem_bend_def_table2(&t2, cfg);
  d.bending = t2.bending;
  d.sample_travel = 2e-5;
  static tubedem_bend_sample s[CAP];
  size_t n = 0;
  tubedem_status st = tubedem_bend_run(&d, s, CAP, &n, NULL, &err);
  if (st != TUBEDEM_OK)
    fail_msg("%s", err.message);
  c->n = 0;
  for (size_t i = 0; i < n && c->n < CAP; i++) {
    c->travel[c->n] = s[i].travel;
    c->force[c->n++] = s[i].force;
  }
}

static double at(const curve *c, double x)
{
  for (size_t i = 1; i < c->n; i++)
    if (c->travel[i] >= x) {
      double w = (x - c->travel[i - 1]) / (c->travel[i] - c->travel[i - 1]);
      return c->force[i - 1] + w * (c->force[i] - c->force[i - 1]);
    }
  return c->force[c->n - 1];
}

static void peak_and_drop(const curve *c, double *peak, double *x_peak, double *x_drop)
{
  size_t ip = 0;
  for (size_t i = 0; i < c->n; i++)
    if (c->force[i] > c->force[ip])
      ip = i;
  *peak = c->force[ip];
  *x_peak = c->travel[ip];
  *x_drop = NAN;
  for (size_t i = ip; i < c->n; i++)
    if (c->force[i] < 0.5 * *peak) {
      *x_drop = c->travel[i];
      break;
    }
}

static void compare(int cfg, double post_tol)
{
  tubedem_measurement *m = table2_test(cfg);
  run(m, cfg, 0, &TRUE_C);
  run(m, cfg, 1, &ACC_C);
  tubedem_measurement_destroy(m);
  double pt, xpt, dt, pa, xpa, da;
  peak_and_drop(&TRUE_C, &pt, &xpt, &dt);
  peak_and_drop(&ACC_C, &pa, &xpa, &da);
  /* before the peak, 0.3 mm clear of the start (the half-cosine ramp) */
  double ss = 0;
  int n = 0;
  for (double x = 3e-4; x < fmin(xpt, xpa) - 3e-4; x += 2e-5, n++)
    ss += pow(at(&ACC_C, x) - at(&TRUE_C, x), 2);
  double pre = sqrt(ss / n) / pt;
  /* after both have dropped, up to where the true-inertia tube leaves the
   * plunger or the curve ends (a copper tube slides off its supports near
   * 11 mm at 1 mm/s, which the accelerated run does not follow) */
  double post = NAN, x_end = TRUE_C.travel[TRUE_C.n - 1] - 1e-4;
  if (isfinite(dt) && isfinite(da)) {
    for (size_t i = 0; i < TRUE_C.n; i++)
      if (TRUE_C.travel[i] > dt + 5e-4 && TRUE_C.force[i] < 0.02 * pt) {
        x_end = TRUE_C.travel[i] - 3e-4;
        break;
      }
    ss = 0;
    n = 0;
    for (double x = fmax(dt, da) + 5e-4; x < x_end; x += 2e-5, n++)
      ss += pow(at(&ACC_C, x) - at(&TRUE_C, x), 2);
    post = n ? sqrt(ss / n) / pt : NAN;
  }
  print_message("%s: peak %.2f N (1 mm/s) %+.2f%%, drop at %.3f mm %+.3f mm, RMS before the "
                "peak %.2f%%, after the drop %.2f%% (to %.1f mm)\n",
                tubedem_bend_table2_label(cfg), pt, 100 * (pa / pt - 1), dt * 1e3,
                (da - dt) * 1e3, 100 * pre, 100 * post, x_end * 1e3);
  assert_true(fabs(pa / pt - 1) < 0.01);
  assert_true(pre < 0.01);
  assert_true(isfinite(dt) == isfinite(da));
  if (isfinite(dt)) {
    assert_true(fabs(da - dt) < 2e-4);
    assert_true(isnan(post) || post < post_tol);
  }
}

static void test_cu200(void **s) { (void)s, compare(0, 0.06); }
static void test_cu300(void **s) { (void)s, compare(5, 0.06); }
static void test_pvc200(void **s) { (void)s, compare(6, 0.06); }
static void test_pvc300(void **s) { (void)s, compare(8, 0.06); }

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_cu200),
      cmocka_unit_test(test_cu300),
      cmocka_unit_test(test_pvc200),
      cmocka_unit_test(test_pvc300),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
