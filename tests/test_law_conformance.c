/*
 * Conformance suite: every joint law, built-in or user-written, through the
 * same physical checks (as GSL's tests loop over algorithm types).
 *
 * The laws: the four built-ins and the example user law
 * (examples/custom_joint_law.c, included here without its main()).
 *
 * Checks, for each law:
 *   (a) Newton's third law: forces sum to zero and torques balance about the
 *       world origin, for random joint states;
 *   (b) dampers never add energy;
 *   (c) an elastic law does zero net work around a closed loop, the work
 *       along an open path equals the drop of the reported energy, and the
 *       generalised moment is the gradient of that energy;
 *   (d) outputs finite; init_state writes a well-defined undeformed state;
 *   (e) a call with count = 100 is bit-identical to 100 calls with count = 1;
 *   (f) the stiffness and damping bounds hold for the tangent of the moment.
 * About 700 lines: the suite is one loop of six checks over every law, and
 * its point is that they sit together.
 */
#define TUBEDEM_CUSTOM_LAW_NO_MAIN
#include "../examples/custom_joint_law.c"

#include "test_helpers.h"

#include <stdlib.h>

/* ------------------------------------------------------------------------ */
/* The laws under test                                                       */
/* ------------------------------------------------------------------------ */

enum variant {
  V_FULL = 0,    /* springs and dampers */
  V_ELASTIC = 1, /* dampers off */
  V_DAMPER = 2   /* stiffnesses off, dampers only */
};

typedef union law_params {
  tubedem_bending_params bending;
  custom_law_params custom;
} law_params;

typedef struct law_case {
  const char *label;
  const tubedem_joint_law_type *(*type)(void);
  int custom;   /* parameters are custom_law_params */
  int buckling; /* state is tubedem_buckling_state */
  int n_springs;
  /* largest relative bending angle of the elastic checks (c): below theta_b
   * for the buckling laws (alpha = 2 theta), and below the angle where xi
   * reaches its cap of 1 for the ovalising ones (xi = 0.7 at 0.45 rad with
   * the parameters below), whose kink would spoil the quadrature */
  double alpha_elastic;
} law_case;

static const law_case cases[] = {
    {"linear", tubedem_joint_law_type_linear, 0, 0, 20, 2.4},
    {"ovalisation", tubedem_joint_law_type_ovalisation, 0, 0, 20, 0.45},
    {"buckling", tubedem_joint_law_type_buckling, 0, 1, 20, 10.0 * TH_DEG},
    {"combined", tubedem_joint_law_type_combined, 0, 1, 20, 10.0 * TH_DEG},
    {"custom (examples/custom_joint_law.c)", custom_law_type, 1, 0, 12, 2.4},
};
enum { N_CASES = sizeof cases / sizeof cases[0] };

/*
 * Parameters chosen so that every effect is visible: p_ov = 1e7 1/m^2 gives
 * xi of several per cent (Table 2's 0.003 would give 1e-9 and hide any error
 * in the ovalised moment); theta_b = 5 deg leaves an elastic range of
 * alpha < 10 deg, where checks (c) run for the buckling laws.
 */
static const double THETA_B = 5.0 * TH_DEG;

static law_params make_params(const law_case *c, int variant)
{
  law_params lp;
  memset(&lp, 0, sizeof lp);
  if (c->custom) {
    if (custom_law_params_init(&lp.custom, sizeof lp.custom) != 0)
      fail_msg("custom_law_params_init failed");
    lp.custom.k1 = 150.0;
    lp.custom.k3 = 4000.0;
    lp.custom.c = 0.7;
    if (variant == V_ELASTIC)
      lp.custom.c = 0.0;
    if (variant == V_DAMPER)
      lp.custom.k1 = lp.custom.k3 = 0.0;
  } else {
    lp.bending = th_params_default();
    lp.bending.kb = 0.945e6;
    lp.bending.cb = 35.0;
    lp.bending.p_ov = 1e7;
    lp.bending.theta_b = THETA_B;
    lp.bending.b = 30.0;
    lp.bending.theta_b2 = 8.0 * TH_DEG;
    lp.bending.b2 = 0.05;
    if (variant == V_ELASTIC)
      lp.bending.cb = 0.0;
    if (variant == V_DAMPER)
      lp.bending.kb = 0.0;
  }
  return lp;
}

