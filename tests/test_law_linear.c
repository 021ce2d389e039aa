/*
 * The linear joint law (Lenaerts): N Kelvin-Voigt springs at radius r, whose
 * moment is M = kb sum(y_i^2) alpha = kb N r^2 / 2 alpha.
 *
 * Checks: the slope kb N r^2 / 2 at small angles; isotropy about the tube
 * axis (and agreement with the sum over the N springs the law reports);
 * objectivity under rigid motions of the whole joint, with the damper silent
 * for rigid velocity fields; torques at large angles against an independent
 * derivation from the energy.
 */
#include "test_helpers.h"

/* Table 2's copper tube, D = 8.24 mm, t = 0.64 mm, S = 0.2/7 m. */
static const double D = 8.24e-3, T_WALL = 0.64e-3, S = 0.2 / 7.0;

static tubedem_joint_law *make_linear(double kb, double cb)
{
  tubedem_bending_params p = th_params_default();
  p.kb = kb;
  p.cb = cb;
  return th_law_make(tubedem_joint_law_type_linear(), &p);
}

/* K = kb N r^2 / 2, the joint's rotational stiffness */
static double k_joint(double kb, const tubedem_joint_def *def)
{
  return kb * def->n_springs * def->outer_radius * def->outer_radius / 2.0;
}

static void test_small_angle_slope(void **unused)
{
  (void)unused;
  const double kb = 0.945e6, cb = 12.0;
  tubedem_joint_law *law = make_linear(kb, 0.0);
  tubedem_joint_law *damped = make_linear(kb, cb);
  const int ns[] = {3, 4, 5, 7, 12, 20, 64};
  for (size_t ni = 0; ni < sizeof ns / sizeof ns[0]; ni++) {
    tubedem_joint_def def = th_def_tube(D, T_WALL, S, ns[ni]);
    TH_ASSERT_OK(tubedem_joint_law_check_def(law, &def, NULL));
    double K = k_joint(kb, &def);
    /* With A at the identity, q_b = Exp(phi) keeps every component of phi to
     * a few eps relative, and the law is linear in phi: M / alpha equals K
     * to round-off, far inside the 1e-9 asked for, down to alpha = 1e-6. */
    for (double alpha = 1e-6; alpha <= 1.1e-2; alpha *= 10) {
      for (int k = 0; k < 8; k++) {
        double psi = 2 * TH_PI * k / 8 + 0.1;
        double phi[3] = {alpha * cos(psi), alpha * sin(psi), 0};
        tubedem_joint_input in;
        th_joint_input_simple(&in, phi);
        tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);
        TH_ASSERT_REL(o.bend_moment / alpha, K, 1e-9);
        TH_ASSERT_REL(o.moment[0], K * phi[0], 1e-9);
        TH_ASSERT_REL(o.moment[1], K * phi[1], 1e-9);
        TH_ASSERT_REL(o.alpha, alpha, 1e-12);
        /* energy of the same spring: K alpha^2 / 2 */
        TH_ASSERT_REL(o.energy, 0.5 * K * alpha * alpha, 1e-9);
      }
    }
    /* the stiffness and damping bounds are the joint's own K and C: the
     * linear law is its own tangent */
    double k_rot, c_rot;
    TH_ASSERT_OK(tubedem_joint_law_stiffness_bound(damped, &def, &k_rot, &c_rot));
    TH_ASSERT_REL(k_rot, K, 4 * TH_EPS);
    TH_ASSERT_REL(c_rot, cb * def.n_springs * def.outer_radius * def.outer_radius / 2, 4 * TH_EPS);
  }
  tubedem_joint_law_destroy(law);
  tubedem_joint_law_destroy(damped);
}

/*
 * Isotropy: sum over springs of y_i^2 for y_i = r sin(2 pi i / N + psi) is
 * N r^2 / 2 whatever psi for N >= 3, so the law has no preferred bending
 * plane. The library uses that closed form, so the anisotropy it shows over
 * 64 bending planes is round-off only: |M| varies by a few eps of the
 * trig of psi in beta; we bound it by 1e-14 (about 50 eps) and the moment's
 * component across beta by the same. Separately, the moment must equal the
 * sum over the N springs positioned as tubedem_joint_law_springs() reports
 * them (an independent sum of kb d_i (z x q_i)), to 1e-12 (N terms from a
 * rotation recurrence of N steps: < 64 * 20 eps).
 */
