/*
 * The ovalisation joint law (Eq. 6 and Fig. 4 of the paper).
 *
 * Checks: xi = p_ov r^2 d_max^2 / S^2 with d_max = D sin(theta), theta =
 * alpha / 2, from the closed form and from the kernel; the springs move by
 * (1 + xi) across and (1 - xi) along the compressed direction, and the moment
 * is the sum over the springs where they sit; unloaded, the section and its
 * stiffness return exactly to the circle (ovalisation is elastic), also in
 * the combined law, where only the plastic flattening remains.
 */
#include "test_helpers.h"

/* Table 2's copper tube. p_ov = 1e6 1/m^2 (about (1 - nu)/t^2 in SI) makes
 * P = p_ov r^2 D^2 / S^2 about 1.4, so xi reaches 0.1 near theta = 15 deg;
 * Table 2's fitted 0.0029 would give xi ~ 1e-9, invisible. */
static const double D = 8.24e-3, T_WALL = 0.64e-3, S = 0.2 / 7.0, P_OV = 1e6, KB = 0.945e6;

static tubedem_joint_def tube_def(int n) { return th_def_tube(D, T_WALL, S, n); }

static tubedem_joint_law *make_law(const tubedem_joint_law_type *type, double p_ov)
{
  tubedem_bending_params p = th_params_default();
  p.kb = KB;
  p.p_ov = p_ov;
  return th_law_make(type, &p);
}

/* Eq. 6 written out by the test */
static double xi_eq6(double p_ov, double r, double s, double alpha)
{
  double d_max = 2 * r * sin(0.5 * alpha); /* Eq. 2 */
  return p_ov * r * r * d_max * d_max / (s * s);
}

static void test_xi_closed_form(void **unused)
{
  (void)unused;
  tubedem_joint_def def = tube_def(20);
  const double r = def.outer_radius;
  /* The library's function against Eq. 6: the same few flops, 4 eps. */
  for (double d = 0; d <= D; d += D / 50) {
    double want = P_OV * r * r * d * d / (S * S);
    double got = tubedem_ovalisation_xi(P_OV, &def, d);
    if (want < 1)
      TH_ASSERT_REL(got, want, 4 * TH_EPS);
    else
      TH_ASSERT_NEAR(got, 1.0, 0.0); /* a ring flattens at most completely */
  }
  TH_ASSERT_NEAR(tubedem_ovalisation_xi(P_OV, &def, 0.0), 0.0, 0.0);
  TH_ASSERT_NEAR(tubedem_ovalisation_xi(0.0, &def, D), 0.0, 0.0);
  /* a NaN must come out as a NaN, not be clipped to the cap */
  assert_true(isnan(tubedem_ovalisation_xi(NAN, &def, D)));
  assert_true(isnan(tubedem_ovalisation_xi(P_OV, &def, NAN)));
  assert_true(isnan(tubedem_ovalisation_xi(P_OV, NULL, D)));
}

/*
 * The kernel reports xi of Eq. 6 for the bending it sees: with A at the
 * identity alpha is recovered to a few eps relative, so xi (quadratic in
 * sin(alpha/2)) agrees to 1e-13 relative. The laws without ovalisation
 * report xi = 0.
 */
static void test_xi_from_kernel(void **unused)
{
  (void)unused;
  tubedem_joint_def def = tube_def(20);
  const double r = def.outer_radius;
  tubedem_joint_law *oval = make_law(tubedem_joint_law_type_ovalisation(), P_OV);
  tubedem_joint_law *lin = make_law(tubedem_joint_law_type_linear(), P_OV);
  for (double theta_deg = 0.25; theta_deg <= 25; theta_deg *= 1.5) {
    for (int k = 0; k < 12; k++) {
      double alpha = 2 * theta_deg * TH_DEG, psi = 2 * TH_PI * k / 12 + 0.3;
      double phi[3] = {alpha * cos(psi), alpha * sin(psi), 0.02};
      tubedem_joint_input in;
      th_joint_input_simple(&in, phi);
      tubedem_joint_output o = th_eval1(oval, &def, &in, NULL, NULL);
      double want = xi_eq6(P_OV, r, S, alpha);
      TH_ASSERT_REL(o.xi, want, 1e-13);
      TH_ASSERT_REL(o.theta, 0.5 * alpha, 1e-13);
      TH_ASSERT_REL(o.d_max, D * sin(0.5 * alpha), 1e-13);
      TH_ASSERT_NEAR(o.delta, 0.0, 0.0);
      o = th_eval1(lin, &def, &in, NULL, NULL);
      TH_ASSERT_NEAR(o.xi, 0.0, 0.0);
    }
  }
  tubedem_joint_law_destroy(oval);
  tubedem_joint_law_destroy(lin);
}

/* The undeformed spring i at body angle 2 pi i / N. */
static void circle(int n, double r, int i, double *x, double *y)
{
  *x = r * cos(2 * TH_PI * i / n);
  *y = r * sin(2 * TH_PI * i / n);
}

