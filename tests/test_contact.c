/* ctest-labels: unit contact */
/*
 * The contact laws and the contact model objects, through the public API.
 *
 * Expected values are computed here from the formulas the header and
 * src/contact/laws.c document (series springs, Hertz, the dashpot, Werner and
 * Haff's law); the tolerances are a few units of rounding of the operations
 * involved unless a comment says otherwise.
 *
 * About 800 lines for one concern: the two built-in laws share one kernel
 * and one parameter block, so their cases (normal law, denting in series,
 * dashpot, friction, stiffness bounds, NaN propagation, bad parameters)
 * are one suite.
 */
#include "test_helpers.h"

#include <stdlib.h>

#include <tubedem/contact_model.h>

/* Relative tolerance for a closed form evaluated here and in the library in
 * possibly different operation order: each of the ~6 roundings contributes
 * at most half an ulp. */
#define REL_FORMULA (8 * TH_EPS)

static tubedem_contact_params default_params(void)
{
  tubedem_contact_params p;
  assert_int_equal(tubedem_contact_params_init(&p, sizeof p), TUBEDEM_OK);
  return p;
}

static tubedem_contact_model *make_model(const tubedem_contact_law_type *type,
                                         const tubedem_contact_params *p)
{
  tubedem_contact_model *m = NULL;
  tubedem_error err;
  tubedem_status s = tubedem_contact_model_create(type, p, NULL, &m, &err);
  if (s != TUBEDEM_OK)
    fail_msg("create failed: %s", err.message);
  assert_non_null(m);
  return m;
}

/* A contact at rest along normal n with the given overlap, two deformable
 * tubes of 5 mm radius and 10 g each. */
static tubedem_contact_input make_input(const double *n, double overlap, double k_dent_a,
                                        double k_dent_b)
{
  tubedem_contact_input in;
  memset(&in, 0, sizeof in);
  th_v3_copy(in.normal, n);
  in.overlap = overlap;
  in.radius_a = 0.005;
  in.radius_b = 0.005;
  in.k_dent_a = k_dent_a;
  in.k_dent_b = k_dent_b;
  in.mass_a = 0.01;
  in.mass_b = 0.01;
  return in;
}

static tubedem_contact_output eval1(const tubedem_contact_model *m, const tubedem_contact_input *in)
{
  tubedem_contact_output out;
  TH_ASSERT_OK(tubedem_contact_evaluate(m, 1, in, &out));
  return out;
}

static const double EZ[3] = {0, 0, 1};

/* ------------------------------------------------------------------------ */

static void test_params_defaults(void **state)
{
  (void)state;
  tubedem_contact_params p;
  memset(&p, 0xab, sizeof p);
  assert_int_equal(tubedem_contact_params_init(&p, sizeof p), TUBEDEM_OK);
  /* The header's documented defaults, exactly (they are literals). */
  assert_int_equal(p.struct_size, sizeof p);
  assert_true(p.k_n == 1e7);
  assert_true(p.youngs_modulus == 1e9);
  assert_true(p.damping_ratio == 0.3);
  assert_true(p.friction == 0.4);
  assert_true(p.gamma_t == 200.0);
  assert_int_equal(p.denting, 1);
  assert_int_equal(tubedem_contact_params_init(&p, sizeof p - 1), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_contact_params_init(NULL, sizeof p), TUBEDEM_E_INVALID);
}

static void test_type_find(void **state)
{
  (void)state;
  const tubedem_contact_law_type *lin = tubedem_contact_law_type_linear();
  const tubedem_contact_law_type *hz = tubedem_contact_law_type_hertz();
  assert_ptr_equal(tubedem_contact_law_type_find("linear"), lin);
  assert_ptr_equal(tubedem_contact_law_type_find("hertz"), hz);
  assert_null(tubedem_contact_law_type_find("Hertz2"));
  assert_null(tubedem_contact_law_type_find(NULL));
  assert_string_equal(lin->name, "linear");
  assert_string_equal(hz->name, "hertz");
  assert_int_equal(lin->abi_version, TUBEDEM_CONTACT_LAW_ABI);
  assert_int_equal(lin->params_size, sizeof(tubedem_contact_params));

  tubedem_contact_params p = default_params();
  tubedem_contact_model *m = make_model(hz, &p);
  assert_ptr_equal(tubedem_contact_model_get_type(m), hz);
  /* params are copied: changing the caller's block afterwards changes nothing */
  p.friction = 0.9;
  const tubedem_contact_params *q = tubedem_contact_model_get_params(m);
  assert_true(q->friction == 0.4);
  tubedem_contact_model_destroy(m);
  tubedem_contact_model_destroy(NULL);
  assert_null(tubedem_contact_model_get_type(NULL));
  assert_null(tubedem_contact_model_get_params(NULL));
}

