/*
 * The buckling joint law: plastic flattening of Eqs. 10-14.
 *
 * Checks, on every parameter set of Table 2: delta = 0 below theta_b;
 * Eq. 10 between theta_b and theta_b2, from tubedem_buckling_delta() and from
 * the kernel's output; value and slope continuous at theta_b2 (finite
 * differences); never above D - 2t up to pi. Then the plastic memory: delta
 * never decreases along load-unload-reload, the unloaded section stays
 * flattened (and softer), and the flattening direction is kept in A's body
 * frame.
 */
#include "test_helpers.h"

static const tubedem_joint_law_type *buckling(void) { return tubedem_joint_law_type_buckling(); }

/*
 * Table 2's set "Cu L=300 D/t=17.4" has b (theta_b2 - theta_b) = 3.79 > pi:
 * read literally, Eq. 10 would peak at b (theta - theta_b) = pi and fall
 * before theta_b2. The library holds its argument at pi (delta = 2 r, beyond
 * the cap D - 2t), which keeps delta monotone and C1 (the slope there is 0,
 * so Eq. 13 gives a2 = 0 and the second phase stays at the cap). Every set
 * of Table 2 is accepted.
 */
static int usable_set(const th_table2 *s)
{
  tubedem_bending_params p = th_table2_params(s);
  tubedem_joint_law *law = NULL;
  tubedem_error err;
  tubedem_status st = tubedem_joint_law_create(buckling(), &p, NULL, &law, &err);
  tubedem_joint_law_destroy(law);
  if (st != TUBEDEM_OK)
    fail_msg("Table 2 set %s refused: %s", s->label, err.message);
  return 1;
}

static void test_table2_sets_accepted(void **unused)
{
  (void)unused;
  int usable = 0;
  for (int si = 0; si < TH_TABLE2_COUNT; si++)
    usable += usable_set(&th_table2_sets()[si]);
  assert_int_equal(usable, TH_TABLE2_COUNT);
}

/* Eq. 10 and Eqs. 11-14 written out by the test. */
static double eq10(const tubedem_bending_params *p, double r, double theta)
{
  double x = p->b * (theta - p->theta_b);
  return r * (1 - cos(x < TH_PI ? x : TH_PI));
}
static void eq13_14(const tubedem_bending_params *p, double r, double *a2, double *c2)
{
  double x = p->theta_b2 - p->theta_b;
  double bx = p->b * x < TH_PI ? p->b * x : TH_PI;
  double slope = r * p->b * sin(bx); /* delta'(theta_b2) of Eq. 10, 0 once held at pi */
  *a2 = (p->theta_b2 + p->b2) * (p->theta_b2 + p->b2) / p->b2 * slope;
  *c2 = eq10(p, r, p->theta_b2) - *a2 * p->theta_b2 / (p->theta_b2 + p->b2);
}

/* A joint bent by alpha = 2 theta in the body direction psi (beta =
 * alpha (cos psi, sin psi)), A at the identity. */
static void bent(tubedem_joint_input *in, double theta, double psi)
{
  double phi[3] = {2 * theta * cos(psi), 2 * theta * sin(psi), 0};
  th_joint_input_simple(in, phi);
}

static void test_zero_below_theta_b(void **unused)
{
  (void)unused;
  const th_table2 *sets = th_table2_sets();
  for (int si = 0; si < TH_TABLE2_COUNT; si++) {
    if (!usable_set(&sets[si]))
      continue;
    tubedem_bending_params p = th_table2_params(&sets[si]);
    tubedem_joint_def def = th_table2_def(&sets[si], 20);
    tubedem_joint_law *law = th_law_make(buckling(), &p);
    for (int k = -10; k <= 200; k++) {
      double theta = p.theta_b * k / 200.0;
      TH_ASSERT_NEAR(tubedem_buckling_delta(&p, &def, theta), 0.0, 0.0);
    }
    /* through the kernel, committing the state: it must stay pristine */
    tubedem_buckling_state st;
    TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
    for (int k = 0; k < 100; k++) {
      tubedem_joint_input in;
      bent(&in, 0.999 * p.theta_b * k / 99.0, 0.37 * k);
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &st);
      TH_ASSERT_NEAR(o.delta, 0.0, 0.0);
      TH_ASSERT_NEAR(st.delta, 0.0, 0.0);
    }
    tubedem_joint_law_destroy(law);
  }
}

