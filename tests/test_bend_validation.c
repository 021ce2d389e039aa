/* ctest-labels: long physics */
/*
 * Validation of the three-point bending test against what it must
 * reproduce: the rigid-link chain's elastic stiffness and its convergence
 * to 48 E I / L^3, quasi-static loading, energy conservation, the paper's
 * force-deflection shapes for all ten Table 2 sets, and determinism.
 * Long: about a minute in the optimised build.
 */
#include "test_helpers.h"

#include <stdlib.h>

enum { CAP = 400000 };

static tubedem_bend_sample *samples_a, *samples_b;

static int setup(void **st)
{
  (void)st;
  samples_a = malloc(CAP * sizeof *samples_a);
  samples_b = malloc(CAP * sizeof *samples_b);
  return samples_a && samples_b ? 0 : -1;
}

static int teardown(void **st)
{
  (void)st;
  free(samples_a);
  free(samples_b);
  return 0;
}

static size_t run(const tubedem_bend_def *def, tubedem_bend_sample *s, tubedem_bend_result *res)
{
  size_t n = 0;
  tubedem_error err;
  if (tubedem_bend_run(def, s, CAP, &n, res, &err) != TUBEDEM_OK)
    fail_msg("tubedem_bend_run: %s", err.message);
  assert_true(n < CAP);
  return n;
}

/* The first peak: the largest force before the force first falls below
 * half of the largest so far (the drop after buckling). Later maxima are
 * the plunger catching the collapsed tube again, not the tube's strength. */
static size_t first_peak(const tubedem_bend_sample *s, size_t n)
{
  double top = 0;
  for (size_t i = 0; i < n; i++)
    top = fmax(top, s[i].force);
  size_t best = 0, i = 0;
  while (i < n && s[i].force < 0.3 * top) /* the first contact is not the peak */
    i++;
  for (best = i; i < n; i++) {
    if (s[i].force > s[best].force)
      best = i;
    else if (s[i].force < 0.5 * s[best].force)
      break;
  }
  return best;
}

/* Force at a travel by linear interpolation of the samples (loading only). */
static double force_at(const tubedem_bend_sample *s, size_t n, double travel)
{
  for (size_t i = 1; i < n; i++)
    if (s[i].travel >= travel) {
      double f = (travel - s[i - 1].travel) / (s[i].travel - s[i - 1].travel);
      return s[i - 1].force + f * (s[i].force - s[i - 1].force);
    }
  return s[n - 1].force;
}

/* Least-squares slope of force against travel for travel in [lo, hi]. */
static double slope(const tubedem_bend_sample *s, size_t n, double lo, double hi, double *r2)
{
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  int m = 0;
  for (size_t i = 0; i < n; i++) {
    if (s[i].travel < lo || s[i].travel > hi)
      continue;
    double x = s[i].travel, y = s[i].force;
    sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
    m++;
  }
  assert_true(m > 10);
  double cxx = sxx - sx * sx / m, cxy = sxy - sx * sy / m, cyy = syy - sy * sy / m;
  if (r2)
    *r2 = cxy * cxy / (cxx * cyy);
  return cxy / cxx;
}

/*
 * Elastic chain: the linear law with kb from E I (k_rot = E I / S per
 * joint), denting off, friction off. By virtual work with the moment
 * M(x) = F/2 (L/2 - |x|) between the supports, the plunger's compliance is
 *   sum_j (L/2 - |x_j|)^2 / (4 k_rot)       (joint rotations)
 * + (joints between the supports, but not one under the plunger) / (4 k_t)
 *                                            (the joints' shear springs)
 * + 1 / (2 k_n) + (1 or 1/2) / k_n          (support and plunger contacts).
 * The simulated slope must match it to 0.5%. What is left: the contacts
 * roll as the segments tilt (the span shortens by about (R_s + r) phi at
 * each support, a first-order effect: some 0.1% at 0.1 mm of travel), and
 * the dynamics of a 2 mm/s plunger, which the chain does not have (the
 * kinetic energy checked below is under 1% of the work). The chain itself tends to
 * 48 E I / L^3 as 1/n^2: for a joint under the plunger and supports at
 * joints its bending part is 48 E I / L^3 / (1 + 2/n^2).
 */