/* Linear law: the three springs in series, F = k_series d. */
static void test_linear_series(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.k_n = 1e6;
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_linear(), &p);
  th_rng rng = th_rng_make(11);
  for (int i = 0; i < 20; i++) {
    double n[3];
    th_random_unit(&rng, n);
    double d = th_uniform(&rng, 1e-7, 1e-3);
    double ka = 1e6 * pow(10.0, th_uniform(&rng, -2, 2));
    double kb = 1e6 * pow(10.0, th_uniform(&rng, -2, 2));
    tubedem_contact_input in = make_input(n, d, ka, kb);
    tubedem_contact_output o = eval1(m, &in);
    double ks = 1.0 / (1.0 / p.k_n + 1.0 / ka + 1.0 / kb);
    TH_ASSERT_REL(o.normal_force, ks * d, REL_FORMULA);
    for (int j = 0; j < 3; j++) /* at rest the force is along n only */
      TH_ASSERT_NEAR(o.force[j], ks * d * n[j], REL_FORMULA * ks * d);
    /* the dents carry the same force: their share is F/ka + F/kb */
    TH_ASSERT_REL(o.dent, ks * d * (1.0 / ka + 1.0 / kb), REL_FORMULA);
    TH_ASSERT_REL(o.energy, 0.5 * ks * d * d, REL_FORMULA);
    assert_true(o.tangential_force == 0.0);
    assert_int_equal(o.sliding, 0);
  }
  /* Rigid bodies and denting off both leave the contact spring alone. */
  tubedem_contact_input in = make_input(EZ, 1e-4, INFINITY, INFINITY);
  tubedem_contact_output o = eval1(m, &in);
  TH_ASSERT_REL(o.normal_force, p.k_n * 1e-4, REL_FORMULA);
  assert_true(o.dent == 0.0);
  tubedem_contact_model_destroy(m);

  p.denting = 0;
  m = make_model(tubedem_contact_law_type_linear(), &p);
  in = make_input(EZ, 1e-4, 1e5, 1e5);
  o = eval1(m, &in);
  TH_ASSERT_REL(o.normal_force, p.k_n * 1e-4, REL_FORMULA);
  assert_true(o.dent == 0.0);
  tubedem_contact_model_destroy(m);
}

/* Three equal springs in series: each takes a third of the overlap. */
static void test_linear_equal_dents(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_linear(), &p);
  double d = 3e-4;
  tubedem_contact_input in = make_input(EZ, d, p.k_n, p.k_n);
  tubedem_contact_output o = eval1(m, &in);
  TH_ASSERT_REL(o.normal_force, p.k_n * d / 3.0, REL_FORMULA);
  TH_ASSERT_REL(o.dent, 2.0 * d / 3.0, REL_FORMULA);
  tubedem_contact_model_destroy(m);
}

static double hertz_k(double e, double ra, double rb)
{
  /* The documented choice for crossed cylinders: R* = sqrt(Ra Rb); a flat
   * (INFINITY) leaves the curved body's radius. */
  double r = isinf(ra) ? rb : (isinf(rb) ? ra : sqrt(ra * rb));
  return 4.0 / 3.0 * e * sqrt(r);
}

static void test_hertz_rigid(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.youngs_modulus = 60e9;
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_hertz(), &p);
  const double radii[][2] = {{0.005, 0.005}, {0.004, 0.0075}, {0.005, INFINITY}, {INFINITY, 0.01}};
  for (size_t i = 0; i < sizeof radii / sizeof radii[0]; i++) {
    for (double d = 1e-8; d < 1e-3; d *= 7.3) {
      tubedem_contact_input in = make_input(EZ, d, INFINITY, INFINITY);
      in.radius_a = radii[i][0];
      in.radius_b = radii[i][1];
      tubedem_contact_output o = eval1(m, &in);
      double k = hertz_k(p.youngs_modulus, in.radius_a, in.radius_b);
      TH_ASSERT_REL(o.normal_force, k * pow(d, 1.5), REL_FORMULA);
      TH_ASSERT_REL(o.energy, 0.4 * k * pow(d, 2.5), REL_FORMULA);
      assert_true(o.dent == 0.0);
      /* tangent stiffness dF/dd = (3/2) K sqrt(d) */
      double kb, cb;
      TH_ASSERT_OK(tubedem_contact_stiffness_bound(m, &in, &kb, &cb));
      TH_ASSERT_REL(kb, 1.5 * k * sqrt(d), REL_FORMULA);
    }
  }
  /* denting off ignores the dent springs */
  p.denting = 0;
  tubedem_contact_model *m0 = make_model(tubedem_contact_law_type_hertz(), &p);
  tubedem_contact_input in = make_input(EZ, 1e-5, 1e3, 1e3);
  tubedem_contact_output o = eval1(m0, &in);
  TH_ASSERT_REL(o.normal_force, hertz_k(p.youngs_modulus, 0.005, 0.005) * pow(1e-5, 1.5),
                REL_FORMULA);
  tubedem_contact_model_destroy(m0);
  tubedem_contact_model_destroy(m);
}