/*
 * Eq. 10 between theta_b and theta_b2. The library's function evaluates the
 * same expression: 4 eps r absolute (1 - cos cancels near theta_b, in the
 * test as in the library) plus 1e-14 relative. Through the kernel, theta is
 * recovered from the quaternion to a few eps relative, which moves delta by
 * delta'(theta) * 8 eps theta at most.
 */
static void test_eq10(void **unused)
{
  (void)unused;
  const th_table2 *sets = th_table2_sets();
  for (int si = 0; si < TH_TABLE2_COUNT; si++) {
    if (!usable_set(&sets[si]))
      continue;
    tubedem_bending_params p = th_table2_params(&sets[si]);
    tubedem_joint_def def = th_table2_def(&sets[si], 20);
    const double r = def.outer_radius;
    tubedem_joint_law *law = th_law_make(buckling(), &p);
    /* "Cu L=300 D/t=13.4" reaches the cap D - 2t within the first phase */
    const double cap = 2 * r - 2 * def.wall;
    for (int k = 1; k <= 100; k++) {
      double theta = p.theta_b + (p.theta_b2 - p.theta_b) * k / 100.0;
      double want = fmin(eq10(&p, r, theta), cap);
      TH_ASSERT_NEAR(tubedem_buckling_delta(&p, &def, theta), want, 1e-14 * want + 4 * TH_EPS * r);
      tubedem_buckling_state st;
      TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
      tubedem_joint_input in;
      bent(&in, theta, 0.1 * k);
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &st);
      double slope = r * p.b * sin(p.b * (theta - p.theta_b));
      double tol = 1e-14 * want + 4 * TH_EPS * r + 8 * TH_EPS * theta * slope;
      TH_ASSERT_NEAR(o.delta, want, tol);
      TH_ASSERT_NEAR(st.delta, o.delta, 0.0);
      TH_ASSERT_REL(o.theta, theta, 1e-14);
    }
    /* beyond theta_b2, Eq. 11 with a2 and c2 of Eqs. 13-14 (until the cap) */
    double a2, c2;
    eq13_14(&p, r, &a2, &c2);
    for (int k = 1; k <= 100; k++) {
      double theta = p.theta_b2 * (1 + 0.02 * k);
      double want = a2 * theta / (theta + p.b2) + c2;
      double got = tubedem_buckling_delta(&p, &def, theta);
      /* Eq. 11 subtracts terms of size |a2| and |c2|: 8 eps of them */
      if (want < cap)
        TH_ASSERT_NEAR(got, want, 8 * TH_EPS * (fabs(a2) + fabs(c2)));
      else
        TH_ASSERT_NEAR(got, cap, 0.0);
    }
    tubedem_joint_law_destroy(law);
  }
}

typedef struct delta_ctx {
  const tubedem_bending_params *p;
  const tubedem_joint_def *def;
} delta_ctx;

static double delta_fn(double theta, void *vctx)
{
  const delta_ctx *c = vctx;
  return tubedem_buckling_delta(c->p, c->def, theta);
}

/*
 * Eq. 12: value and slope continuous at theta_b2, by one-sided second-order
 * differences on each side, f'(x0) ~ (+-)(3 f(x0) - 4 f(x0 -+ h) + f(x0 -+ 2h)) / 2h.
 * Error bound of each: truncation h^2 |f'''| / 3 and round-off 8 e_f / 2h,
 * with e_f the absolute error of one value (2 eps r for Eq. 10, 4 eps
 * (|a2| + |c2|) for Eq. 11, which cancels). |f'''| <= r b^3 on the left and
 * 6 a2 b2 / (theta + b2)^4 on the right. h balances the two; the tolerance
 * is twice their sum (about 1e-8 of the slope for Table 2). The right-hand
 * value at x0 is taken one ulp above x0, which shifts it by slope * ulp,
 * negligible.
 */