/* Table 2's copper tube (D = 8.24 mm, t = 0.64 mm, S = 0.2/7 m) with all of
 * the def's own spring-dampers switched on. */
static tubedem_joint_def make_def(const law_case *c, int variant)
{
  tubedem_joint_def d = th_def_tube(8.24e-3, 0.64e-3, 0.2 / 7.0, c->n_springs);
  d.k_trans = variant == V_DAMPER ? 0.0 : 2.0e6;
  d.c_trans = variant == V_ELASTIC ? 0.0 : 40.0;
  d.k_twist = variant == V_DAMPER ? 0.0 : 90.0;
  d.c_twist = variant == V_ELASTIC ? 0.0 : 0.02;
  return d;
}

typedef struct fixture {
  const law_case *c;
  tubedem_joint_law *law;
  tubedem_joint_def def;
  size_t ss; /* state size */
} fixture;

static fixture fixture_make(const law_case *c, int variant)
{
  fixture f;
  law_params lp = make_params(c, variant);
  f.c = c;
  f.law = th_law_make(c->type(), &lp);
  f.def = make_def(c, variant);
  tubedem_error err;
  if (tubedem_joint_law_check_def(f.law, &f.def, &err) != TUBEDEM_OK)
    fail_msg("%s: def refused: %s", c->label, err.message);
  f.ss = tubedem_joint_law_get_state_size(f.law);
  assert_true(f.ss <= 256);
  return f;
}

/* States are kept in 256-byte slots, enough for every law here. */
typedef struct state_buf {
  _Alignas(16) unsigned char b[256];
} state_buf;

static void init_state(const fixture *f, state_buf *s)
{
  memset(s, 0, sizeof *s);
  TH_ASSERT_OK(tubedem_joint_law_init_states(f->law, &f->def, 1, s->b));
}

static tubedem_joint_output eval(const fixture *f, const tubedem_joint_input *in,
                                 const state_buf *st_in, state_buf *st_out)
{
  state_buf scratch;
  return th_eval1(f->law, &f->def, in, f->ss ? st_in->b : NULL,
                  f->ss ? (st_out ? st_out->b : scratch.b) : NULL);
}

/* A random joint: A anywhere in a 2 m box in any orientation, B turned by up
 * to 3 rad, centres up to 0.5 mm apart, random velocities. */
static void random_joint(th_rng *r, tubedem_joint_input *in)
{
  double qa[4], pa[3], phi[3], u[3];
  th_random_rotation(r, qa);
  th_random_vec(r, 2.0, pa);
  th_random_rotvec(r, 3.0, phi);
  th_random_vec(r, 5e-4, u);
  th_joint_input(in, qa, pa, phi, u);
  th_random_vec(r, 0.5, in->vel_a);
  th_random_vec(r, 0.5, in->vel_b);
  th_random_vec(r, 4.0, in->omega_a);
  th_random_vec(r, 4.0, in->omega_b);
}

/* Power of the joint's forces and torques on the two bodies, and the sum of
 * the magnitudes of its four terms (the scale of its round-off). */
static double joint_power(const tubedem_joint_input *in, const tubedem_joint_output *o,
                          double *scale)
{
  double t[4] = {th_dot(o->force_a, in->vel_a), th_dot(o->torque_a, in->omega_a),
                 th_dot(o->force_b, in->vel_b), th_dot(o->torque_b, in->omega_b)};
  *scale = fabs(t[0]) + fabs(t[1]) + fabs(t[2]) + fabs(t[3]);
  return t[0] + t[1] + t[2] + t[3];
}

/* ------------------------------------------------------------------------ */
/* (a) Newton's third law                                                    */
/* ------------------------------------------------------------------------ */

