/*
 * The "extended" joint law (tubedem/extensions.h), one joint at a time:
 * with every addition neutral it is the combined law; the pre-peak yield
 * saturates the moment as its formula says; a fracture breaks the joint at
 * its angle for good and leaves the residual fraction of the moment.
 */
#include "test_helpers.h"

#include <tubedem/extensions.h>

/* Table 2's PVC200-10.7 joint: 16 x 1.49 mm, S = 0.232 / 7 m, 20 springs. */
static tubedem_joint_def pvc_def(void) { return th_def_tube(16e-3, 1.49e-3, 0.232 / 7.0, 20); }

static tubedem_bending_params pvc_params(void)
{
  tubedem_bending_params p = th_params_default();
  p.kb = 0.242e6;
  p.p_ov = 0.0032;
  p.theta_b = 0.55 * TH_DEG;
  p.b = 107.3;
  p.theta_b2 = 1.06 * TH_DEG;
  p.b2 = 0.032;
  p.cb = 0;
  return p;
}

static tubedem_joint_law *extended(const tubedem_extended_law_params *ep)
{
  return th_law_make(tubedem_joint_law_type_extended(), ep);
}

/* Bend the joint about x by alpha (at rest), from state `in` into `out`. */
static tubedem_joint_output bend(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                 double alpha, const tubedem_extended_state *in,
                                 tubedem_extended_state *out)
{
  double phi[3] = {alpha, 0, 0};
  tubedem_joint_input ji;
  th_joint_input_simple(&ji, phi);
  return th_eval1(law, def, &ji, in, out);
}

static void test_neutral_is_combined(void **unused)
{
  (void)unused;
  tubedem_joint_def def = pvc_def();
  tubedem_bending_params bp = pvc_params();
  tubedem_extended_law_params ep;
  tubedem_extended_law_params_init(&ep, sizeof ep);
  ep.bending = bp;
  tubedem_joint_law *ext = extended(&ep);
  tubedem_joint_law *comb = th_law_make(tubedem_joint_law_type_combined(), &bp);
  tubedem_extended_state se = {0}, se2;
  tubedem_buckling_state sc = {0}, sc2;
  /* loading past the buckle and back: the moments agree to round-off (the
   * extended law adds the combined law's output into the kernel's) */
  for (int k = 0; k <= 60; k++) {
    double alpha = (k <= 40 ? k : 80 - k) * 0.001;
    double phi[3] = {alpha, 0, 0};
    tubedem_joint_input ji;
    th_joint_input_simple(&ji, phi);
    tubedem_joint_output a = th_eval1(ext, &def, &ji, &se, &se2);
    tubedem_joint_output b = th_eval1(comb, &def, &ji, &sc, &sc2);
    TH_ASSERT_NEAR(a.bend_moment, b.bend_moment, 1e-12 * fmax(1.0, fabs(b.bend_moment)));
    TH_ASSERT_NEAR(a.delta, b.delta, 1e-15);
    se = se2;
    sc = sc2;
  }
  assert_true(se.broken == 0);
  tubedem_joint_law_destroy(ext);
  tubedem_joint_law_destroy(comb);
}

static void test_yield_saturates(void **unused)
{
  (void)unused;
  tubedem_joint_def def = pvc_def();
  tubedem_extended_law_params ep;
  tubedem_extended_law_params_init(&ep, sizeof ep);
  ep.bending = pvc_params();
  ep.bending.theta_b = 10 * TH_DEG; /* no buckle in the range: the elastic moment */
  ep.bending.theta_b2 = 20 * TH_DEG;
  tubedem_joint_law *lin = extended(&ep);
  ep.yield_moment = 2.0;
  tubedem_joint_law *yl = extended(&ep);
  for (double alpha = 0.001; alpha < 0.05; alpha *= 1.4) {
    tubedem_extended_state s0 = {0}, s1;
    double m = bend(lin, &def, alpha, &s0, &s1).bend_moment;
    double y = bend(yl, &def, alpha, &s0, &s1).bend_moment;
    /* m / (1 + (m / M_y)^4)^(1/4): below M_y by 1/4 (m/M_y)^4 at small m,
     * never above M_y */
    double want = m / pow(1.0 + pow(fabs(m) / 2.0, TUBEDEM_YIELD_SHARPNESS),
                          1.0 / TUBEDEM_YIELD_SHARPNESS);
    TH_ASSERT_REL(y, want, 1e-12);
    assert_true(fabs(y) < 2.0);
  }
  tubedem_joint_law_destroy(lin);
  tubedem_joint_law_destroy(yl);
}

static void test_fracture_is_for_good(void **unused)
{
  (void)unused;
  tubedem_joint_def def = pvc_def();
  tubedem_extended_law_params ep;
  tubedem_extended_law_params_init(&ep, sizeof ep);
  ep.bending = pvc_params();
  tubedem_joint_law *intact = extended(&ep);
  ep.fracture_angle = 0.0115;
  ep.fracture_residual = 0.25;
  tubedem_joint_law *brittle = extended(&ep);
  tubedem_extended_state si = {0}, sb = {0}, ti, tb;
  /* up to 0.02 rad and back to 0.005: before the angle the two agree
   * exactly; from it on the brittle joint carries a quarter, also when it
   * unbends below the angle again (the crack does not heal) */
  for (int k = 1; k <= 35; k++) {
    double alpha = (k <= 20 ? k : 40 - k) * 0.001;
    tubedem_joint_output a = bend(intact, &def, alpha, &si, &ti);
    tubedem_joint_output b = bend(brittle, &def, alpha, &sb, &tb);
    int broken = k >= 12;
    assert_int_equal(tb.broken != 0, broken);
    TH_ASSERT_NEAR(b.bend_moment, (broken ? 0.25 : 1.0) * a.bend_moment,
                   1e-12 * fmax(1.0, fabs(a.bend_moment)));
    /* the plastic flattening still follows the whole joint's angle */
    TH_ASSERT_NEAR(b.delta, a.delta, 1e-15);
    si = ti;
    sb = tb;
  }
  /* residual 0: nothing carried at all */
  ep.fracture_residual = 0;
  tubedem_joint_law *clean = extended(&ep);
  tubedem_extended_state s0 = {0}, s1;
  assert_true(bend(clean, &def, 0.013, &s0, &s1).bend_moment == 0);
  /* out of range is refused, naming the field */
  tubedem_joint_law *bad = NULL;
  tubedem_error err;
  ep.fracture_residual = 1.5;
  assert_int_equal(tubedem_joint_law_create(tubedem_joint_law_type_extended(), &ep, NULL, &bad,
                                            &err),
                   TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "fracture_residual"));
  assert_null(bad);
  ep.fracture_residual = 0.5;
  ep.fracture_angle = NAN;
  assert_int_equal(tubedem_joint_law_create(tubedem_joint_law_type_extended(), &ep, NULL, &bad,
                                            &err),
                   TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "fracture_angle"));
  tubedem_joint_law_destroy(intact);
  tubedem_joint_law_destroy(brittle);
  tubedem_joint_law_destroy(clean);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_neutral_is_combined),
      cmocka_unit_test(test_yield_saturates),
      cmocka_unit_test(test_fracture_is_for_good),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