static void test_continuity_at_theta_b2(void **unused)
{
  (void)unused;
  const th_table2 *sets = th_table2_sets();
  int capped = 0, checked = 0;
  for (int si = 0; si < TH_TABLE2_COUNT; si++) {
    if (!usable_set(&sets[si]))
      continue;
    tubedem_bending_params p = th_table2_params(&sets[si]);
    tubedem_joint_def def = th_table2_def(&sets[si], 20);
    const double r = def.outer_radius, x0 = p.theta_b2;
    delta_ctx ctx = {&p, &def};
    double a2, c2;
    eq13_14(&p, r, &a2, &c2);
    if (eq10(&p, r, x0) >= 2 * r - 2 * def.wall) {
      /* capped on both sides of theta_b2 ("Cu L=300 D/t=13.4" and, with
       * Eq. 10's argument held at pi, "Cu L=300 D/t=17.4"): equal */
      TH_ASSERT_NEAR(delta_fn(x0, &ctx), 2 * r - 2 * def.wall, 0.0);
      TH_ASSERT_NEAR(delta_fn(nextafter(x0, INFINITY), &ctx), 2 * r - 2 * def.wall, 0.0);
      capped++;
      continue;
    }

    double e_l = 2 * TH_EPS * r, e_r = 4 * TH_EPS * (fabs(a2) + fabs(c2));
    double m3 = r * pow(p.b, 3) + 6 * a2 * p.b2 / pow(x0 + p.b2, 4);
    double h = cbrt(6 * (e_l + e_r) / m3);
    double tol = 2 * (h * h / 3 * m3 + 8 * (e_l + e_r) / (2 * h));
    /* nor at the farthest difference point: the cap would be a kink */
    assert_true(a2 * (x0 + 2 * h) / (x0 + 2 * h + p.b2) + c2 < 2 * r - 2 * def.wall);

    double x0r = nextafter(x0, INFINITY);
    double f_l = delta_fn(x0, &ctx), f_r = delta_fn(x0r, &ctx);
    /* value: the two branches meet (round-off of Eq. 11 plus slope * ulp) */
    TH_ASSERT_NEAR(f_r, f_l, 2 * e_r + 2 * fabs(a2) * (x0r - x0) / p.b2);
    double s_l = (3 * f_l - 4 * delta_fn(x0 - h, &ctx) + delta_fn(x0 - 2 * h, &ctx)) / (2 * h);
    double s_r = (-3 * f_r + 4 * delta_fn(x0 + h, &ctx) - delta_fn(x0 + 2 * h, &ctx)) / (2 * h);
    double slope = r * p.b * sin(p.b * (x0 - p.theta_b));
    assert_true(slope > 0);
    TH_ASSERT_NEAR(s_l, slope, tol); /* the differences measure what they should */
    TH_ASSERT_NEAR(s_r, s_l, tol);
    assert_true(tol < 1e-6 * slope); /* and they are sharp enough to mean it */
    checked++;
  }
  assert_int_equal(capped, 2);
  assert_int_equal(checked, TH_TABLE2_COUNT - 2);
}

/* Never above D - 2t, and never decreasing in theta, up to theta = pi; the
 * cap is reached by every Table 2 set (Eq. 11's asymptote a2 + c2 is above
 * it), and the kernel's delta obeys it for every alpha up to pi. */