/* Hertz in series with the dents: d = d_c + F(d_c) (1/ka + 1/kb). The
 * contact's share is recovered here from the force (d_c = (F/K)^(2/3)), so
 * the check does not lean on how the library reports dent. */
static void test_hertz_series(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.youngs_modulus = 60e9;
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_hertz(), &p);
  double k = hertz_k(p.youngs_modulus, 0.005, 0.005);
  int cases = 0;
  /* dent stiffnesses from far softer to far stiffer than the Hertz contact
   * (whose tangent stiffness here is 1e5..1e8 N/m) */
  for (double kd = 1e2; kd <= 1e12; kd *= 10) {
    for (double d = 1e-8; d < 1e-3; d *= 9.1) {
      tubedem_contact_input in = make_input(EZ, d, kd, 3.0 * kd);
      tubedem_contact_output o = eval1(m, &in);
      double s = 1.0 / kd + 1.0 / (3.0 * kd);
      double f = o.normal_force;
      double dc = pow(f / k, 2.0 / 3.0);
      /* 1e-12: the solver stops within 4 ulps of sqrt(d_c); recomputing
       * d_c through pow and F s costs a few more ulps of d. */
      TH_ASSERT_NEAR(dc + f * s, d, 1e-12 * d);
      TH_ASSERT_NEAR(o.dent, f * s, 1e-12 * d);
      TH_ASSERT_REL(o.energy, 0.4 * k * pow(dc, 2.5) + 0.5 * f * f * s, 1e-11);
      assert_true(f > 0.0);
      cases++;
    }
  }
  assert_true(cases > 50);
  tubedem_contact_model_destroy(m);
}

/* The stiffness bound agrees with the slope of the force (the series
 * tangent stiffness), and Hertz's bound is not 0 at first touch. */
static void test_stiffness_bound(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.youngs_modulus = 60e9;
  p.damping_ratio = 0.2;
  p.gamma_t = 0.0; /* the damping bound is then the dashpot's */
  const tubedem_contact_law_type *types[2] = {tubedem_contact_law_type_linear(),
                                              tubedem_contact_law_type_hertz()};
  for (int ti = 0; ti < 2; ti++) {
    tubedem_contact_model *m = make_model(types[ti], &p);
    double d = 2e-5, h = 1e-3 * d;
    tubedem_contact_input in = make_input(EZ, d, 2e6, 5e6);
    tubedem_contact_input ip = in, im = in;
    ip.overlap = d + h;
    im.overlap = d - h;
    double fd = (eval1(m, &ip).normal_force - eval1(m, &im).normal_force) / (2 * h);
    double k, c;
    TH_ASSERT_OK(tubedem_contact_stiffness_bound(m, &in, &k, &c));
    /* central difference: truncation O(h^2/d^2) ~ 1e-6 for the Hertz
     * curvature, rounding eps F / h ~ 1e-13 */
    TH_ASSERT_REL(k, fd, 1e-5);
    TH_ASSERT_REL(c, 2 * p.damping_ratio * sqrt(k * 0.005), 1e-14);
    in.overlap = 0.0;
    TH_ASSERT_OK(tubedem_contact_stiffness_bound(m, &in, &k, &c));
    assert_true(k > 0.0 && isfinite(k));
    assert_true(c > 0.0 && isfinite(c));
    tubedem_contact_model_destroy(m);
  }
}

/* The dashpot c = 2 zeta sqrt(k_eff m_red), with INFINITY a kinematic body,
 * plus the dent dampers charged as c_dent (k_eff/k_dent)^2. */