static void test_isotropy(void **unused)
{
  (void)unused;
  const double kb = 0.945e6;
  tubedem_joint_law *law = make_linear(kb, 0.0);
  const int ns[] = {3, 4, 5, 6, 20};
  for (size_t ni = 0; ni < sizeof ns / sizeof ns[0]; ni++) {
    tubedem_joint_def def = th_def_tube(D, T_WALL, S, ns[ni]);
    const int n = def.n_springs;
    const double r = def.outer_radius, K = k_joint(kb, &def);
    for (double alpha = 0.01; alpha < 3.0; alpha *= 4) {
      double mmin = INFINITY, mmax = 0, across_max = 0;
      for (int k = 0; k < 64; k++) {
        double psi = 2 * TH_PI * k / 64 + 0.0123;
        double beta[2] = {alpha * cos(psi), alpha * sin(psi)};
        double phi[3] = {beta[0], beta[1], 0};
        tubedem_joint_input in;
        th_joint_input_simple(&in, phi);
        tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);
        double m = o.bend_moment;
        mmin = fmin(mmin, m);
        mmax = fmax(mmax, m);
        double across = fabs(o.moment[0] * sin(psi) - o.moment[1] * cos(psi));
        across_max = fmax(across_max, across / m);

        /* the springs' own sum */
        double xy[2 * 64];
        TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, NULL, beta, xy));
        double m_sum[2] = {0, 0};
        for (int i = 0; i < n; i++) {
          double qx = xy[2 * i], qy = xy[2 * i + 1];
          /* the springs of a straight-law joint stay on the circle */
          TH_ASSERT_NEAR(hypot(qx, qy), r, 64 * TH_EPS * r);
          TH_ASSERT_NEAR(qx, r * cos(2 * TH_PI * i / n), 4 * n * TH_EPS * r);
          TH_ASSERT_NEAR(qy, r * sin(2 * TH_PI * i / n), 4 * n * TH_EPS * r);
          double zq[2] = {-qy, qx};                /* z x q */
          double d = beta[0] * zq[0] + beta[1] * zq[1]; /* deformation of spring i */
          m_sum[0] += kb * d * zq[0];
          m_sum[1] += kb * d * zq[1];
        }
        TH_ASSERT_NEAR(o.moment[0], m_sum[0], 1e-12 * m);
        TH_ASSERT_NEAR(o.moment[1], m_sum[1], 1e-12 * m);
      }
      double aniso = (mmax - mmin) / (0.5 * (mmax + mmin));
      TH_ASSERT_LE(aniso, 1e-14);
      TH_ASSERT_LE(across_max, 1e-14);
      TH_ASSERT_REL(0.5 * (mmax + mmin), K * alpha, 1e-13);
    }
  }
  tubedem_joint_law_destroy(law);
}

/* ------------------------------------------------------------------------ */

static void rotated(double *out, const double *q, const double *v) { th_q_rotate(out, q, v); }

/* |a - b| per component <= tol */
static void assert_vec_near(const double *a, const double *b, double tol)
{
  for (int i = 0; i < 3; i++)
    TH_ASSERT_NEAR(a[i], b[i], tol);
}

/*
 * Objectivity: move the whole joint by a rigid motion (x -> Q x + T, both
 * disks) and superpose a rigid velocity field v0 + w x x. The law sees the
 * same relative rotation and rates, so the bending moment is unchanged and
 * the forces and torques turn with Q. Tolerance 1e-12 of the output's scale
 * for the bending part: the random Q costs a few eps absolute on phi
 * (|phi| >= 0.05 here, so < 1e-14 relative) and on each rotated vector;
 * the disk-centre spring's own round-off is bounded below.
 */