static void test_cap(void **unused)
{
  (void)unused;
  const th_table2 *sets = th_table2_sets();
  for (int si = 0; si < TH_TABLE2_COUNT; si++) {
    if (!usable_set(&sets[si]))
      continue;
    tubedem_bending_params p = th_table2_params(&sets[si]);
    tubedem_joint_def def = th_table2_def(&sets[si], 20);
    const double cap = def.outer_radius * 2 - 2 * def.wall;
    double a2, c2;
    eq13_14(&p, def.outer_radius, &a2, &c2);
    double prev = 0, top = 0;
    for (int k = 0; k <= 20000; k++) {
      double theta = TH_PI * k / 20000.0;
      double d = tubedem_buckling_delta(&p, &def, theta);
      TH_ASSERT_LE(d, cap);
      TH_ASSERT_LE(prev, d);
      prev = d;
      top = fmax(top, d);
    }
    if (a2 + c2 > cap)
      TH_ASSERT_NEAR(top, cap, 0.0);
    tubedem_joint_law *law = th_law_make(buckling(), &p);
    for (int k = 0; k <= 200; k++) {
      tubedem_buckling_state st;
      TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
      tubedem_joint_input in;
      bent(&in, 0.5 * TH_PI * k / 200.0 * 0.9999, 1.3 * k);
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &st);
      TH_ASSERT_LE(o.delta, cap);
      TH_ASSERT_LE(st.delta, cap);
    }
    tubedem_joint_law_destroy(law);
  }
}

/*
 * Plastic memory along load (to 3 deg) - unload (to 0) - reload (to 5 deg) -
 * unload: delta never decreases; while theta is below the largest angle
 * reached, delta is exactly the stored value; beyond, it is Eq. 10/11 again.
 * A trial evaluation (state_out elsewhere) commits nothing.
 */
static void test_memory_load_unload_reload(void **unused)
{
  (void)unused;
  const th_table2 *set = &th_table2_sets()[0];
  tubedem_bending_params p = th_table2_params(set);
  tubedem_joint_def def = th_table2_def(set, 20);
  tubedem_joint_law *law = th_law_make(buckling(), &p);
  tubedem_buckling_state st;
  TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
  const double path[][2] = {{0, 3}, {3, 0}, {0, 5}, {5, 1}, {1, 4}};
  double prev = 0, theta_max = 0;
  int grew = 0, held = 0;
  for (size_t leg = 0; leg < sizeof path / sizeof path[0]; leg++) {
    for (int k = 0; k <= 150; k++) {
      double theta = (path[leg][0] + (path[leg][1] - path[leg][0]) * k / 150.0) * TH_DEG;
      tubedem_joint_input in;
      bent(&in, theta, 0.8);
      tubedem_buckling_state trial;
      tubedem_buckling_state before = st;
      th_eval1(law, &def, &in, &st, &trial);
      assert_memory_equal(&st, &before, sizeof st); /* trial committed nothing */
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &st);
      assert_memory_equal(&st, &trial, sizeof st);  /* and agreed with the commit */
      TH_ASSERT_LE(prev, o.delta);
      if (theta < theta_max * (1 - 1e-12)) {
        TH_ASSERT_NEAR(o.delta, prev, 0.0);
        held++;
      } else {
        double want = tubedem_buckling_delta(&p, &def, theta);
        TH_ASSERT_NEAR(o.delta, fmax(prev, want), 1e-12 * want);
        grew += o.delta > prev;
      }
      theta_max = fmax(theta_max, theta);
      prev = o.delta;
    }
  }
  assert_true(grew > 50 && held > 200);
  TH_ASSERT_NEAR(prev, tubedem_buckling_delta(&p, &def, 5 * TH_DEG), 1e-12 * prev);
  tubedem_joint_law_destroy(law);
}

/* The test's own flattened section: the circle with every spring beyond
 * r - delta along dir moved down onto that chord. Returns how many moved. */
static int flattened_circle(int n, double r, double delta, const double *dir, double *xy)
{
  int moved = 0;
  for (int i = 0; i < n; i++) {
    double x = r * cos(2 * TH_PI * i / n), y = r * sin(2 * TH_PI * i / n);
    double yf = x * dir[0] + y * dir[1];
    if (yf > r - delta) {
      x -= (yf - (r - delta)) * dir[0];
      y -= (yf - (r - delta)) * dir[1];
      moved++;
    }
    xy[2 * i] = x;
    xy[2 * i + 1] = y;
  }
  return moved;
}