static void test_momentum_balance(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(11);
  for (int ci = 0; ci < N_CASES; ci++) {
    fixture f = fixture_make(&cases[ci], V_FULL);
    for (int k = 0; k < 200; k++) {
      tubedem_joint_input in;
      state_buf st;
      random_joint(&r, &in);
      init_state(&f, &st);
      tubedem_joint_output o = eval(&f, &in, &st, NULL);
      /* Each component is a sum of a handful of products: 16 eps times the
       * sum of the magnitudes involved bounds its round-off. */
      double fscale = th_norm(o.force_a) + th_norm(o.force_b);
      double la[3], lb[3], tsum[3];
      th_cross(la, in.pos_a, o.force_a);
      th_cross(lb, in.pos_b, o.force_b);
      double tscale = th_norm(o.torque_a) + th_norm(o.torque_b) + th_norm(la) + th_norm(lb);
      assert_true(fscale > 0 && tscale > 0); /* the joint is loaded */
      for (int i = 0; i < 3; i++) {
        TH_ASSERT_NEAR(o.force_a[i] + o.force_b[i], 0.0, 16 * TH_EPS * fscale);
        tsum[i] = o.torque_a[i] + o.torque_b[i] + la[i] + lb[i];
        TH_ASSERT_NEAR(tsum[i], 0.0, 16 * TH_EPS * tscale);
      }
    }
    tubedem_joint_law_destroy(f.law);
  }
}

/* ------------------------------------------------------------------------ */
/* (b) Dampers never add energy                                              */
/* ------------------------------------------------------------------------ */

static void test_dampers_dissipate(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(22);
  for (int ci = 0; ci < N_CASES; ci++) {
    const law_case *c = &cases[ci];
    fixture damper = fixture_make(c, V_DAMPER);
    fixture full = fixture_make(c, V_FULL);
    fixture elastic = fixture_make(c, V_ELASTIC);
    double most_negative = 0;
    for (int k = 0; k < 300; k++) {
      tubedem_joint_input in;
      state_buf st;
      random_joint(&r, &in);

      /* Dampers alone: the power is a negative semi-definite quadratic form
       * of the velocities; evaluated from forces times velocities it may
       * exceed 0 only by the round-off of those products (16 eps of their
       * magnitudes). */
      init_state(&damper, &st);
      tubedem_joint_output o = eval(&damper, &in, &st, NULL);
      double scale, p = joint_power(&in, &o, &scale);
      TH_ASSERT_LE(p, 16 * TH_EPS * scale);
      if (p < most_negative)
        most_negative = p;

      /* With the springs on, the dampers' share of the power (full law minus
       * the same law without dampers, in the same state) is still <= 0. */
      state_buf st2;
      init_state(&full, &st);
      init_state(&elastic, &st2);
      tubedem_joint_output of = eval(&full, &in, &st, NULL);
      tubedem_joint_output oe = eval(&elastic, &in, &st2, NULL);
      double sf, se;
      double pf = joint_power(&in, &of, &sf), pe = joint_power(&in, &oe, &se);
      TH_ASSERT_LE(pf - pe, 16 * TH_EPS * (sf + se));
    }
    /* the dampers really did dissipate (the check is not vacuous) */
    assert_true(most_negative < 0);
    tubedem_joint_law_destroy(damper.law);
    tubedem_joint_law_destroy(full.law);
    tubedem_joint_law_destroy(elastic.law);
  }
}

/* ------------------------------------------------------------------------ */
/* (c) Elastic laws: closed loops, work-energy, gradient                     */
/* ------------------------------------------------------------------------ */

/*
 * A smooth closed path of relative rotations and centre offsets, s in [0, 1]:
 * phi(s) = phi0 + a1 e1 cos(2 pi s) + a2 e2 sin(2 pi s) + tw z sin(4 pi s),
 * u(s) = u0 + u1 (cos 2 pi s, sin 4 pi s, sin 2 pi s). phi0 lies in the
 * bending plane, away from 0, so that alpha never passes through 0 (where
 * |beta| has a kink) and the integrand is analytic.
 */
typedef struct loop_path {
  double phi0[3], e1[3], e2[3];
  double a1, a2, tw;
  double u0[3], u1;
} loop_path;