static void test_elastic_chain(void **st)
{
  (void)st;
  const int ns[3] = {4, 8, 16};
  double err_beam[3];
  for (int k = 0; k < 3; k++) {
    int n = ns[k];
    tubedem_bending_params p = th_params_default();
    tubedem_joint_law *law = th_law_make(tubedem_joint_law_type_linear(), &p);
    tubedem_bend_def def;
    TH_ASSERT_OK(tubedem_bend_def_init(&def, sizeof def));
    def.tube.law = law;
    def.tube.n_segments = n;
    def.tube.flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
    def.tube.k_radial = INFINITY;
    def.friction_support = def.friction_plunger = 0;
    def.gamma_t = 0;
    def.rate = 0.002;
    def.max_travel = 1e-4;
    def.sample_travel = 1e-6;
    tubedem_bend_result res;
    size_t m = run(&def, samples_a, &res);
    double k_sim = slope(samples_a, m, 3e-5, 1e-4, NULL);

    tubedem_tube_def td = def.tube;
    td.length = def.span + 2 * td.outer_diameter;
    tubedem_tube_info info;
    TH_ASSERT_OK(tubedem_tube_derive(&td, &info, NULL));
    double r = 0.5 * td.outer_diameter, ri = r - td.wall;
    double EI = td.youngs_modulus * 0.25 * TH_PI * (pow(r, 4) - pow(ri, 4));
    double S = info.segment_length, k_rot = EI / S, half = 0.5 * def.span;
    double c_bend = 0, c_shear = 0;
    for (int j = 1; j < n; j++) {
      double x = -0.5 * td.length + j * S;
      if (fabs(x) >= half)
        continue;
      c_bend += (half - fabs(x)) * (half - fabs(x)) / (4 * k_rot);
      if (fabs(x) > 1e-12)
        c_shear += 1.0 / (4 * info.joint.k_trans);
    }
    /* contacts: the plunger on one segment (odd n) or on the two beside the
     * joint under it (even n), in series with the supports' F/2 each */
    double c_contact = (n % 2 ? 1.0 : 0.5) / def.contact_stiffness + 0.5 / def.contact_stiffness;
    double k_chain = 1.0 / (c_bend + c_shear + c_contact);
    double k_beam = 48 * EI / pow(def.span, 3);
    print_message("n = %2d: slope %.6g N/m, chain %.6g N/m (%+.3f%%), beam %.6g N/m (%+.2f%%)\n", n,
                  k_sim, k_chain, 100 * (k_sim / k_chain - 1), k_beam, 100 * (k_sim / k_beam - 1));
    TH_ASSERT_REL(k_sim, k_chain, 5e-3);
    assert_true(res.max_kinetic_ratio < 1e-2);
    err_beam[k] = fabs(k_sim / k_beam - 1);
    tubedem_joint_law_destroy(law);
  }
  /* convergence to the beam: the error falls with n, roughly fourfold per
   * doubling (1/n^2), to under 3% at n = 16 (what is left there is the
   * overhang and contact compliance the beam formula does not have) */
  assert_true(err_beam[1] < 0.5 * err_beam[0]);
  assert_true(err_beam[2] < 0.5 * err_beam[1]);
  assert_true(err_beam[2] < 0.03);
}

/*
 * Quasi-static loading at the paper's 1 mm/s: kinetic energy under 1% of
 * the plunger's work (past the first 1% of the work); tenfold faster, the
 * curve up to the peak differs by under 1% of the peak force and the peak
 * itself by under 1%. Past the peak the tube snaps through (an instability,
 * dynamic at any rate), so the curves are compared again once settled,
 * 1.5 mm beyond the peak, within 2% of the peak.
 */