/* Spring second-moment tensor A = sum (z x q)(z x q)^T about the centroid
 * (centroid = 1) or the centre; the joint's moment is kb A beta. */
static void second_moment(int n, const double *xy, int centroid, double *a)
{
  double mx = 0, my = 0;
  if (centroid) {
    for (int i = 0; i < n; i++) {
      mx += xy[2 * i] / n;
      my += xy[2 * i + 1] / n;
    }
  }
  a[0] = a[1] = a[2] = 0;
  for (int i = 0; i < n; i++) {
    double zx = -(xy[2 * i + 1] - my), zy = xy[2 * i] - mx;
    a[0] += zx * zx;
    a[1] += zx * zy;
    a[2] += zy * zy;
  }
}

/*
 * Unloading keeps the flattened geometry: after a bend to 1.8 deg (past
 * theta_b) and back to straight, the springs reported with the stored state
 * are the test's flattened circle, even at beta = 0 (to 8 N eps r, the
 * library's N-step rotation recurrence); with a fresh state they are the
 * circle. The straight joint's small-angle moment is kb A beta for the
 * flattened section's A (about the centroid by default, or the centre), to
 * 1e-10 (sums of N terms, alpha recovered to eps), and is below the round
 * section's K for bending that compresses the flattened side.
 */
static void test_unloading_keeps_flattening(void **unused)
{
  (void)unused;
  const th_table2 *set = &th_table2_sets()[0];
  for (int pivot = 0; pivot <= 1; pivot++) {
    tubedem_bending_params p = th_table2_params(set);
    p.pivot = pivot;
    tubedem_joint_def def = th_table2_def(set, 20);
    const int n = def.n_springs;
    const double r = def.outer_radius, tol = 8 * n * TH_EPS * r;
    tubedem_joint_law *law = th_law_make(buckling(), &p);
    tubedem_buckling_state st;
    TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
    const double psi = 0.9;
    for (int k = 0; k <= 36; k++) {
      tubedem_joint_input in;
      bent(&in, (k <= 18 ? k : 36 - k) * 0.1 * TH_DEG, psi);
      th_eval1(law, &def, &in, &st, &st);
    }
    TH_ASSERT_NEAR(st.delta, tubedem_buckling_delta(&p, &def, 1.8 * TH_DEG), 1e-12 * st.delta);
    assert_true(st.delta > 0.1 * r);

    double want[40], got[40], fresh_xy[40];
    const double zero[2] = {0, 0};
    int moved = flattened_circle(n, r, st.delta, st.dir, want);
    assert_true(moved >= 3);
    TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, &st, zero, got));
    for (int i = 0; i < 2 * n; i++)
      TH_ASSERT_NEAR(got[i], want[i], tol);
    tubedem_buckling_state fresh;
    TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &fresh));
    TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, &fresh, zero, fresh_xy));
    for (int i = 0; i < n; i++) {
      TH_ASSERT_NEAR(fresh_xy[2 * i], r * cos(2 * TH_PI * i / n), tol);
      TH_ASSERT_NEAR(fresh_xy[2 * i + 1], r * sin(2 * TH_PI * i / n), tol);
    }

    /* small bends of the unloaded joint in several planes */
    double a[3];
    second_moment(n, want, pivot == TUBEDEM_PIVOT_CENTROID, a);
    const double K = p.kb * n * r * r / 2, alpha = 1e-5;
    for (int k = 0; k < 8; k++) {
      double ps = 2 * TH_PI * k / 8;
      double beta[2] = {alpha * cos(ps), alpha * sin(ps)};
      double m0 = p.kb * (a[0] * beta[0] + a[1] * beta[1]);
      double m1 = p.kb * (a[1] * beta[0] + a[2] * beta[1]);
      tubedem_joint_input in;
      double phi[3] = {beta[0], beta[1], 0};
      th_joint_input_simple(&in, phi);
      tubedem_buckling_state s2 = st;
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &s2);
      assert_memory_equal(&s2, &st, sizeof st); /* small bends leave the memory alone */
      TH_ASSERT_NEAR(o.moment[0], m0, 1e-10 * K * alpha);
      TH_ASSERT_NEAR(o.moment[1], m1, 1e-10 * K * alpha);
    }
    /* bending about the axis across the flattening direction is softer */
    double e[2] = {-st.dir[1], st.dir[0]};
    double a_ee = a[0] * e[0] * e[0] + 2 * a[1] * e[0] * e[1] + a[2] * e[1] * e[1];
    assert_true(p.kb * a_ee < (pivot == TUBEDEM_PIVOT_CENTROID ? 0.99 : 1.0) * K);
    tubedem_joint_law_destroy(law);
  }
}