static void path_at(const loop_path *lp, double s, double *phi, double *dphi, double *u,
                    double *du)
{
  double w = 2 * TH_PI;
  double c1 = cos(w * s), s1 = sin(w * s), s2 = sin(2 * w * s), c2 = cos(2 * w * s);
  for (int i = 0; i < 3; i++) {
    phi[i] = lp->phi0[i] + lp->a1 * lp->e1[i] * c1 + lp->a2 * lp->e2[i] * s1;
    dphi[i] = -lp->a1 * lp->e1[i] * w * s1 + lp->a2 * lp->e2[i] * w * c1;
  }
  phi[2] += lp->tw * s2;
  dphi[2] += lp->tw * 2 * w * c2;
  th_v3_set(u, lp->u0[0] + lp->u1 * c1, lp->u0[1] + lp->u1 * s2, lp->u0[2] + lp->u1 * s1);
  th_v3_set(du, -lp->u1 * w * s1, lp->u1 * 2 * w * c2, lp->u1 * w * c1);
}

/* The joint on the path at s: A at rest at pose (qa, pa); B at
 * q_a Exp(phi(s)), pos_a + R_a u(s), moving with ds/dt = 1. The world
 * angular velocity of B is R_a J_l(phi) dphi/ds (helpers' left Jacobian). */
static void path_joint(const loop_path *lp, const double *qa, const double *pa, double s,
                       tubedem_joint_input *in)
{
  double phi[3], dphi[3], u[3], du[3], jl[9], w[3];
  path_at(lp, s, phi, dphi, u, du);
  th_joint_input(in, qa, pa, phi, u);
  th_left_jacobian(jl, phi);
  th_m3_mul_v(w, jl, dphi);
  th_q_rotate(in->omega_b, qa, w);
  th_q_rotate(in->vel_b, qa, du);
}

typedef struct elastic_ctx {
  const fixture *f;
  const state_buf *st; /* frozen state: evaluations never commit */
  const loop_path *lp;
  double qa[4], pa[3];
} elastic_ctx;

static tubedem_joint_output path_eval(const elastic_ctx *e, double s, tubedem_joint_input *in)
{
  path_joint(e->lp, e->qa, e->pa, s, in);
  return eval(e->f, in, e->st, NULL);
}

/* Checks (c) for one law and one frozen state along one path. max_theta is
 * the largest Eq. 2 angle the path may reach for the state to stay frozen. */
static void check_elastic_path(const fixture *f, const state_buf *st, const loop_path *lp,
                               th_rng *r, double max_theta)
{
  elastic_ctx e;
  e.f = f;
  e.st = st;
  e.lp = lp;
  th_random_rotation(r, e.qa);
  th_random_vec(r, 1.0, e.pa);

  /* Periodic trapezoid rule over the loop: for an analytic periodic
   * integrand its error falls geometrically with the number of nodes, so
   * with 400 nodes on a path of four harmonics only round-off is left, of
   * order nodes * eps * max|P| <= 1e-12 of the integral of |P|. */
  enum { M = 400 };
  double work = 0, abs_work = 0, e0 = 0, ehalf = 0, theta_max = 0;
  for (int k = 0; k < M; k++) {
    tubedem_joint_input in;
    tubedem_joint_output o = path_eval(&e, (double)k / M, &in);
    double scale, p = joint_power(&in, &o, &scale);
    work += p / M;
    abs_work += scale / M;
    if (k == 0)
      e0 = o.energy;
    if (2 * k == M)
      ehalf = o.energy;
    if (o.theta > theta_max)
      theta_max = o.theta;
  }
  assert_true(theta_max < max_theta); /* the path stayed where the law is elastic */
  TH_ASSERT_NEAR(work, 0.0, 1e-10 * abs_work);

  /* Work-energy along the open half loop [0, 1/2]: composite 4-point
   * Gauss-Legendre on 40 panels (error ~ (h/2)^8 f^(8) / 8!, h = 1/80,
   * below 1e-14 relative for these few harmonics) must give E(0) - E(1/2). */
  static const double gx[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                               0.8611363115940526};
  static const double gw[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                               0.3478548451374538};
  enum { PANELS = 40 };
  double w_half = 0, abs_half = 0, h = 0.5 / PANELS;
  for (int pnl = 0; pnl < PANELS; pnl++)
    for (int q = 0; q < 4; q++) {
      tubedem_joint_input in;
      double s = (pnl + 0.5 * (1 + gx[q])) * h;
      tubedem_joint_output o = path_eval(&e, s, &in);
      double scale, p = joint_power(&in, &o, &scale);
      w_half += 0.5 * h * gw[q] * p;
      abs_half += 0.5 * h * gw[q] * scale;
    }
  /* the path does real work, so the closed-loop check is not vacuous */
  assert_true(fabs(e0 - ehalf) > 1e-3 * abs_half);
  TH_ASSERT_NEAR(w_half, e0 - ehalf, 1e-10 * abs_half);
}