static void test_rigid_motion(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(101);
  tubedem_joint_law *law = make_linear(0.945e6, 25.0);
  tubedem_joint_def def = th_def_tube(D, T_WALL, S, 20);
  def.k_trans = 3e6;
  def.c_trans = 30;
  def.k_twist = 80;
  def.c_twist = 0.05;
  for (int k = 0; k < 200; k++) {
    double qa[4], pa[3], phi[3], u[3];
    th_random_rotation(&r, qa);
    th_random_vec(&r, 0.5, pa);
    th_random_rotvec(&r, 2.5, phi);
    if (th_norm(phi) < 0.05)
      th_v3_set(phi, 0.05, 0.02, 0.0);
    th_random_vec(&r, 3e-4, u);
    tubedem_joint_input in, moved;
    th_joint_input(&in, qa, pa, phi, u);
    th_random_vec(&r, 0.3, in.vel_a);
    th_random_vec(&r, 0.3, in.vel_b);
    th_random_vec(&r, 2.0, in.omega_a);
    th_random_vec(&r, 2.0, in.omega_b);
    tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);

    double Q[4], Tr[3], v0[3], w[3];
    th_random_rotation(&r, Q);
    th_random_vec(&r, 3.0, Tr);
    th_random_vec(&r, 2.0, v0);
    th_random_vec(&r, 5.0, w);
    th_joint_rigid_transform(&moved, &in, Q, Tr);
    /* superpose the rigid velocity field on the moved state */
    tubedem_joint_input field = moved;
    th_joint_rigid_velocity(&field, v0, w);
    for (int i = 0; i < 3; i++) {
      moved.vel_a[i] += field.vel_a[i];
      moved.vel_b[i] += field.vel_b[i];
      moved.omega_a[i] += field.omega_a[i];
      moved.omega_b[i] += field.omega_b[i];
    }
    tubedem_joint_output om = th_eval1(law, &def, &moved, NULL, NULL);

    /* The disk-centre spring acts on u = pos_b - pos_a, a difference of
     * positions metres from the origin: each carries eps |x| absolute, which
     * k_trans turns into 8 eps k_trans |x| of force (and that force's lever
     * arm error, eps |x|, into torque). */
    double xs = th_norm(in.pos_a) + th_norm(in.pos_b) + th_norm(moved.pos_a) + th_norm(moved.pos_b);
    double ftol = 1e-12 * th_norm(o.force_a) + 8 * TH_EPS * def.k_trans * xs;
    double ttol = 1e-12 * (th_norm(o.torque_a) + th_norm(o.torque_b)) + ftol * th_norm(u) +
                  8 * TH_EPS * th_norm(o.force_a) * xs;
    TH_ASSERT_REL(om.bend_moment, o.bend_moment, 1e-12);
    TH_ASSERT_REL(om.energy, o.energy, 1e-12 + 8 * TH_EPS * xs / th_norm(u));
    assert_vec_near(om.moment, o.moment, 1e-12 * th_norm(o.moment));
    double e[3];
    rotated(e, Q, o.force_a);
    assert_vec_near(om.force_a, e, ftol);
    rotated(e, Q, o.force_b);
    assert_vec_near(om.force_b, e, ftol);
    rotated(e, Q, o.torque_a);
    assert_vec_near(om.torque_a, e, ttol);
    rotated(e, Q, o.torque_b);
    assert_vec_near(om.torque_b, e, ttol);
  }
  tubedem_joint_law_destroy(law);
}

/*
 * A rigid velocity field does not deform the joint, so no damper may
 * respond. Dampers only (kb = 0 and no springs), a bent joint anywhere,
 * moving as a rigid body: the relative angular velocity is exactly zero
 * (both bodies get the same omega), and the disk-centre damper sees the
 * difference of two velocities of size |v0| + |w||x|, zero to 8 eps of that.
 * The same joint moving with a relative rate does load the dampers (so the
 * check is not vacuous).
 */
static void test_rigid_velocity_no_damping(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(202);
  tubedem_joint_law *law = make_linear(0.0, 25.0);
  tubedem_joint_def def = th_def_tube(D, T_WALL, S, 20);
  def.c_trans = 30;
  def.c_twist = 0.05;
  for (int k = 0; k < 200; k++) {
    double qa[4], pa[3], phi[3], u[3], v0[3], w[3];
    th_random_rotation(&r, qa);
    th_random_vec(&r, 2.0, pa);
    th_random_rotvec(&r, 2.5, phi);
    th_random_vec(&r, 3e-4, u);
    th_random_vec(&r, 2.0, v0);
    th_random_vec(&r, 5.0, w);
    tubedem_joint_input in;
    th_joint_input(&in, qa, pa, phi, u);
    th_joint_rigid_velocity(&in, v0, w);
    tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);
    double vscale = th_norm(v0) + th_norm(w) * (th_norm(in.pos_a) + th_norm(in.pos_b));
    double ftol = 8 * TH_EPS * def.c_trans * vscale;
    double ttol = ftol * th_norm(u);
    for (int i = 0; i < 3; i++) {
      TH_ASSERT_NEAR(o.force_a[i], 0.0, ftol);
      TH_ASSERT_NEAR(o.force_b[i], 0.0, ftol);
      TH_ASSERT_NEAR(o.torque_a[i], 0.0, ttol);
      TH_ASSERT_NEAR(o.torque_b[i], 0.0, ttol);
      TH_ASSERT_NEAR(o.moment[i], 0.0, 0.0);
    }
    in.omega_b[0] += 0.3; /* now B bends relative to A */
    o = th_eval1(law, &def, &in, NULL, NULL);
    assert_true(o.bend_moment > 0);
  }
  tubedem_joint_law_destroy(law);
}