/*
 * A flattened and ovalised section: the kernel takes its A in closed form
 * less the chord's cut (td_flat_moments), the reported springs are moved
 * one by one; the moment must be kb A beta for the A of those springs, to
 * 1e-10 of the round section's (both are sums of N terms within eps of
 * each other; the springs' N-step rotation recurrence adds N eps). The
 * combined law with a huge P_ov (xi of some per cent at bends below
 * theta_b, so that the state stays as set), a deep flattening, both pivots,
 * bends in eight planes.
 */
static void test_flattened_ovalised_moment(void **unused)
{
  (void)unused;
  const th_table2 *set = &th_table2_sets()[0];
  for (int pivot = 0; pivot <= 1; pivot++) {
    tubedem_bending_params p = th_table2_params(set);
    p.pivot = pivot;
    p.p_ov = 2e8;
    tubedem_joint_def def = th_table2_def(set, 20);
    const int n = def.n_springs;
    const double r = def.outer_radius;
    tubedem_joint_law *law = th_law_make(tubedem_joint_law_type_combined(), &p);
    const tubedem_buckling_state st = {0.35 * r, {0.6, -0.8}};
    const double K = p.kb * n * r * r / 2;
    double xi_max = 0.0;
    for (int k = 0; k < 8; k++) {
      const double psi = 2 * TH_PI * k / 8 + 0.1, theta = 0.9 * p.theta_b;
      tubedem_joint_input in;
      bent(&in, theta, psi);
      tubedem_buckling_state s2 = st;
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &s2);
      assert_memory_equal(&s2, &st, sizeof st);
      xi_max = o.xi > xi_max ? o.xi : xi_max;
      const double beta[2] = {2 * theta * cos(psi), 2 * theta * sin(psi)};
      double xy[40], a[3];
      TH_ASSERT_OK(tubedem_joint_law_springs(law, &def, &st, beta, xy));
      second_moment(n, xy, pivot == TUBEDEM_PIVOT_CENTROID, a);
      const double alpha = 2 * theta;
      TH_ASSERT_NEAR(o.moment[0], p.kb * (a[0] * beta[0] + a[1] * beta[1]), 1e-10 * K * alpha);
      TH_ASSERT_NEAR(o.moment[1], p.kb * (a[1] * beta[0] + a[2] * beta[1]), 1e-10 * K * alpha);
    }
    assert_true(xi_max > 0.02); /* the ovalisation shows */
    tubedem_joint_law_destroy(law);
  }
}

/* The direction of the most compressed fibre for B turned by beta relative
 * to A, from the rotation itself: a point p of B's disk (in its plane) sits
 * at R p, at axial height (R p)_z = R_20 p_x + R_21 p_y, lowest for
 * p = -(R_20, R_21) / |.|. */
static void compressed_direction(const double *beta, double *dir)
{
  double phi[3] = {beta[0], beta[1], 0}, q[4], m[9];
  th_q_from_rotvec(q, phi);
  th_q_to_mat(m, q);
  double n = hypot(m[6], m[7]);
  dir[0] = -m[6] / n;
  dir[1] = -m[7] / n;
}

