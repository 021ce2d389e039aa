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

/* Initial slope dF/dtravel by least squares over travel 0.3 to 1 mm. */
static double initial_slope(const run *r)
{
  double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
  for (size_t i = 0; i < r->n; i++) {
    double x = r->s[i].travel, y = r->s[i].force;
    if (x < 0.3e-3 || x > 1e-3)
      continue;
    sx += x, sy += y, sxx += x * x, sxy += x * y, n++;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

static void test_contact_stiffness_in_series(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 0);
  d.max_travel = 1.5e-3;
  tubedem_model m0, m1;
  base_model(&m0);
  m1 = m0;
  m1.extensions = 1u << TUBEDEM_EXT_CONTACT_STIFFNESS;
  m1.ext[TUBEDEM_EXT_CONTACT_STIFFNESS][0] = 1.0;
  do_run(&m0, &d, 0, &A);
  do_run(&m1, &d, 0, &B);
  /* factor 1 is Eq. 17 itself: the same run to the bit */
  assert_int_equal(A.n, B.n);
  for (size_t i = 0; i < A.n; i++)
    assert_true(A.s[i].force == B.s[i].force);
  /* The denting springs are in series with the bending: the plunger's
   * displacement is the beam's deflection plus the dent under the plunger
   * (F / k_r of the middle segment) plus the mean dent at the supports
   * ((F / 2) / k_r each), so 1/K = 1/K_bend + 1.5 / k_r. Ten times stiffer
   * springs take 0.9 of that 1.5 / k_r away. */
  m1.ext[TUBEDEM_EXT_CONTACT_STIFFNESS][0] = 10.0;
  do_run(&m1, &d, 0, &B);
  tubedem_joint_law *law = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_joint_law_create(tubedem_joint_law_type_combined(), &m0.bending, NULL,
                                            &law, &err),
                   TUBEDEM_OK);
  tubedem_tube_def td = d.tube;
  td.law = law;
  td.length = d.span + 2.0 * td.outer_diameter;
  tubedem_tube_info info;
  assert_int_equal(tubedem_tube_derive(&td, &info, &err), TUBEDEM_OK);
  tubedem_joint_law_destroy(law);
  const double expect = 1.5 * 0.9 / info.k_radial;
  const double got = 1.0 / initial_slope(&A) - 1.0 / initial_slope(&B);
  /* the steel contacts (1e8 N/m) add the same compliance to both; the
   * slope's fit and the chain's own shear take a few per cent */
  assert_true(fabs(got / expect - 1.0) < 0.1);
}

static void test_fracture_drops_force(void **state)
{
  (void)state;
  tubedem_bend_def d;
  pvc_def(&d, 0);
  d.plunger_offset = 3e-4 * d.span;
  d.servo = 2.0;
  tubedem_model m0, m1;
  base_model(&m0);
  do_run(&m0, &d, 0, &A);
  /* break the joints at 60% of the largest angle the intact run reaches
   * before its peak, keeping 30% */
  double amax = 0;
  for (int j = 0; j < A.res.n_joints; j++)
    amax = fmax(amax, A.res.alpha_max[j]);
  m1 = m0;
  m1.extensions = 1u << TUBEDEM_EXT_FRACTURE;
  m1.ext[TUBEDEM_EXT_FRACTURE][0] = 0.02;
  m1.ext[TUBEDEM_EXT_FRACTURE][1] = 0.3;
  do_run(&m1, &d, 0, &B);
  /* Up to the break the curves agree; at it the force falls to about 30%
   * of the intact force within a sample or two (the servo holds the
   * plunger while the tube springs back) and stays below the intact curve. */
  size_t k = 1;
  while (k < B.n && B.s[k].force > 0.6 * B.s[k - 1].force)
    k++;
  assert_true(k < B.n - 5);
  for (size_t i = 0; i + 2 < k; i++)
    assert_true(fabs(B.s[i].force - A.s[i].force) < 1e-6 * fmax(1.0, A.s[i].force));
  assert_true(B.s[k].force < 0.45 * A.s[k].force);
  for (size_t i = k; i < B.n && i < A.n; i++)
    assert_true(B.s[i].force < A.s[i].force);
  (void)amax;
}

static void test_model_draw_population(void **state)
{
  (void)state;
  tubedem_model m, s1, s2;
  base_model(&m);
  tubedem_error err;
  tubedem_model_init(&s1, sizeof s1);
  tubedem_model_init(&s2, sizeof s2);
  /* without the extension the specimen is the model */
  assert_int_equal(tubedem_model_draw(&m, 5, &s1, &err), TUBEDEM_OK);
  assert_memory_equal(&s1, &m, sizeof m);
  m.extensions = 1u << TUBEDEM_EXT_SPECIMEN_VARIABILITY;
  m.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][0] = 0.3;
  m.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][1] = 0.1;
  assert_int_equal(tubedem_model_draw(&m, 5, &s1, &err), TUBEDEM_OK);
  assert_int_equal(tubedem_model_draw(&m, 5, &s2, &err), TUBEDEM_OK);
  assert_memory_equal(&s1, &s2, sizeof s1); /* the same seed, the same specimen */
  assert_int_equal(s1.extensions, 0);
  /* lognormal factors: over 20000 draws the coefficient of variation of kb
   * is 0.3 and of theta_b 0.1 (standard error about 0.5% and 0.6% of
   * them), theta_b2 / theta_b unchanged, the median factor 1 */
  enum { N = 20000 };
  static double fk[N];
  double sk = 0, skk = 0, st = 0, stt = 0;
  for (int i = 0; i < N; i++) {
    assert_int_equal(tubedem_model_draw(&m, (uint64_t)i, &s1, &err), TUBEDEM_OK);
    double a = s1.bending.kb / m.bending.kb, b = s1.bending.theta_b / m.bending.theta_b;
    assert_true(fabs(s1.bending.theta_b2 / s1.bending.theta_b -
                     m.bending.theta_b2 / m.bending.theta_b) < 1e-12);
    fk[i] = a;
    sk += a, skk += a * a, st += b, stt += b * b;
  }
  double mk = sk / N, cvk = sqrt(skk / N - mk * mk) / mk;
  double mt = st / N, cvt = sqrt(stt / N - mt * mt) / mt;
  assert_true(fabs(cvk - 0.3) < 0.015 && fabs(cvt - 0.1) < 0.004);
  int below = 0;
  for (int i = 0; i < N; i++)
    below += fk[i] < 1.0;
  assert_true(abs(below - N / 2) < 300); /* 4 standard deviations of a binomial */
  /* a bad model is refused and the specimen untouched */
  m.bending.kb = -1;
  s2 = s1;
  assert_int_equal(tubedem_model_draw(&m, 1, &s1, &err), TUBEDEM_E_INVALID);
  assert_memory_equal(&s1, &s2, sizeof s1);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_neutral_is_baseline),
      cmocka_unit_test(test_plastic_hinge_sets),
      cmocka_unit_test(test_viscoelastic_scales_with_rate),
      cmocka_unit_test(test_yield_and_denting),
      cmocka_unit_test(test_rig_maps_displacement),
      cmocka_unit_test(test_contact_stiffness_in_series),
      cmocka_unit_test(test_fracture_drops_force),
      cmocka_unit_test(test_model_draw_population),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