static void test_quasi_static(void **st)
{
  (void)st;
  tubedem_bend_def def;
  TH_ASSERT_OK(tubedem_bend_def_init(&def, sizeof def));
  def.max_travel = 0.01;
  def.rate = 1e-3;
  tubedem_bend_result r1, r10;
  size_t n1 = run(&def, samples_a, &r1);
  def.rate = 1e-2;
  size_t n10 = run(&def, samples_b, &r10);
  print_message("1 mm/s: peak %.3f N at %.3f mm, max KE/work %.2e; 10 mm/s: peak %.3f N at %.3f mm\n",
                r1.peak_force, 1e3 * r1.peak_travel, r1.max_kinetic_ratio, r10.peak_force,
                1e3 * r10.peak_travel);
  assert_true(r1.max_kinetic_ratio < 0.01);
  size_t p1 = first_peak(samples_a, n1), p10 = first_peak(samples_b, n10);
  double peak = samples_a[p1].force;
  TH_ASSERT_REL(samples_b[p10].force, peak, 0.01);
  double worst = 0;
  for (size_t i = 0; i <= p1; i++)
    worst = fmax(worst, fabs(force_at(samples_b, n10, samples_a[i].travel) - samples_a[i].force));
  print_message("pre-peak: largest difference %.3f N = %.3f%% of the peak\n", worst, 100 * worst / peak);
  TH_ASSERT_LE(worst, 0.01 * peak);
  double after = samples_a[p1].travel + 1.5e-3;
  double fa = force_at(samples_a, n1, after), fb = force_at(samples_b, n10, after);
  print_message("settled after the snap (%.2f mm): %.3f N vs %.3f N\n", 1e3 * after, fa, fb);
  TH_ASSERT_LE(fabs(fa - fb), 0.02 * peak);

  /* the accelerated mode (inertia x 1000, 10 mm/s) against the 1 mm/s curve */
  def.tube.inertia_scale = 1000;
  tubedem_bend_result ra;
  size_t na = run(&def, samples_b, &ra);
  size_t pa = first_peak(samples_b, na);
  print_message("accelerated: peak %.3f N in %llu steps\n", samples_b[pa].force,
                (unsigned long long)ra.steps);
  TH_ASSERT_REL(samples_b[pa].force, peak, 0.01);
}

/* An undamped tube released from a bent shape, no gravity, no contact: the
 * integrator (symplectic, exact free rotation) keeps the total energy within
 * 1e-4 over 1e5 steps of the paper's dt = 1e-6 s (0.55 of the estimated
 * critical step). Verlet's energy error is bounded, not drifting, and
 * scales as dt^2: at 0.8 of the critical step it is about 2e-4, carried by
 * the stiff axial-shear modes the bending swing excites. Both an elastic
 * linear law and the combined law below theta_b (where it is elastic). */
static void test_energy_conservation(void **st)
{
  (void)st;
  const tubedem_joint_law_type *types[2] = {tubedem_joint_law_type_linear(),
                                            tubedem_joint_law_type_combined()};
  for (int k = 0; k < 2; k++) {
    tubedem_bending_params p = th_params_default();
    tubedem_joint_law *law = th_law_make(types[k], &p);
    tubedem_world_def wd;
    tubedem_world_def_init(&wd, sizeof wd);
    wd.gravity[2] = 0;
    tubedem_world *w = NULL;
    TH_ASSERT_OK(tubedem_world_create(&wd, &w, NULL));
    tubedem_tube_def td;
    tubedem_tube_def_init(&td, sizeof td);
    td.law = law;
    tubedem_tube_id id;
    TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
    /* an arc: 0.02 rad between segments, theta = 0.57 deg, half of theta_b =
     * 1.21 deg, so that the swing (whose waves may bend one joint more than
     * the arc did) stays elastic; checked at the end */
    tubedem_body_state s[7];
    th_arc_states(s, 7, td.length / 7, 0.02);
    TH_ASSERT_OK(tubedem_tube_set_segments(w, id, s, 7));
    double crit;
    TH_ASSERT_OK(tubedem_world_get_critical_dt(w, &crit));
    assert_true(1e-6 < 0.9 * crit);
    TH_ASSERT_OK(tubedem_world_set_dt(w, 1e-6));
    TH_ASSERT_OK(tubedem_world_step(w, 1));
    tubedem_world_energy e0, e;
    TH_ASSERT_OK(tubedem_world_get_energy(w, &e0));
    double E0 = e0.kinetic + e0.elastic, worst = 0;
    for (int c = 0; c < 100; c++) {
      TH_ASSERT_OK(tubedem_world_step(w, 1000));
      TH_ASSERT_OK(tubedem_world_get_energy(w, &e));
      worst = fmax(worst, fabs(e.kinetic + e.elastic - E0) / E0);
    }
    tubedem_joint_output jo[6];
    TH_ASSERT_OK(tubedem_tube_get_joints(w, id, jo, 6));
    for (int j = 0; j < 6; j++)
      TH_ASSERT_NEAR(jo[j].delta, 0.0, 0.0);
    print_message("%s: E0 = %.6e J, largest relative change over 1e5 steps %.2e\n",
                  tubedem_joint_law_get_name(law), E0, worst);
    TH_ASSERT_LE(worst, 1e-4);
    assert_true(e0.elastic > 0.5 * E0); /* the energy was in the springs at release */
    tubedem_world_destroy(w);
    tubedem_joint_law_destroy(law);
  }
}