/*
 * The flattening direction lives in A's body frame: bend towards psi1 past
 * theta_b, then towards psi2 at a smaller angle: the stored direction stays
 * that of psi1 and delta does not grow. The same sequence with the whole
 * joint turned in the world (random q_a) stores the same body-frame
 * direction. Bent towards psi2 beyond the first angle, the flattening grows
 * and follows the new compressed side. Tolerances: the directions agree to
 * 1e-13 (beta recovered to a few eps absolute, alpha >= 0.04).
 */
static void test_direction_in_body_frame(void **unused)
{
  (void)unused;
  th_rng rng = th_rng_make(5);
  const th_table2 *set = &th_table2_sets()[0];
  tubedem_bending_params p = th_table2_params(set);
  tubedem_joint_def def = th_table2_def(set, 20);
  tubedem_joint_law *law = th_law_make(buckling(), &p);
  const double psi1 = 0.4, psi2 = 2.5, th1 = 1.9 * TH_DEG, th2 = 1.5 * TH_DEG, th3 = 2.2 * TH_DEG;
  double want1[2], want2[2];
  double b1[2] = {2 * th1 * cos(psi1), 2 * th1 * sin(psi1)};
  double b2[2] = {2 * th3 * cos(psi2), 2 * th3 * sin(psi2)};
  compressed_direction(b1, want1);
  compressed_direction(b2, want2);
  assert_true(fabs(want1[0] * want2[0] + want1[1] * want2[1]) < 0.9); /* distinct */

  for (int trial = 0; trial < 6; trial++) {
    double qa[4], pa[3];
    if (trial == 0) {
      th_q_identity(qa);
      th_v3_set(pa, 0, 0, 0);
    } else {
      th_random_rotation(&rng, qa);
      th_random_vec(&rng, 1.0, pa);
    }
    tubedem_buckling_state st;
    TH_ASSERT_OK(tubedem_joint_law_init_states(law, &def, 1, &st));
    tubedem_joint_input in;
    for (int k = 0; k <= 20; k++) { /* load towards psi1 */
      double th = th1 * k / 20, phi[3] = {2 * th * cos(psi1), 2 * th * sin(psi1), 0};
      th_joint_input(&in, qa, pa, phi, NULL);
      th_eval1(law, &def, &in, &st, &st);
    }
    double d1 = st.delta;
    assert_true(d1 > 0);
    TH_ASSERT_NEAR(st.dir[0], want1[0], 1e-13);
    TH_ASSERT_NEAR(st.dir[1], want1[1], 1e-13);
    for (int k = 0; k <= 20; k++) { /* then towards psi2, less far */
      double th = th2 * k / 20, phi[3] = {2 * th * cos(psi2), 2 * th * sin(psi2), 0};
      th_joint_input(&in, qa, pa, phi, NULL);
      tubedem_joint_output o = th_eval1(law, &def, &in, &st, &st);
      TH_ASSERT_NEAR(o.delta, d1, 0.0);
      TH_ASSERT_NEAR(st.dir[0], want1[0], 1e-13);
      TH_ASSERT_NEAR(st.dir[1], want1[1], 1e-13);
    }
    for (int k = 0; k <= 20; k++) { /* and past the first angle */
      double th = th2 + (th3 - th2) * k / 20, phi[3] = {2 * th * cos(psi2), 2 * th * sin(psi2), 0};
      th_joint_input(&in, qa, pa, phi, NULL);
      th_eval1(law, &def, &in, &st, &st);
    }
    assert_true(st.delta > d1);
    TH_ASSERT_NEAR(st.dir[0], want2[0], 1e-13);
    TH_ASSERT_NEAR(st.dir[1], want2[1], 1e-13);
  }
  tubedem_joint_law_destroy(law);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_table2_sets_accepted),
      cmocka_unit_test(test_zero_below_theta_b),
      cmocka_unit_test(test_eq10),
      cmocka_unit_test(test_continuity_at_theta_b2),
      cmocka_unit_test(test_cap),
      cmocka_unit_test(test_memory_load_unload_reload),
      cmocka_unit_test(test_unloading_keeps_flattening),
      cmocka_unit_test(test_flattened_ovalised_moment),
      cmocka_unit_test(test_direction_in_body_frame),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