/* Generalised moment vs. central differences of the energy in phi (A's
 * frame) at one pose. h = 1e-5 rad: truncation h^2 |E'''| / 6 and round-off
 * eps |E| / h are both below 1e-8 of |m| for these laws at angles of a few
 * degrees and more (|E'''| <~ 10 |m| / alpha^2, |E| ~ |m| alpha), while an
 * error of a missing factor such as (1 - xi)^2 is 1e-2 here. */
static void check_gradient(const fixture *f, const state_buf *st, const double *phi,
                           const double *qa, const double *pa, const double *u)
{
  tubedem_joint_input in;
  th_joint_input(&in, qa, pa, phi, u);
  tubedem_joint_output o = eval(f, &in, st, NULL);
  double mnorm = th_norm(o.moment);
  const double h = 1e-5;
  for (int j = 0; j < 3; j++) {
    double pp[3], pm[3];
    th_v3_copy(pp, phi);
    th_v3_copy(pm, phi);
    pp[j] += h;
    pm[j] -= h;
    th_joint_input(&in, qa, pa, pp, u);
    double ep = eval(f, &in, st, NULL).energy;
    th_joint_input(&in, qa, pa, pm, u);
    double em = eval(f, &in, st, NULL).energy;
    double g = (ep - em) / (2 * h);
    TH_ASSERT_NEAR(o.moment[j], g, 1e-7 * mnorm);
  }
}

static void random_loop(th_rng *r, double alpha_lo, double alpha_hi, loop_path *lp)
{
  /* bending-plane centre between alpha_lo and alpha_hi, excursions within */
  double psi = th_uniform(r, 0, 2 * TH_PI);
  double mid = 0.5 * (alpha_lo + alpha_hi), amp = 0.45 * (alpha_hi - alpha_lo);
  th_v3_set(lp->phi0, mid * cos(psi), mid * sin(psi), th_uniform(r, -0.2, 0.2));
  th_v3_set(lp->e1, cos(psi), sin(psi), 0);   /* radial: changes alpha */
  th_v3_set(lp->e2, -sin(psi), cos(psi), 0);  /* tangential: turns the bending plane */
  lp->a1 = amp * 0.7;
  lp->a2 = amp * 0.7;
  lp->tw = 0.1;
  th_random_vec(r, 2e-4, lp->u0);
  lp->u1 = 1e-4;
}

static void test_elastic_conservative(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(33);
  for (int ci = 0; ci < N_CASES; ci++) {
    const law_case *c = &cases[ci];
    fixture f = fixture_make(c, V_ELASTIC);
    state_buf st;
    init_state(&f, &st);
    /* Buckling laws are elastic while theta < theta_b (delta stays 0). */
    double hi = c->alpha_elastic;
    double max_theta = c->buckling ? THETA_B : TH_PI;
    for (int k = 0; k < 4; k++) {
      loop_path lp;
      random_loop(&r, 0.1 * hi, hi, &lp);
      check_elastic_path(&f, &st, &lp, &r, max_theta);
      double qa[4], pa[3], phi[3], u[3];
      th_random_rotation(&r, qa);
      th_random_vec(&r, 1.0, pa);
      th_random_vec(&r, 3e-4, u);
      double psi = th_uniform(&r, 0, 2 * TH_PI), a = th_uniform(&r, 0.2 * hi, 0.95 * hi);
      th_v3_set(phi, a * cos(psi), a * sin(psi), th_uniform(&r, -0.3, 0.3));
      check_gradient(&f, &st, phi, qa, pa, u);
    }
    tubedem_joint_law_destroy(f.law);
  }
}