static void test_dashpot_value(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.k_n = 2e6;
  p.damping_ratio = 0.25;
  p.gamma_t = 0.0;
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_linear(), &p);
  double ka = 4e6, kb = 8e6, d = 1e-4;
  double ks = 1.0 / (1.0 / p.k_n + 1.0 / ka + 1.0 / kb);
  const double masses[][2] = {{0.01, 0.03}, {INFINITY, 0.02}, {0.05, INFINITY}};
  for (size_t i = 0; i < 3; i++) {
    double ma = masses[i][0], mb = masses[i][1];
    double mred = isinf(ma) ? mb : (isinf(mb) ? ma : ma * mb / (ma + mb));
    for (int with_dent_dampers = 0; with_dent_dampers < 2; with_dent_dampers++) {
      tubedem_contact_input in = make_input(EZ, d, ka, kb);
      in.mass_a = ma;
      in.mass_b = mb;
      double c = 2 * p.damping_ratio * sqrt(ks * mred);
      if (with_dent_dampers) {
        in.c_dent_a = 30.0;
        in.c_dent_b = 70.0;
        c += 30.0 * (ks / ka) * (ks / ka) + 70.0 * (ks / kb) * (ks / kb);
      }
      double f0 = eval1(m, &in).normal_force;
      /* approaching at a speed where the dashpot force is about F_el, so
       * the difference below loses at most a bit */
      double vn = -ks * d / c;
      in.rel_vel[2] = vn;
      double f1 = eval1(m, &in).normal_force;
      TH_ASSERT_REL(f1 - f0, -c * vn, 1e-14);
      double k, cb;
      TH_ASSERT_OK(tubedem_contact_stiffness_bound(m, &in, &k, &cb));
      TH_ASSERT_REL(cb, c, 1e-14);
      TH_ASSERT_REL(k, ks, REL_FORMULA);
    }
  }
  tubedem_contact_model_destroy(m);
  /* a Werner-Haff coefficient above the dashpot is the damping bound: the
   * explicit step must resolve it too */
  p.gamma_t = 1e5;
  m = make_model(tubedem_contact_law_type_linear(), &p);
  tubedem_contact_input in = make_input(EZ, d, ka, kb);
  in.mass_a = 0.01;
  in.mass_b = 0.02;
  double k, cb;
  TH_ASSERT_OK(tubedem_contact_stiffness_bound(m, &in, &k, &cb));
  assert_true(cb == p.gamma_t);
  tubedem_contact_model_destroy(m);
}

/* The dashpot never adds energy: its force (total minus elastic) times the
 * normal relative velocity is <= 0, also where the total is clamped at 0 on
 * separating bodies. Friction never adds energy either. The signs are exact:
 * no tolerance is needed or given. */
static void test_damping_dissipates(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.youngs_modulus = 60e9;
  p.damping_ratio = 0.7;
  const tubedem_contact_law_type *types[2] = {tubedem_contact_law_type_linear(),
                                              tubedem_contact_law_type_hertz()};
  th_rng rng = th_rng_make(5);
  int clamped = 0, approaching = 0;
  for (int ti = 0; ti < 2; ti++) {
    tubedem_contact_model *m = make_model(types[ti], &p);
    for (int i = 0; i < 2000; i++) {
      double n[3], vt[3];
      th_random_unit(&rng, n);
      double d = pow(10.0, th_uniform(&rng, -8, -3));
      tubedem_contact_input in = make_input(n, d, pow(10.0, th_uniform(&rng, 4, 8)),
                                            i % 3 ? pow(10.0, th_uniform(&rng, 4, 8)) : INFINITY);
      in.c_dent_a = th_uniform(&rng, 0, 50);
      in.c_dent_b = th_uniform(&rng, 0, 50);
      in.mass_a = i % 5 ? th_uniform(&rng, 1e-3, 1) : INFINITY;
      double fel = eval1(m, &in).normal_force;
      double vn = (th_rand(&rng) - 0.5) * pow(10.0, th_uniform(&rng, -4, 2));
      th_random_vec(&rng, 1.0, vt);
      th_axpy(vt, -th_dot(vt, n), n);
      th_v3_copy(in.rel_vel, vt);
      th_axpy(in.rel_vel, vn, n);
      tubedem_contact_output o = eval1(m, &in);
      assert_true(o.normal_force >= 0.0);
      TH_ASSERT_LE((o.normal_force - fel) * vn, 0.0);
      /* friction's power on the slip; the tangential force is recovered
       * as force - F_n n, which leaves rounding of eps F_n along n, hence
       * the dot product with v_t alone and a rounding-sized allowance */
      double ft[3];
      th_v3_copy(ft, o.force);
      th_axpy(ft, -o.normal_force, n);
      TH_ASSERT_LE(th_dot(ft, vt), 16 * TH_EPS * o.normal_force * th_norm(vt));
      clamped += (o.normal_force == 0.0);
      approaching += (vn < 0 && o.normal_force > fel);
    }
    tubedem_contact_model_destroy(m);
  }
  /* both branches were exercised */
  assert_true(clamped > 10);
  assert_true(approaching > 10);
}