/*
 * Fig. 4: with c the compressed direction (beta x z / alpha) and e = z x c
 * across it, spring (e, c) moves to ((1 + xi) e, (1 - xi) c). The library
 * walks the circle by an N-step rotation recurrence, whose error grows to
 * about N eps r; after the (1 + xi) <= 2 stretch, 8 N eps r bounds it.
 * The moment is then kb sum d_i (z x q_i) over the springs where they sit,
 * which equals K (1 - xi)^2 alpha by symmetry (to 1e-12: N terms).
 */
static void test_springs_ovalise(void **unused)
{
  (void)unused;
  const int ns[] = {4, 8, 20, 64};
  tubedem_joint_law *law = make_law(tubedem_joint_law_type_ovalisation(), P_OV);
  for (size_t ni = 0; ni < sizeof ns / sizeof ns[0]; ni++) {
    tubedem_joint_def def = tube_def(ns[ni]);
    const int n = def.n_springs;
    const double r = def.outer_radius, K = KB * n * r * r / 2, tol = 8 * n * TH_EPS * r;
    for (double theta_deg = 1; theta_deg <= 30; theta_deg *= 1.8) {
      for (int k = 0; k < 16; k++) {
        double alpha = 2 * theta_deg * TH_DEG, psi = 2 * TH_PI * k / 16 + 0.05 * k;
        double beta[2] = {alpha * cos(psi), alpha * sin(psi)};
        double c[2] = {beta[1] / alpha, -beta[0] / alpha}, e[2] = {-c[1], c[0]};
        double xi = xi_eq6(P_OV, r, S, alpha);
        assert_true(xi > 1e-4 && xi < 1);
        double xy[2 * 64];
        TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, NULL, beta, xy));
        double m_sum[2] = {0, 0};
        for (int i = 0; i < n; i++) {
          double x0, y0;
          circle(n, r, i, &x0, &y0);
          double along0 = x0 * c[0] + y0 * c[1], across0 = x0 * e[0] + y0 * e[1];
          double along = xy[2 * i] * c[0] + xy[2 * i + 1] * c[1];
          double across = xy[2 * i] * e[0] + xy[2 * i + 1] * e[1];
          TH_ASSERT_NEAR(along, (1 - xi) * along0, tol);
          TH_ASSERT_NEAR(across, (1 + xi) * across0, tol);
          double zq[2] = {-xy[2 * i + 1], xy[2 * i]};
          double d = beta[0] * zq[0] + beta[1] * zq[1];
          m_sum[0] += KB * d * zq[0];
          m_sum[1] += KB * d * zq[1];
        }
        double phi[3] = {beta[0], beta[1], 0};
        tubedem_joint_input in;
        th_joint_input_simple(&in, phi);
        tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);
        TH_ASSERT_NEAR(o.moment[0], m_sum[0], 1e-12 * o.bend_moment);
        TH_ASSERT_NEAR(o.moment[1], m_sum[1], 1e-12 * o.bend_moment);
        TH_ASSERT_REL(o.bend_moment, K * (1 - xi) * (1 - xi) * alpha, 1e-12);
      }
    }
  }
  /* the spring in the compressed direction moves in by exactly xi r */
  tubedem_joint_def def = tube_def(20);
  double alpha = 24 * TH_DEG, xi = xi_eq6(P_OV, def.outer_radius, S, alpha);
  double beta[2] = {alpha, 0}; /* compressed direction (0, -1): spring 15 of 20 */
  double xy[40];
  TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, NULL, beta, xy));
  TH_ASSERT_NEAR(xy[2 * 15 + 1], -(1 - xi) * def.outer_radius, 160 * TH_EPS * def.outer_radius);
  TH_ASSERT_NEAR(xy[2 * 15], 0.0, 160 * TH_EPS * def.outer_radius);
  tubedem_joint_law_destroy(law);
}

/*
 * Ovalisation is elastic: after a loading path to theta = 20 deg and back,
 * the straight joint's springs are those of the joint before loading
 * (1e-15 relative, i.e. bit for bit up to one rounding) and lie on the
 * circle (within the recurrence error 4 N eps r); the small-angle stiffness
 * is that of the undeformed joint to the same 1e-15.
 */