/* The buckling law with a frozen flattened state (stored delta above what
 * the path asks for) is elastic too: its springs sit still on the flattened
 * section, so the moment must derive from the reported energy. */
static void test_frozen_buckled_state_conservative(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(44);
  const law_case *c = &cases[2];
  assert_string_equal(c->type()->name, "buckling");
  fixture f = fixture_make(c, V_ELASTIC);
  state_buf st;
  init_state(&f, &st);
  /* flatten by bending to theta = 7 deg (between theta_b and theta_b2) */
  tubedem_joint_input in;
  double phi[3] = {0.3 * 14 * TH_DEG, -0.954 * 14 * TH_DEG, 0};
  th_joint_input_simple(&in, phi);
  tubedem_joint_output o = eval(&f, &in, &st, &st);
  tubedem_buckling_state bs;
  memcpy(&bs, st.b, sizeof bs);
  assert_true(bs.delta > 0.1 * f.def.outer_radius);
  TH_ASSERT_NEAR(o.delta, bs.delta, 0.0);
  for (int k = 0; k < 4; k++) {
    loop_path lp;
    /* theta from 2 to 6.5 deg: the stored flattening (7 deg) is not reached */
    random_loop(&r, 4 * TH_DEG, 13 * TH_DEG, &lp);
    check_elastic_path(&f, &st, &lp, &r, 7 * TH_DEG);
    double qa[4], pa[3], ph[3], u[3];
    th_random_rotation(&r, qa);
    th_random_vec(&r, 1.0, pa);
    th_random_vec(&r, 3e-4, u);
    double psi = th_uniform(&r, 0, 2 * TH_PI), a = th_uniform(&r, 3 * TH_DEG, 13 * TH_DEG);
    th_v3_set(ph, a * cos(psi), a * sin(psi), th_uniform(&r, -0.3, 0.3));
    check_gradient(&f, &st, ph, qa, pa, u);
  }
  tubedem_joint_law_destroy(f.law);
}

/* ------------------------------------------------------------------------ */
/* (d) Finite outputs, initial state                                         */
/* ------------------------------------------------------------------------ */

static int output_all_finite(const tubedem_joint_output *o)
{
  const double *d = (const double *)o;
  for (size_t i = 0; i < sizeof *o / sizeof(double); i++)
    if (!isfinite(d[i]))
      return 0;
  return 1;
}