/* Werner-Haff: F_t = -gamma_t v_t below the cap, -mu F_n v_t/|v_t| at it. */
static void test_werner_haff(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  p.damping_ratio = 0.0;
  p.gamma_t = 100.0;
  p.friction = 0.4;
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_linear(), &p);
  double n[3] = {0.6, 0.0, 0.8}, t1[3] = {0.8, 0.0, -0.6}, t2[3] = {0, 1, 0};
  double d = 1e-4; /* F_n = 1e7 * 1e-4 / 3 with equal dents: 333 N, cap 133 N */
  tubedem_contact_input in = make_input(n, d, p.k_n, p.k_n);
  double fn = eval1(m, &in).normal_force;
  double cap = p.friction * fn;
  /* slip speeds well below and well above the cap's gamma_t |v_t| = mu F_n */
  double speeds[] = {1e-6, 0.1, 0.5 * cap / p.gamma_t, 2.0 * cap / p.gamma_t, 100.0};
  for (size_t i = 0; i < sizeof speeds / sizeof speeds[0]; i++) {
    double v = speeds[i], dir[3];
    th_v3_copy(dir, t1);
    th_scale(dir, dir, 0.6);
    th_axpy(dir, 0.8, t2); /* a unit tangent */
    /* an approach speed too (scaled with v so that removing it from v_t
     * costs rounding of v only): the normal part must not leak into v_t */
    th_scale(in.rel_vel, dir, v);
    th_axpy(in.rel_vel, -0.5 * v, n);
    tubedem_contact_output o = eval1(m, &in);
    assert_true(o.normal_force == fn); /* no dashpot: zeta = 0 */
    double expect = p.gamma_t * v < cap ? p.gamma_t * v : cap;
    if (p.gamma_t * v < cap) {
      TH_ASSERT_REL(o.tangential_force, p.gamma_t * v, REL_FORMULA);
      assert_int_equal(o.sliding, 0);
    } else {
      /* the library's cap is exactly friction * normal_force */
      assert_true(o.tangential_force == p.friction * o.normal_force);
      assert_int_equal(o.sliding, 1);
    }
    for (int j = 0; j < 3; j++)
      TH_ASSERT_NEAR(o.force[j], fn * n[j] - expect * dir[j], REL_FORMULA * fn);
  }
  /* Normal velocity alone gives no tangential force. */
  th_scale(in.rel_vel, n, -0.01);
  tubedem_contact_output o = eval1(m, &in);
  TH_ASSERT_NEAR(o.tangential_force, 0.0, 1e-12 * fn); /* v_t is rounding only */
  tubedem_contact_model_destroy(m);
}

/* The force on B points along +n: B is pushed away from A. */
static void test_force_direction(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  const tubedem_contact_law_type *types[2] = {tubedem_contact_law_type_linear(),
                                              tubedem_contact_law_type_hertz()};
  th_rng rng = th_rng_make(3);
  for (int ti = 0; ti < 2; ti++) {
    tubedem_contact_model *m = make_model(types[ti], &p);
    for (int i = 0; i < 50; i++) {
      double n[3];
      th_random_unit(&rng, n);
      tubedem_contact_input in = make_input(n, th_uniform(&rng, 1e-6, 1e-3), 1e6, INFINITY);
      tubedem_contact_output o = eval1(m, &in);
      assert_true(o.normal_force > 0.0);
      TH_ASSERT_REL(th_dot(o.force, n), o.normal_force, REL_FORMULA);
      TH_ASSERT_REL(th_norm(o.force), o.normal_force, REL_FORMULA);
    }
    tubedem_contact_model_destroy(m);
  }
}

static void test_no_overlap_no_force(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  const tubedem_contact_law_type *types[2] = {tubedem_contact_law_type_linear(),
                                              tubedem_contact_law_type_hertz()};
  for (int ti = 0; ti < 2; ti++) {
    tubedem_contact_model *m = make_model(types[ti], &p);
    double overlaps[] = {0.0, -1e-12, -1e-3};
    for (int i = 0; i < 3; i++) {
      tubedem_contact_input in = make_input(EZ, overlaps[i], 1e6, 1e6);
      th_v3_set(in.rel_vel, 0.3, -0.2, -5.0); /* approaching and slipping */
      tubedem_contact_output o;
      memset(&o, 0x7f, sizeof o); /* the kernel must overwrite everything */
      TH_ASSERT_OK(tubedem_contact_evaluate(m, 1, &in, &o));
      for (int j = 0; j < 3; j++)
        assert_true(o.force[j] == 0.0);
      assert_true(o.normal_force == 0.0 && o.tangential_force == 0.0);
      assert_true(o.dent == 0.0 && o.energy == 0.0);
      assert_int_equal(o.sliding, 0);
    }
    tubedem_contact_model_destroy(m);
  }
}