/* ------------------------------------------------------------------------ */

/* An energy of the test's own: E = K |beta|^2 / 2 + k_twist phi_z^2 / 2 with
 * phi = log(conj(q_a) q_b) by the helpers' quaternion log. */
typedef struct energy_ctx {
  double qa[4], qb[4];
  double K, k_twist;
  int axis; /* world axis of the probing rotation of B */
} energy_ctx;

static double energy_of(const double *qa, const double *qb, double K, double k_twist)
{
  double c[4], rel[4], phi[3];
  th_q_conj(c, qa);
  th_q_mul(rel, c, qb);
  th_q_to_rotvec(phi, rel);
  return 0.5 * K * (phi[0] * phi[0] + phi[1] * phi[1]) + 0.5 * k_twist * phi[2] * phi[2];
}

static double energy_turned(double x, void *vctx)
{
  const energy_ctx *e = vctx;
  double d[3] = {0, 0, 0}, qb[4];
  d[e->axis] = x;
  th_q_copy(qb, e->qb);
  th_q_turn_world(qb, d);
  return energy_of(e->qa, qb, e->K, e->k_twist);
}

/*
 * Large angles (0.5 to 3 rad, with twist): the law's moment is still
 * K alpha; the torque on B is minus the gradient of the energy with respect
 * to a world rotation of B, derived here independently in two ways:
 *   - J_l(phi)^T R_a^T torque_b = -m (the helpers' own left Jacobian), to
 *     1e-12 relative (both sides exact formulas, a few dozen flops);
 *   - central differences of the test's own energy under small world
 *     rotations of B, h = 1e-6 rad: truncation h^2 |E'''| / 6 ~ 1e-12 K and
 *     round-off eps |E| / h ~ 1e-9 K against torques of order K: 1e-7 of K.
 * Torque on A is the opposite (a pure couple).
 */
static void test_large_angle_independent(void **unused)
{
  (void)unused;
  th_rng r = th_rng_make(303);
  const double kb = 0.945e6;
  tubedem_joint_law *law = make_linear(kb, 0.0);
  tubedem_joint_def def = th_def_tube(D, T_WALL, S, 20);
  def.k_twist = 60.0;
  const double K = k_joint(kb, &def);
  for (int k = 0; k < 100; k++) {
    double qa[4], pa[3], phi[3], dir[3];
    th_random_rotation(&r, qa);
    th_random_vec(&r, 1.0, pa);
    th_random_unit(&r, dir);
    double ang = th_uniform(&r, 0.5, 3.0);
    th_scale(phi, dir, ang);
    tubedem_joint_input in;
    th_joint_input(&in, qa, pa, phi, NULL);
    tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);

    double alpha = hypot(phi[0], phi[1]);
    TH_ASSERT_REL(o.alpha, alpha, 1e-12);
    TH_ASSERT_REL(o.bend_moment, K * alpha, 1e-12);
    double m[3] = {K * phi[0], K * phi[1], def.k_twist * phi[2]};
    double scale = th_norm(m);
    double jl[9], jlt_ra_t[3], ra_t[3];
    th_left_jacobian(jl, phi);
    th_q_unrotate(ra_t, qa, o.torque_b);
    for (int i = 0; i < 3; i++)
      jlt_ra_t[i] = jl[i] * ra_t[0] + jl[3 + i] * ra_t[1] + jl[6 + i] * ra_t[2];
    for (int i = 0; i < 3; i++) {
      TH_ASSERT_NEAR(jlt_ra_t[i], -m[i], 1e-12 * scale);
      TH_ASSERT_NEAR(o.torque_a[i], -o.torque_b[i], 0.0);
    }

    energy_ctx e;
    th_q_copy(e.qa, in.rot_a);
    th_q_copy(e.qb, in.rot_b);
    e.K = K;
    e.k_twist = def.k_twist;
    TH_ASSERT_REL(o.energy, energy_of(e.qa, e.qb, K, def.k_twist), 1e-12);
    for (int ax = 0; ax < 3; ax++) {
      e.axis = ax;
      double g = th_fd_central(energy_turned, &e, 0.0, 1e-6);
      TH_ASSERT_NEAR(o.torque_b[ax], -g, 1e-7 * K);
    }
  }
  tubedem_joint_law_destroy(law);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_small_angle_slope),
      cmocka_unit_test(test_isotropy),
      cmocka_unit_test(test_rigid_motion),
      cmocka_unit_test(test_rigid_velocity_no_damping),
      cmocka_unit_test(test_large_angle_independent),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