static void test_finite_and_init_state(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(55);
  assert_int_equal(sizeof(tubedem_joint_output) % sizeof(double), 0);
  for (int ci = 0; ci < N_CASES; ci++) {
    const law_case *c = &cases[ci];
    fixture f = fixture_make(c, V_FULL);
    assert_int_equal(f.ss, c->buckling ? sizeof(tubedem_buckling_state) : 0);

    /* init_state is deterministic and covers the whole state: two buffers
     * filled with different garbage come out byte-identical. */
    state_buf s1, s2;
    memset(&s1, 0xA5, sizeof s1);
    memset(&s2, 0x5A, sizeof s2);
    TH_ASSERT_OK(tubedem_joint_law_init_states(f.law, &f.def, 1, s1.b));
    TH_ASSERT_OK(tubedem_joint_law_init_states(f.law, &f.def, 1, s2.b));
    if (f.ss)
      assert_memory_equal(s1.b, s2.b, f.ss);
    if (c->buckling) {
      tubedem_buckling_state bs;
      memcpy(&bs, s1.b, sizeof bs);
      assert_true(bs.delta == 0.0);
      TH_ASSERT_NEAR(hypot(bs.dir[0], bs.dir[1]), 1.0, 4 * TH_EPS);
    }

    /* The initial state is undeformed: a straight joint at rest feels
     * nothing, stores nothing, and leaves the state as it was. With A turned
     * at random, conj(q_a) q_a recovers phi = 0 only to ~4 eps, so torques
     * up to (k_rot + k_twist) 16 eps are round-off; the centre offset is
     * exactly 0, so the forces are exactly 0. */
    double k_rot, c_rot;
    TH_ASSERT_OK(tubedem_joint_law_stiffness_bound(f.law, &f.def, &k_rot, &c_rot));
    double ttol = 16 * TH_EPS * (k_rot + f.def.k_twist);
    double qa[4], pa[3], zero[3] = {0, 0, 0};
    th_random_rotation(&r, qa);
    th_random_vec(&r, 1.0, pa);
    tubedem_joint_input in;
    th_joint_input(&in, qa, pa, zero, NULL);
    state_buf so;
    memset(&so, 0x33, sizeof so);
    tubedem_joint_output o = eval(&f, &in, &s1, &so);
    assert_true(output_all_finite(&o));
    for (int i = 0; i < 3; i++) {
      TH_ASSERT_NEAR(o.force_a[i], 0.0, 0.0);
      TH_ASSERT_NEAR(o.force_b[i], 0.0, 0.0);
      TH_ASSERT_NEAR(o.torque_a[i], 0.0, ttol);
      TH_ASSERT_NEAR(o.torque_b[i], 0.0, ttol);
    }
    TH_ASSERT_NEAR(o.energy, 0.0, ttol * 16 * TH_EPS);
    TH_ASSERT_NEAR(o.delta, 0.0, 0.0);
    if (f.ss)
      assert_memory_equal(so.b, s1.b, f.ss);

    /* Random states, including large bends and fast motion: all finite. */
    for (int k = 0; k < 500; k++) {
      random_joint(&r, &in);
      state_buf st;
      init_state(&f, &st);
      o = eval(&f, &in, &st, &st);
      if (!output_all_finite(&o))
        fail_msg("%s: non-finite output for random joint %d", c->label, k);
      TH_ASSERT_NEAR(o.theta, 0.5 * o.alpha, 0.0);
      TH_ASSERT_REL(o.d_max, 2 * f.def.outer_radius * sin(o.theta), 4 * TH_EPS);
      assert_true(o.energy >= 0);
    }
    tubedem_joint_law_destroy(f.law);
  }
}

/* ------------------------------------------------------------------------ */
/* (e) Batches                                                               */
/* ------------------------------------------------------------------------ */

static void test_batch_bit_identical(void **unused)
{
  (void)unused;
  enum { COUNT = 100 }; /* three full blocks of 32 and a partial one */
  th_rng r = th_rng_make(66);
  for (int ci = 0; ci < N_CASES; ci++) {
    fixture f = fixture_make(&cases[ci], V_FULL);
    size_t ss = f.ss ? f.ss : 1;
    tubedem_joint_input *in = malloc(COUNT * sizeof *in);
    tubedem_joint_output *ob = malloc(COUNT * sizeof *ob), *o1 = malloc(COUNT * sizeof *o1);
    unsigned char *sin_ = malloc(COUNT * ss), *sb = malloc(COUNT * ss), *s1 = malloc(COUNT * ss);
    assert_non_null(in);
    assert_non_null(ob);
    assert_non_null(o1);
    assert_non_null(sin_);
    assert_non_null(sb);
    assert_non_null(s1);
    TH_ASSERT_OK(tubedem_joint_law_init_states(f.law, &f.def, COUNT, sin_));
    for (int i = 0; i < COUNT; i++)
      random_joint(&r, &in[i]);
    memset(ob, 0x11, COUNT * sizeof *ob);
    memset(o1, 0x77, COUNT * sizeof *o1);
    TH_ASSERT_OK(tubedem_joint_evaluate(f.law, &f.def, COUNT, in, f.ss ? sin_ : NULL,
                                        f.ss ? sb : NULL, ob));
    for (int i = 0; i < COUNT; i++)
      TH_ASSERT_OK(tubedem_joint_evaluate(f.law, &f.def, 1, &in[i], f.ss ? sin_ + i * ss : NULL,
                                          f.ss ? s1 + i * ss : NULL, &o1[i]));
    assert_memory_equal(ob, o1, COUNT * sizeof *ob);
    if (f.ss) {
      assert_memory_equal(sb, s1, COUNT * ss);
      /* and the batch went through the buckling branch for some joints */
      int buckled = 0;
      for (int i = 0; i < COUNT; i++)
        buckled += ob[i].delta > 0;
      assert_true(buckled > 0);
    }
    free(in);
    free(ob);
    free(o1);
    free(sin_);
    free(sb);
    free(s1);
    tubedem_joint_law_destroy(f.law);
  }
}