/* A batch gives what one-by-one calls give, bit for bit. */
static void test_batch(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  tubedem_contact_model *m = make_model(tubedem_contact_law_type_hertz(), &p);
  tubedem_contact_input in[5];
  tubedem_contact_output out[5];
  th_rng rng = th_rng_make(9);
  for (int i = 0; i < 5; i++) {
    double n[3];
    th_random_unit(&rng, n);
    in[i] = make_input(n, th_uniform(&rng, -1e-4, 1e-4), 1e6, 2e6);
    th_random_vec(&rng, 0.1, in[i].rel_vel);
  }
  TH_ASSERT_OK(tubedem_contact_evaluate(m, 5, in, out));
  for (int i = 0; i < 5; i++) {
    tubedem_contact_output o = eval1(m, &in[i]);
    assert_memory_equal(&o, &out[i], sizeof o);
  }
  TH_ASSERT_OK(tubedem_contact_evaluate(m, 0, NULL, NULL));
  assert_int_equal(tubedem_contact_evaluate(NULL, 1, in, out), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_contact_evaluate(m, 1, NULL, out), TUBEDEM_E_INVALID);
  tubedem_contact_model_destroy(m);
}

/* ------------------------------------------------------------------------ */
/* Errors                                                                    */
/* ------------------------------------------------------------------------ */

#define SENTINEL ((tubedem_contact_model *)(uintptr_t)0x5151)

static void expect_rejected(const tubedem_contact_law_type *type, const void *params,
                            tubedem_status want, const char *name)
{
  tubedem_contact_model *m = SENTINEL;
  tubedem_error err;
  tubedem_status s = tubedem_contact_model_create(type, params, NULL, &m, &err);
  if (s != want)
    fail_msg("expected status %d for '%s', got %d (%s)", (int)want, name, (int)s, err.message);
  assert_int_equal(err.status, want);
  assert_ptr_equal(m, SENTINEL);
  if (!strstr(err.message, name))
    fail_msg("message '%s' does not name '%s'", err.message, name);
}

static void test_param_errors(void **state)
{
  (void)state;
  const tubedem_contact_law_type *lin = tubedem_contact_law_type_linear();
  const tubedem_contact_law_type *hz = tubedem_contact_law_type_hertz();
  const double bad_pos[] = {-3.0, 0.0, NAN, INFINITY};
  const double bad_nonneg[] = {-1e-9, NAN, INFINITY, -INFINITY};
  for (int i = 0; i < 4; i++) {
    tubedem_contact_params p = default_params();
    p.k_n = bad_pos[i];
    expect_rejected(lin, &p, TUBEDEM_E_INVALID, "k_n");
    p = default_params();
    p.youngs_modulus = bad_pos[i];
    expect_rejected(hz, &p, TUBEDEM_E_INVALID, "youngs_modulus");
    const tubedem_contact_law_type *both[2] = {lin, hz};
    for (int t = 0; t < 2; t++) {
      p = default_params();
      p.damping_ratio = bad_nonneg[i];
      expect_rejected(both[t], &p, TUBEDEM_E_INVALID, "damping_ratio");
      p = default_params();
      p.friction = bad_nonneg[i];
      expect_rejected(both[t], &p, TUBEDEM_E_INVALID, "friction");
      p = default_params();
      p.gamma_t = bad_nonneg[i];
      expect_rejected(both[t], &p, TUBEDEM_E_INVALID, "gamma_t");
    }
  }
  tubedem_contact_params p = default_params();
  p.denting = 2;
  expect_rejected(lin, &p, TUBEDEM_E_INVALID, "denting");
  p = default_params();
  p.struct_size = sizeof p - 8;
  expect_rejected(hz, &p, TUBEDEM_E_INVALID, "struct_size");
  expect_rejected(lin, NULL, TUBEDEM_E_INVALID, "params");
  expect_rejected(NULL, &p, TUBEDEM_E_INVALID, "type");

  /* The message carries the value and the expectation, as check.h words it. */
  p = default_params();
  p.k_n = -3;
  tubedem_contact_model *m = SENTINEL;
  tubedem_error err;
  assert_int_equal(tubedem_contact_model_create(lin, &p, NULL, &m, &err), TUBEDEM_E_INVALID);
  assert_string_equal(err.message, "k_n = -3 N/m: expected a finite value > 0");
  /* The unused stiffness of the other law is not checked. */
  p.youngs_modulus = 1e9;
  m = NULL;
  assert_int_equal(tubedem_contact_model_create(hz, &p, NULL, &m, &err), TUBEDEM_OK);
  assert_int_equal(err.status, TUBEDEM_OK);
  assert_string_equal(err.message, "");
  tubedem_contact_model_destroy(m);
  /* out NULL */
  p = default_params();
  assert_int_equal(tubedem_contact_model_create(lin, &p, NULL, NULL, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "out"));
}