/*
 * Every Table 2 set (accelerated mode) gives the paper's shape: a linear
 * rise (R^2 > 0.999 over the first 40% of the peak), a peak inside the
 * travel, a drop after buckling (within 5 mm past the peak, or as far again
 * as the peak's own travel, the force falls under 60% of the peak: abruptly
 * for copper, over millimetres for PVC, as in the paper's Fig. 9), and the flattening largest at the two
 * joints beside the middle segment (Fig. 11). The table is printed for
 * docs/validation.md.
 */
static void test_table2_shapes(void **st)
{
  (void)st;
  print_message("| set | peak force (N) | travel at peak (mm) | 4 M_p / L (N) | lowest force after the peak (N) | "
                "delta per joint (mm) |\n|---|---|---|---|---|---|\n");
  for (int c = 0; c < TUBEDEM_BEND_TABLE2_COUNT; c++) {
    tubedem_bend_def def;
    TH_ASSERT_OK(tubedem_bend_def_init(&def, sizeof def));
    TH_ASSERT_OK(tubedem_bend_def_table2(&def, c));
    def.tube.inertia_scale = 1000;
    def.rate = 0.01;
    def.max_travel = def.span > 0.25 ? 0.03 : 0.015;
    tubedem_bend_result res;
    size_t n = run(&def, samples_a, &res);
    size_t pk = first_peak(samples_a, n);
    double peak = samples_a[pk].force, at = samples_a[pk].travel;
    assert_true(at < def.max_travel - 2e-3);
    double r2;
    size_t lin = 0;
    while (lin < pk && samples_a[lin].force < 0.4 * peak)
      lin++;
    slope(samples_a, n, 0.1 * samples_a[lin].travel, samples_a[lin].travel, &r2);
    double later = peak;
    double window = fmax(5e-3, at);
    for (size_t i = pk; i < n && samples_a[i].travel < at + window; i++)
      later = fmin(later, samples_a[i].force);
    double D = def.tube.outer_diameter, t = def.tube.wall;
    double sy = def.tube.youngs_modulus > 10e9 ? 250e6 : 50e6; /* nominal yield, copper / PVC */
    double mp = sy * (D * D * D - pow(D - 2 * t, 3)) / 6.0;
    char deltas[256] = "";
    for (int j = 0; j < res.n_joints; j++) {
      char b[32];
      snprintf(b, sizeof b, "%s%.2f", j ? " " : "", 1e3 * res.delta[j]);
      strncat(deltas, b, sizeof deltas - strlen(deltas) - 1);
    }
    print_message("| %s | %.1f | %.2f | %.1f | %.1f | %s |\n", tubedem_bend_table2_label(c), peak,
                  1e3 * at, 4 * mp / def.span, later, deltas);
    assert_true(r2 > 0.999);
    assert_true(later < 0.6 * peak);
    assert_int_equal(res.n_joints, 6);
    /* the two central joints are mirror images: equal to round-off of the
     * unsymmetric summation order, and the largest */
    TH_ASSERT_REL(res.delta[2], res.delta[3], 1e-9);
    double central = fmin(res.delta[2], res.delta[3]);
    for (int j = 0; j < 6; j++)
      if (j != 2 && j != 3)
        assert_true(res.delta[j] < central);
  }
}

/* Two runs of the same scene are bit-identical. */
static void test_determinism(void **st)
{
  (void)st;
  tubedem_bend_def def;
  TH_ASSERT_OK(tubedem_bend_def_init(&def, sizeof def));
  def.tube.inertia_scale = 1000;
  def.rate = 0.01;
  def.max_travel = 0.01;
  tubedem_bend_result ra, rb;
  size_t na = run(&def, samples_a, &ra), nb = run(&def, samples_b, &rb);
  assert_int_equal(na, nb);
  assert_memory_equal(samples_a, samples_b, na * sizeof *samples_a);
  assert_memory_equal(ra.delta, rb.delta, sizeof ra.delta);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_elastic_chain),       cmocka_unit_test(test_quasi_static),
      cmocka_unit_test(test_energy_conservation), cmocka_unit_test(test_table2_shapes),
      cmocka_unit_test(test_determinism),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