/* ------------------------------------------------------------------------ */
/* (f) Stiffness and damping bounds                                          */
/* ------------------------------------------------------------------------ */

/* The critical time step rests on these bounds, so the moment's response to
 * a small bend (or bend rate) must not exceed them. Secant over 1e-6 rad:
 * its difference from the tangent (~1e-6 relative) is far inside the
 * margin the bounds carry, so this checks the bound, not the secant. */
static void test_stiffness_bound(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(77);
  for (int ci = 0; ci < N_CASES; ci++) {
    const law_case *c = &cases[ci];
    fixture f = fixture_make(c, V_FULL);
    /* the law alone: the def's twist and centre springs are not bounded here */
    f.def.k_trans = f.def.c_trans = f.def.k_twist = f.def.c_twist = 0;
    double k_rot = -1, c_rot = -1;
    TH_ASSERT_OK(tubedem_joint_law_stiffness_bound(f.law, &f.def, &k_rot, &c_rot));
    assert_true(k_rot > 0 && c_rot > 0);
    double hi = c->buckling ? 2 * THETA_B : 3.0;
    double worst = 0;
    for (int k = 0; k < 200; k++) {
      double psi = th_uniform(&r, 0, 2 * TH_PI), a = th_uniform(&r, 0, 0.98 * hi);
      double dpsi = th_uniform(&r, 0, 2 * TH_PI), h = 1e-6;
      double phi[3] = {a * cos(psi), a * sin(psi), 0};
      double phi2[3] = {phi[0] + h * cos(dpsi), phi[1] + h * sin(dpsi), 0};
      tubedem_joint_input in1, in2;
      state_buf st;
      init_state(&f, &st);
      th_joint_input_simple(&in1, phi);
      th_joint_input_simple(&in2, phi2);
      tubedem_joint_output o1 = eval(&f, &in1, &st, NULL), o2 = eval(&f, &in2, &st, NULL);
      /* stiffness along the perturbation: at most the largest eigenvalue of
       * the (symmetric) tangent, which is what limits an explicit step; a
       * softening law may have larger negative eigenvalues, which do not */
      double k_eff = ((o2.moment[0] - o1.moment[0]) * cos(dpsi) +
                      (o2.moment[1] - o1.moment[1]) * sin(dpsi)) / h;
      TH_ASSERT_LE(k_eff, k_rot * (1 + 1e-5));
      if (k_eff > worst)
        worst = k_eff;
      /* damping: a pure bend rate at the same pose (A at rest) */
      double rate[3] = {cos(dpsi), sin(dpsi), 0}, jl[9], w[3];
      th_left_jacobian(jl, phi);
      th_m3_mul_v(w, jl, rate);
      th_v3_copy(in1.omega_b, w);
      tubedem_joint_output o3 = eval(&f, &in1, &st, NULL);
      double dc = hypot(o3.moment[0] - o1.moment[0], o3.moment[1] - o1.moment[1]);
      /* the damping moment is the difference of two moments dominated by
       * the spring part: 8 eps of that part is the round-off of dc */
      TH_ASSERT_LE(dc, c_rot * (1 + 1e-12) + 8 * TH_EPS * th_norm(o1.moment));
    }
    assert_true(worst > 0); /* a stiffness was measured at all */
    tubedem_joint_law_destroy(f.law);
  }
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_momentum_balance),
      cmocka_unit_test(test_dampers_dissipate),
      cmocka_unit_test(test_elastic_conservative),
      cmocka_unit_test(test_frozen_buckled_state_conservative),
      cmocka_unit_test(test_finite_and_init_state),
      cmocka_unit_test(test_batch_bit_identical),
      cmocka_unit_test(test_stiffness_bound),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
