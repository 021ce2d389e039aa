/* ctest-labels: long physics */
/*
 * The extensions as model changes (tubedem_model_bend_run): neutral values
 * give the baseline, each effect moves the curve the way it should.
 * Accelerated quasi-static bending tests of a PVC tube (0.1 s each).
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

enum { CAP = 4000 };

typedef struct run {
  tubedem_bend_sample s[CAP];
  double disp[CAP];
  size_t n;
  tubedem_bend_result res;
} run;

static void pvc_def(tubedem_bend_def *d, int unload)
{
  tubedem_bend_def_init(d, sizeof *d);
  tubedem_bend_def_table2(d, 6); /* PVC200-10.7 */
  d->tube.inertia_scale = 1000;
  d->rate = 0.01;
  d->max_travel = 6e-3;
  d->sample_travel = 1e-5;
  if (unload) {
    d->unload_travel = 0;
    d->unload_stop_at_zero = 1;
    d->unload_ramp = 3e-4;
  }
}

static void do_run(const tubedem_model *m, const tubedem_bend_def *d, double rate, run *r)
{
  tubedem_error err;
  tubedem_status s = tubedem_model_bend_run(m, d, rate, r->s, CAP, &r->n, r->disp, &r->res, &err);
  if (s != TUBEDEM_OK)
    fprintf(stderr, "run failed: %s\n", err.message);
  assert_int_equal(s, TUBEDEM_OK);
  assert_true(r->n > 100);
}

static void base_model(tubedem_model *m)
{
  tubedem_bend_def d;
  tubedem_bend_def_init(&d, sizeof d);
  tubedem_bend_def_table2(&d, 6);
  tubedem_model_init(m, sizeof *m);
  m->bending = d.bending;
}

static run A, B;

static void test_neutral_is_baseline(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 0);
  tubedem_model m0, m1;
  base_model(&m0);
  m1 = m0;
  /* the extended joint law with every addition neutral, and the plastic-dent
   * contact at ratio 1: other objects, the same physics */
  m1.extensions = (1u << TUBEDEM_EXT_PLASTIC_HINGE) | (1u << TUBEDEM_EXT_PLASTIC_DENTING);
  m1.ext[TUBEDEM_EXT_PLASTIC_HINGE][0] = 0;
  m1.ext[TUBEDEM_EXT_PLASTIC_DENTING][1] = 1.0;
  do_run(&m0, &d, 0, &A);
  do_run(&m1, &d, 0, &B);
  assert_int_equal(A.n, B.n);
  double worst = 0;
  for (size_t i = 0; i < A.n; i++)
    worst = fmax(worst, fabs(A.s[i].force - B.s[i].force));
  /* The same arithmetic in another order (the extended law adds the
   * combined law's output into the kernel's): round-off only, 1e-9 of a
   * 100 N peak. */
  assert_true(worst < 1e-7);
}

static double zero_travel(const run *r)
{
  /* travel where the unloading force first reaches zero */
  size_t jt = 0;
  for (size_t i = 0; i < r->n; i++)
    if (r->s[i].travel > r->s[jt].travel)
      jt = i;
  for (size_t i = jt; i < r->n; i++)
    if (r->s[i].force <= 0)
      return r->s[i].travel;
  return 0;
}

static void test_plastic_hinge_sets(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 1);
  tubedem_model m0, m1;
  base_model(&m0);
  m1 = m0;
  m1.extensions = 1u << TUBEDEM_EXT_PLASTIC_HINGE;
  m1.ext[TUBEDEM_EXT_PLASTIC_HINGE][0] = 0.4;
  do_run(&m0, &d, 0, &A);
  do_run(&m1, &d, 0, &B);
  double z0 = zero_travel(&A), z1 = zero_travel(&B);
  /* a hinge that keeps 40% of the rotation past the buckle leaves a
   * permanent deflection of a good part of a millimetre */
  assert_true(z1 > z0 + 0.2e-3);
}

static void test_viscoelastic_scales_with_rate(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 0);
  tubedem_model m;
  base_model(&m);
  m.extensions = 1u << TUBEDEM_EXT_VISCOELASTIC;
  m.ext[TUBEDEM_EXT_VISCOELASTIC][0] = 0.1;
  do_run(&m, &d, 1e-3, &A);  /* at the reference rate: the baseline */
  do_run(&m, &d, 10e-3, &B); /* ten times faster */
  double ratio = B.res.peak_force / A.res.peak_force;
  /* the moments scale by 10^0.1 = 1.259; the denting springs in series do
   * not, so the force scales a little less: within 3% */
  assert_true(ratio > 1.259 * 0.97 && ratio < 1.259 * 1.005);
}

static void test_yield_and_denting(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 0);
  tubedem_model m0, m1;
  base_model(&m0);
  do_run(&m0, &d, 0, &A);
  m1 = m0;
  m1.extensions = 1u << TUBEDEM_EXT_PRE_PEAK_YIELD;
  /* a yield moment at 75% of the joint moment at the peak (F span / 4) */
  m1.ext[TUBEDEM_EXT_PRE_PEAK_YIELD][0] = 0.75 * A.res.peak_force * d.span / 4.0;
  do_run(&m1, &d, 0, &B);
  assert_true(B.res.peak_force < 0.95 * A.res.peak_force);
  /* early on, far below the yield moment, the curves agree within 2% */
  size_t early = 50; /* 0.5 mm */
  assert_true(fabs(B.s[early].force - A.s[early].force) < 0.02 * A.s[early].force + 0.05);

  m1 = m0;
  m1.extensions = 1u << TUBEDEM_EXT_PLASTIC_DENTING;
  m1.ext[TUBEDEM_EXT_PLASTIC_DENTING][0] = 30.0;
  m1.ext[TUBEDEM_EXT_PLASTIC_DENTING][1] = 0.3;
  do_run(&m1, &d, 0, &B);
  /* a softer dent past 30 N: the rise is less steep beyond that force */
  size_t i = 0;
  while (i < A.n && A.s[i].force < 60)
    i++;
  assert_true(i < A.n && B.s[i].force < A.s[i].force - 1.0);
}

static void test_rig_maps_displacement(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 0);
  tubedem_model m;
  base_model(&m);
  m.extensions = 1u << TUBEDEM_EXT_RIG_COMPLIANCE;
  m.ext[TUBEDEM_EXT_RIG_COMPLIANCE][0] = 3e-6;
  do_run(&m, &d, 0, &A);
  for (size_t i = 0; i < A.n; i += 37)
    assert_true(fabs(A.disp[i] - (A.s[i].travel + 3e-6 * A.s[i].force)) < 1e-15);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_neutral_is_baseline),
      cmocka_unit_test(test_plastic_hinge_sets),
      cmocka_unit_test(test_viscoelastic_scales_with_rate),
      cmocka_unit_test(test_yield_and_denting),
      cmocka_unit_test(test_rig_maps_displacement),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