/* A user law, written against the public header only. Its parameters carry
 * a pointer to a counter so that destroy can be observed without globals. */
typedef struct user_params {
  double force;
  int *destroyed;
} user_params;

static tubedem_status user_check(const void *params, tubedem_error *err)
{
  const user_params *u = params;
  if (!(u->force >= 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "force = %g N: expected >= 0", u->force);
  return TUBEDEM_OK;
}
static void user_evaluate(const void *params, size_t count, const tubedem_contact_input *in,
                          tubedem_contact_output *out)
{
  const user_params *u = params;
  for (size_t i = 0; i < count; i++) {
    out[i].normal_force = u->force;
    th_scale(out[i].force, in[i].normal, u->force);
  }
}
static void user_bound(const void *params, const tubedem_contact_input *in, double *k, double *c)
{
  (void)params;
  (void)in;
  *k = 1.0;
  *c = 0.0;
}
static void user_destroy(void *params)
{
  user_params *u = params;
  (*u->destroyed)++;
}

static tubedem_contact_law_type user_type(void)
{
  tubedem_contact_law_type t;
  memset(&t, 0, sizeof t);
  t.struct_size = sizeof t;
  t.abi_version = TUBEDEM_CONTACT_LAW_ABI;
  t.name = "user";
  t.params_size = sizeof(user_params);
  t.check = user_check;
  t.evaluate = user_evaluate;
  t.stiffness_bound = user_bound;
  t.destroy = user_destroy;
  return t;
}

static void test_user_law(void **state)
{
  (void)state;
  int destroyed = 0;
  user_params up = {2.5, &destroyed};
  tubedem_contact_law_type t = user_type();

  tubedem_contact_law_type bad = t;
  bad.abi_version = TUBEDEM_CONTACT_LAW_ABI + 1;
  expect_rejected(&bad, &up, TUBEDEM_E_ABI, "abi_version");
  bad = t;
  bad.struct_size = sizeof bad - sizeof(void *);
  expect_rejected(&bad, &up, TUBEDEM_E_ABI, "struct_size");
  bad = t;
  bad.evaluate = NULL;
  expect_rejected(&bad, &up, TUBEDEM_E_INVALID, "user");
  bad = t;
  bad.stiffness_bound = NULL;
  expect_rejected(&bad, &up, TUBEDEM_E_INVALID, "stiffness_bound");
  user_params neg = {-1.0, &destroyed};
  expect_rejected(&t, &neg, TUBEDEM_E_INVALID, "force");
  assert_int_equal(destroyed, 0); /* nothing was created, nothing destroyed */

  tubedem_contact_model *m = NULL;
  TH_ASSERT_OK(tubedem_contact_model_create(&t, &up, NULL, &m, NULL));
  tubedem_contact_input in = make_input(EZ, 1e-4, 1e6, 1e6);
  tubedem_contact_output o;
  memset(&o, 0x7f, sizeof o);
  TH_ASSERT_OK(tubedem_contact_evaluate(m, 1, &in, &o));
  /* the user's fields, and the rest zeroed by the kernel */
  assert_true(o.normal_force == 2.5 && o.force[2] == 2.5);
  assert_true(o.tangential_force == 0.0 && o.energy == 0.0 && o.dent == 0.0);
  assert_int_equal(o.sliding, 0);
  tubedem_contact_model_destroy(m);
  assert_int_equal(destroyed, 1);

  /* a law that produces infinity is caught */
  up.force = INFINITY;
  t.check = NULL;
  expect_rejected(&t, &up, TUBEDEM_E_INVALID, "check");
  t = user_type();
  t.destroy = NULL;
  up.force = 1.0;
  TH_ASSERT_OK(tubedem_contact_model_create(&t, &up, NULL, &m, NULL));
  user_params *stored = (user_params *)tubedem_contact_model_get_params(m);
  stored->force = INFINITY; /* bypasses check: the kernel must still notice */
  assert_int_equal(tubedem_contact_evaluate(m, 1, &in, &o), TUBEDEM_E_NUMERIC);
  tubedem_contact_model_destroy(m);
}

static void test_nan_input(void **state)
{
  (void)state;
  tubedem_contact_params p = default_params();
  const tubedem_contact_law_type *types[2] = {tubedem_contact_law_type_linear(),
                                              tubedem_contact_law_type_hertz()};
  for (int ti = 0; ti < 2; ti++) {
    tubedem_contact_model *m = make_model(types[ti], &p);
    tubedem_contact_output o[2];
    tubedem_contact_input in[2];
    in[0] = make_input(EZ, 1e-4, 1e6, 1e6);
    in[1] = in[0];
    in[1].overlap = NAN;
    assert_int_equal(tubedem_contact_evaluate(m, 2, in, o), TUBEDEM_E_NUMERIC);
    in[1] = in[0];
    in[1].rel_vel[0] = NAN; /* a tangential NaN */
    assert_int_equal(tubedem_contact_evaluate(m, 2, in, o), TUBEDEM_E_NUMERIC);
    in[1] = in[0];
    in[1].rel_vel[2] = NAN; /* a normal NaN */
    assert_int_equal(tubedem_contact_evaluate(m, 2, in, o), TUBEDEM_E_NUMERIC);
    in[1] = in[0];
    in[1].normal[1] = NAN;
    assert_int_equal(tubedem_contact_evaluate(m, 2, in, o), TUBEDEM_E_NUMERIC);
    in[1] = in[0];
    in[1].k_dent_a = NAN;
    assert_int_equal(tubedem_contact_evaluate(m, 2, in, o), TUBEDEM_E_NUMERIC);
    in[1] = in[0];
    assert_int_equal(tubedem_contact_evaluate(m, 2, in, o), TUBEDEM_OK);
    double k, c;
    in[1].overlap = NAN;
    in[1].mass_b = NAN;
    assert_int_equal(tubedem_contact_stiffness_bound(m, &in[1], &k, &c), TUBEDEM_E_NUMERIC);
    assert_int_equal(tubedem_contact_stiffness_bound(m, NULL, &k, &c), TUBEDEM_E_INVALID);
    tubedem_contact_model_destroy(m);
  }
}

/* ------------------------------------------------------------------------ */
/* Allocator                                                                 */
/* ------------------------------------------------------------------------ */

typedef struct counting {
  long allocs, frees;
  size_t live_bytes;
  long fail_at; /* the n-th allocation (1-based) fails; 0: never */
} counting;

static void *count_alloc(size_t size, size_t align, void *user)
{
  counting *c = user;
  if (c->fail_at > 0 && c->allocs + 1 == c->fail_at) {
    c->fail_at = 0;
    return NULL;
  }
  void *p = aligned_alloc(align, (size + align - 1) / align * align);
  if (p) {
    c->allocs++;
    c->live_bytes += size;
  }
  return p;
}

static void count_free(void *ptr, size_t size, void *user)
{
  counting *c = user;
  c->frees++;
  c->live_bytes -= size;
  free(ptr);
}

static void test_allocator(void **state)
{
  (void)state;
  counting cnt = {0, 0, 0, 0};
  tubedem_allocator a = {count_alloc, count_free, &cnt};
  tubedem_contact_params p = default_params();
  tubedem_contact_model *m1 = NULL, *m2 = NULL;
  TH_ASSERT_OK(tubedem_contact_model_create(tubedem_contact_law_type_linear(), &p, &a, &m1, NULL));
  TH_ASSERT_OK(tubedem_contact_model_create(tubedem_contact_law_type_hertz(), &p, &a, &m2, NULL));
  assert_true(cnt.allocs >= 2);
  assert_true(cnt.live_bytes >= 2 * sizeof p);
  tubedem_contact_model_destroy(m1);
  tubedem_contact_model_destroy(m2);
  assert_int_equal(cnt.allocs, cnt.frees);
  assert_int_equal(cnt.live_bytes, 0);

  /* Every allocation of a create failing in turn: E_NOMEM, *out untouched,
   * nothing leaked. */
  for (long k = 1; k <= 2; k++) {
    cnt = (counting){0, 0, 0, k};
    tubedem_contact_model *m = SENTINEL;
    tubedem_error err;
    assert_int_equal(
        tubedem_contact_model_create(tubedem_contact_law_type_linear(), &p, &a, &m, &err),
        TUBEDEM_E_NOMEM);
    assert_ptr_equal(m, SENTINEL);
    assert_int_equal(err.status, TUBEDEM_E_NOMEM);
    assert_int_equal(cnt.allocs, cnt.frees);
    assert_int_equal(cnt.live_bytes, 0);
  }
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_params_defaults),    cmocka_unit_test(test_type_find),
      cmocka_unit_test(test_linear_series),      cmocka_unit_test(test_linear_equal_dents),
      cmocka_unit_test(test_hertz_rigid),        cmocka_unit_test(test_hertz_series),
      cmocka_unit_test(test_stiffness_bound),    cmocka_unit_test(test_dashpot_value),
      cmocka_unit_test(test_damping_dissipates), cmocka_unit_test(test_werner_haff),
      cmocka_unit_test(test_force_direction),    cmocka_unit_test(test_no_overlap_no_force),
      cmocka_unit_test(test_batch),              cmocka_unit_test(test_param_errors),
      cmocka_unit_test(test_user_law),           cmocka_unit_test(test_nan_input),
      cmocka_unit_test(test_allocator),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