static void test_unload_returns_to_circle(void **unused)
{
  (void)unused;
  tubedem_joint_def def = tube_def(20);
  const int n = def.n_springs;
  const double r = def.outer_radius;
  tubedem_joint_law *law = make_law(tubedem_joint_law_type_ovalisation(), P_OV);
  assert_int_equal(tubedem_joint_law_get_state_size(law), 0); /* no memory to keep */
  const double zero[2] = {0, 0};
  double before[40], after[40];
  TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, NULL, zero, before));
  double small[3] = {0, 1e-6, 0};
  tubedem_joint_input in;
  th_joint_input_simple(&in, small);
  double k_before = th_eval1(law, &def, &in, NULL, NULL).bend_moment / 1e-6;

  double peak_xi = 0;
  for (int step = 0; step <= 80; step++) {
    double theta = (step <= 40 ? step : 80 - step) * 0.5 * TH_DEG;
    double phi[3] = {0.6 * 2 * theta, 0.8 * 2 * theta, 0};
    th_joint_input_simple(&in, phi);
    tubedem_joint_output o = th_eval1(law, &def, &in, NULL, NULL);
    peak_xi = fmax(peak_xi, o.xi);
    if (step == 80)
      TH_ASSERT_NEAR(o.xi, 0.0, 0.0);
  }
  assert_true(peak_xi > 0.1); /* the path did ovalise the section */

  TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, NULL, zero, after));
  for (int i = 0; i < 2 * n; i++)
    TH_ASSERT_NEAR(after[i], before[i], 1e-15 * r);
  for (int i = 0; i < n; i++) {
    double x0, y0;
    circle(n, r, i, &x0, &y0);
    TH_ASSERT_NEAR(after[2 * i], x0, 4 * n * TH_EPS * r);
    TH_ASSERT_NEAR(after[2 * i + 1], y0, 4 * n * TH_EPS * r);
  }
  th_joint_input_simple(&in, small);
  double k_after = th_eval1(law, &def, &in, NULL, NULL).bend_moment / 1e-6;
  TH_ASSERT_REL(k_after, k_before, 1e-15);
  /* and that stiffness is the circle's K (xi(1e-6 rad) ~ 1e-13 is below
   * the 1e-12 allowed) */
  TH_ASSERT_REL(k_after, KB * n * r * r / 2, 1e-12);
  tubedem_joint_law_destroy(law);
}

/*
 * The combined law ovalises first and then flattens (Sec. 2.2), and only the
 * flattening is plastic: bent with a stored flattening, its springs are the
 * test's ovalised circle cut at r - delta along the stored direction; after
 * unloading they are exactly the buckling law's springs for the same state
 * (no ovalisation left).
 */
static void test_combined_oval_then_flatten(void **unused)
{
  (void)unused;
  tubedem_joint_def def = tube_def(20);
  const int n = def.n_springs;
  const double r = def.outer_radius, tol = 8 * n * TH_EPS * r;
  tubedem_joint_law *comb = make_law(tubedem_joint_law_type_combined(), P_OV);
  tubedem_joint_law *buck = make_law(tubedem_joint_law_type_buckling(), P_OV);
  tubedem_buckling_state st;
  TH_ASSERT_OK(tubedem_joint_law_init_states(comb, &def, 1, &st));

  /* load past theta_b (1.21 deg) to theta = 1.8 deg, then unload */
  double psi = 0.7;
  for (int step = 0; step <= 36; step++) {
    double theta = (step <= 18 ? step : 36 - step) * 0.1 * TH_DEG;
    double phi[3] = {2 * theta * cos(psi), 2 * theta * sin(psi), 0};
    tubedem_joint_input in;
    th_joint_input_simple(&in, phi);
    th_eval1(comb, &def, &in, &st, &st);
  }
  assert_true(st.delta > 0.05 * r);

  /* bent in another plane, below the stored flattening's angle */
  double alpha = 3.0 * TH_DEG, psi2 = 2.0;
  double beta[2] = {alpha * cos(psi2), alpha * sin(psi2)};
  double c[2] = {beta[1] / alpha, -beta[0] / alpha}, e[2] = {-c[1], c[0]};
  double xi = xi_eq6(P_OV, r, S, alpha);
  double xy[40];
  TH_ASSERT_OK(tubedem_joint_law_springs(comb, &def, &st, beta, xy));
  int cut = 0;
  for (int i = 0; i < n; i++) {
    double x0, y0;
    circle(n, r, i, &x0, &y0);
    double along = (1 - xi) * (x0 * c[0] + y0 * c[1]);
    double across = (1 + xi) * (x0 * e[0] + y0 * e[1]);
    double px = along * c[0] + across * e[0], py = along * c[1] + across * e[1];
    double yf = px * st.dir[0] + py * st.dir[1];
    if (yf > r - st.delta) {
      px -= (yf - (r - st.delta)) * st.dir[0];
      py -= (yf - (r - st.delta)) * st.dir[1];
      cut++;
    }
    TH_ASSERT_NEAR(xy[2 * i], px, tol);
    TH_ASSERT_NEAR(xy[2 * i + 1], py, tol);
  }
  assert_true(cut >= 2);

  const double zero[2] = {0, 0};
  double xc[40], xb[40];
  TH_ASSERT_OK(tubedem_joint_law_springs(comb, &def, &st, zero, xc));
  TH_ASSERT_OK(tubedem_joint_law_springs(buck, &def, &st, zero, xb));
  for (int i = 0; i < 2 * n; i++)
    TH_ASSERT_NEAR(xc[i], xb[i], 1e-15 * r);
  tubedem_joint_law_destroy(comb);
  tubedem_joint_law_destroy(buck);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_xi_closed_form),
      cmocka_unit_test(test_xi_from_kernel),
      cmocka_unit_test(test_springs_ovalise),
      cmocka_unit_test(test_unload_returns_to_circle),
      cmocka_unit_test(test_combined_oval_then_flatten),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
