/*
 * The world: its argument checks, the atomicity of a failed step, the lock
 * while callbacks run, stale handles, stability refusal, contacts with
 * machine elements, and host-driven stepping through the same kernels.
 */
#include "test_helpers.h"

#include <stdlib.h>

static tubedem_joint_law *linear_law(void)
{
  tubedem_bending_params p = th_params_default();
  return th_law_make(tubedem_joint_law_type_linear(), &p);
}

static tubedem_world *world_make(double dt, const double *gravity)
{
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  wd.dt = dt;
  if (gravity)
    th_v3_copy(wd.gravity, gravity);
  tubedem_world *w = NULL;
  tubedem_error err;
  if (tubedem_world_create(&wd, &w, &err) != TUBEDEM_OK)
    fail_msg("world_create: %s", err.message);
  return w;
}

static tubedem_tube_def tube_def(const tubedem_joint_law *law)
{
  tubedem_tube_def td;
  TH_ASSERT_OK(tubedem_tube_def_init(&td, sizeof td));
  td.law = law;
  return td;
}

static void test_world_def_errors(void **st)
{
  (void)st;
  tubedem_world_def wd;
  tubedem_world *w = (tubedem_world *)&wd; /* sentinel: must stay */
  tubedem_error err;
  tubedem_world_def_init(&wd, sizeof wd);
  wd.dt = -1;
  assert_int_equal(tubedem_world_create(&wd, &w, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "dt = -1"));
  assert_ptr_equal(w, (tubedem_world *)&wd);
  tubedem_world_def_init(&wd, sizeof wd);
  wd.gravity[1] = NAN;
  assert_int_equal(tubedem_world_create(&wd, &w, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "gravity[1]"));
  tubedem_world_def_init(&wd, sizeof wd);
  wd.stability_margin = 1.5;
  assert_int_equal(tubedem_world_create(&wd, &w, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "stability_margin = 1.5"));
  assert_int_equal(tubedem_world_create(NULL, &w, &err), TUBEDEM_E_INVALID);
  assert_ptr_equal(w, (tubedem_world *)&wd);
}

static void test_tube_def_errors(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  tubedem_world *w = world_make(1e-6, NULL);
  tubedem_tube_def td = tube_def(law);
  tubedem_tube_id id = {77, 77};
  size_t count = 9;

  td.wall = 0.005; /* thicker than the radius 4.12 mm */
  assert_int_equal(tubedem_world_add_tube(w, &td, &id), TUBEDEM_E_INVALID);
  assert_non_null(strstr(tubedem_world_last_error(w), "wall = 0.005"));
  td = tube_def(law);
  td.youngs_modulus = INFINITY;
  assert_int_equal(tubedem_world_add_tube(w, &td, &id), TUBEDEM_E_INVALID);
  assert_non_null(strstr(tubedem_world_last_error(w), "youngs_modulus"));
  td = tube_def(law);
  td.n_springs = 2; /* the linear law needs N >= 3 */
  assert_int_equal(tubedem_world_add_tube(w, &td, &id), TUBEDEM_E_INVALID);
  assert_non_null(strstr(tubedem_world_last_error(w), "n_springs = 2"));
  td = tube_def(NULL);
  assert_int_equal(tubedem_world_add_tube(w, &td, &id), TUBEDEM_E_INVALID);
  assert_non_null(strstr(tubedem_world_last_error(w), "law"));
  /* nothing was added, the id is untouched */
  assert_int_equal(id.index, 77);
  TH_ASSERT_OK(tubedem_world_get_tubes(w, NULL, 0, &count));
  assert_int_equal(count, 0);
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
}

static void test_stale_handles(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  tubedem_world *w = world_make(1e-6, NULL);
  tubedem_tube_def td = tube_def(law);
  tubedem_tube_id a, b, c;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &a));
  td.origin[1] = 0.05;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &b));
  TH_ASSERT_OK(tubedem_world_remove_tube(w, a));
  assert_int_equal(tubedem_world_remove_tube(w, a), TUBEDEM_E_STALE);
  tubedem_tube_info info;
  assert_int_equal(tubedem_tube_get_info(w, a, &info), TUBEDEM_E_STALE);
  /* the slot is reused with a new generation: the old handle stays stale */
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &c));
  assert_int_equal(c.index, a.index);
  assert_int_not_equal(c.generation, a.generation);
  assert_int_equal(tubedem_tube_get_info(w, a, &info), TUBEDEM_E_STALE);
  /* b's segments survived the removal of a, which sat before it */
  tubedem_body_state s[7];
  TH_ASSERT_OK(tubedem_tube_get_segments(w, b, s, 7));
  TH_ASSERT_NEAR(s[0].pos[1], 0.05, 0);
  size_t count = 0;
  TH_ASSERT_OK(tubedem_world_get_tubes(w, NULL, 0, &count));
  assert_int_equal(count, 2);
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
}

/* A bent, undamped tube: its energy is stored in the joints. */
static void bend_tube(tubedem_world *w, tubedem_tube_id id, double angle)
{
  tubedem_tube_info info;
  TH_ASSERT_OK(tubedem_tube_get_info(w, id, &info));
  tubedem_body_state s[64];
  int n = info.n_segments;
  th_arc_states(s, n, info.segment_length, angle / n);
  TH_ASSERT_OK(tubedem_tube_set_segments(w, id, s, (size_t)n));
}

static int stop_at_third(tubedem_world *w, double t, void *u)
{
  (void)t;
  int *calls = u;
  /* the world is locked: changing it is refused */
  assert_int_equal(tubedem_world_set_dt(w, 1e-7), TUBEDEM_E_LOCKED);
  return ++*calls == 3;
}

static void test_callbacks_and_lock(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  tubedem_world *w = world_make(1e-6, NULL);
  tubedem_tube_def td = tube_def(law);
  tubedem_tube_id id;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
  int calls = 0;
  tubedem_step_callbacks cb = {sizeof cb, stop_at_third, NULL, &calls};
  TH_ASSERT_OK(tubedem_world_set_callbacks(w, &cb));
  assert_int_equal(tubedem_world_step(w, 10), TUBEDEM_E_CALLBACK);
  /* a pre-step stop: two steps were done, the third not */
  assert_int_equal(tubedem_world_get_step_count(w), 2);
  TH_ASSERT_NEAR(tubedem_world_get_time(w), 2e-6, 1e-20);
  assert_non_null(strstr(tubedem_world_last_error(w), "pre-step"));
  TH_ASSERT_OK(tubedem_world_set_callbacks(w, NULL));
  TH_ASSERT_OK(tubedem_world_step(w, 3));
  assert_int_equal(tubedem_world_get_step_count(w), 5);
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
}

static void test_unstable_step_refused(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  tubedem_world *w = world_make(1e-3, NULL);
  tubedem_tube_def td = tube_def(law);
  tubedem_tube_id id;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
  bend_tube(w, id, 0.1);
  double crit;
  TH_ASSERT_OK(tubedem_world_get_critical_dt(w, &crit));
  assert_true(crit > 1e-7 && crit < 1e-4);
  tubedem_body_state before[7], after[7];
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, before, 7));
  assert_int_equal(tubedem_world_step(w, 1), TUBEDEM_E_UNSTABLE);
  assert_non_null(strstr(tubedem_world_last_error(w), "dt = 0.001"));
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, after, 7));
  assert_memory_equal(before, after, sizeof before);
  assert_int_equal(tubedem_world_get_step_count(w), 0);
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
}

/* world.h's limits: a state beyond them is refused by the setter; a step
 * that would leave one (gravity of 1e12 m/s^2 gives 1e4 m/s within 1e-8 s
 * times the steps taken) fails with E_NUMERIC, the world as it was. The
 * values are finite throughout: only the limits catch them. */
static void test_limits(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  const double g[3] = {0.0, 0.0, -1e12};
  tubedem_world *w = world_make(1e-7, g);
  tubedem_tube_def td = tube_def(law);
  tubedem_tube_id id;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
  tubedem_body_state before[7], after[7], fast[7];
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, before, 7));
  memcpy(fast, before, sizeof fast);
  fast[3].vel[0] = 2.0 * TUBEDEM_MAX_SPEED;
  assert_int_equal(tubedem_tube_set_segments(w, id, fast, 7), TUBEDEM_E_INVALID);
  assert_non_null(strstr(tubedem_world_last_error(w), "states[3]"));
  memcpy(fast, before, sizeof fast);
  fast[0].pos[2] = -2.0 * TUBEDEM_MAX_COORD;
  assert_int_equal(tubedem_tube_set_segments(w, id, fast, 7), TUBEDEM_E_INVALID);
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, after, 7));
  assert_memory_equal(before, after, sizeof before);
  /* 1e4 m/s is reached after 1e-8 s of this gravity: within the first
   * step of 1e-7 s the speed passes the limit */
  assert_int_equal(tubedem_world_step(w, 5), TUBEDEM_E_NUMERIC);
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, after, 7));
  assert_memory_equal(before, after, sizeof before);
  assert_int_equal(tubedem_world_get_step_count(w), 0);
  td.velocity[1] = 2.0 * TUBEDEM_MAX_SPEED;
  tubedem_error err;
  assert_int_equal(tubedem_tube_derive(&td, &(tubedem_tube_info){0}, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "TUBEDEM_MAX_SPEED"));
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
}

/* The estimate must be safe: the scene stays bounded just below it, and
 * blows up (refused as non-finite, world unchanged) well above it. */
static void test_critical_dt_is_safe(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  tubedem_world_def wd;
  tubedem_world_def_init(&wd, sizeof wd);
  wd.stability = TUBEDEM_STABILITY_IGNORE;
  wd.gravity[2] = 0;
  tubedem_world *w = NULL;
  TH_ASSERT_OK(tubedem_world_create(&wd, &w, NULL));
  tubedem_tube_def td = tube_def(law);
  tubedem_tube_id id;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
  bend_tube(w, id, 0.2);
  double crit;
  TH_ASSERT_OK(tubedem_world_get_critical_dt(w, &crit));
  TH_ASSERT_OK(tubedem_world_set_dt(w, 0.95 * crit));
  TH_ASSERT_OK(tubedem_world_step(w, 20000));
  tubedem_world_energy e;
  TH_ASSERT_OK(tubedem_world_get_energy(w, &e));
  assert_true(isfinite(e.kinetic + e.elastic));
  /* far above the limit the step fails with a non-finite force, and a failed
   * step changes nothing */
  TH_ASSERT_OK(tubedem_world_set_dt(w, 20.0 * crit));
  tubedem_status s = TUBEDEM_OK;
  tubedem_body_state last[7], now[7];
  uint64_t n = 0;
  for (; n < 2000 && s == TUBEDEM_OK; n++) {
    TH_ASSERT_OK(tubedem_tube_get_segments(w, id, last, 7));
    s = tubedem_world_step(w, 1);
  }
  assert_int_equal(s, TUBEDEM_E_NUMERIC);
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, now, 7));
  assert_memory_equal(last, now, sizeof last);
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
}

/* A tube laid flat on a plane comes to rest with the plane carrying its
 * weight: after 0.1 s (some 30 periods of the slowest contact mode, damped at
 * 0.9 of critical) the residual motion is below 1e-6 of the weight. */
static void test_rest_on_plane(void **st)
{
  (void)st;
  tubedem_joint_law *law = linear_law();
  tubedem_world *w = world_make(4e-7, NULL); /* heavy damping lowers the stable step */
  tubedem_contact_params cp;
  tubedem_contact_params_init(&cp, sizeof cp);
  cp.k_n = 1e6;
  cp.damping_ratio = 0.9;
  tubedem_contact_model *cm = NULL;
  TH_ASSERT_OK(tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &cm, NULL));
  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.contact = cm;
  tubedem_element_id el;
  TH_ASSERT_OK(tubedem_world_add_element(w, &ed, &el));
  tubedem_tube_def td = tube_def(law);
  td.origin[2] = 0.00412; /* touching */
  td.damping_ratio = 0.5;
  td.flags = TUBEDEM_TUBE_CB_FROM_RATIO;
  tubedem_tube_id id;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
  TH_ASSERT_OK(tubedem_world_step(w, 250000));
  double f[3], tq[3];
  TH_ASSERT_OK(tubedem_element_get_force(w, el, f, tq));
  tubedem_tube_info info;
  TH_ASSERT_OK(tubedem_tube_get_info(w, id, &info));
  double weight = 7 * info.gravity_mass * 9.81;
  /* the plane is pushed down (-z) by the weight */
  TH_ASSERT_REL(-f[2], weight, 1e-6);
  assert_true(tubedem_world_get_contact_count(w) >= 7);
  tubedem_contact_record rec[64];
  size_t nc = tubedem_world_get_contact_count(w);
  TH_ASSERT_OK(tubedem_world_get_contacts(w, rec, nc));
  for (size_t i = 0; i < nc; i++) {
    assert_int_equal(rec[i].a.kind, TUBEDEM_BODY_ELEMENT); /* the plane */
    assert_int_equal(rec[i].a.index, el.index);
    assert_int_equal(rec[i].b.kind, TUBEDEM_BODY_SEGMENT);
    assert_true(rec[i].b.index < (uint32_t)info.n_segments);
    assert_true(rec[i].overlap > 0);
  }
  tubedem_world_destroy(w);
  tubedem_contact_model_destroy(cm);
  tubedem_joint_law_destroy(law);
}

/*
 * Host-driven stepping through the public kernels, in the order host.h
 * documents, reproduces the world's step bit for bit: a combined-law tube
 * (plastic state) falling bent onto a plane (element contacts).
 */
static void test_host_matches_world(void **st)
{
  (void)st;
  tubedem_bending_params p = th_params_default();
  tubedem_joint_law *law = th_law_make(tubedem_joint_law_type_combined(), &p);
  tubedem_contact_model *cm = th_contact_linear_default();
  tubedem_world *w = world_make(1e-6, NULL);
  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.contact = cm;
  tubedem_element_id el;
  TH_ASSERT_OK(tubedem_world_add_element(w, &ed, &el));
  tubedem_tube_def td = tube_def(law);
  td.damping_ratio = 0.1;
  td.velocity[2] = -0.5;
  tubedem_tube_id id;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id));
  bend_tube(w, id, 0.12); /* beyond theta_b at the middle joints: plastic */
  tubedem_tube_info info;
  TH_ASSERT_OK(tubedem_tube_get_info(w, id, &info));
  enum { N = 7 };
  tubedem_body_state seg[N];
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, seg, N));
  for (int i = 0; i < N; i++)
    seg[i].pos[2] += 0.006, seg[i].vel[2] = -0.5;
  TH_ASSERT_OK(tubedem_tube_set_segments(w, id, seg, N));
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, seg, N));

  size_t ss = tubedem_joint_law_get_state_size(info.law);
  unsigned char state[(N - 1) * 64];
  assert_true(ss * (N - 1) <= sizeof state);
  TH_ASSERT_OK(tubedem_joint_law_init_states(info.law, &info.joint, N - 1, state));
  tubedem_body_mass m = {info.segment_mass, info.inertia_axial, info.inertia_transverse};
  tubedem_body_force f[N];
  tubedem_joint_input jin[N - 1];
  tubedem_joint_output jout[N - 1];
  tubedem_body_state plane;
  TH_ASSERT_OK(tubedem_element_get_state(w, el, &plane));
  const double g[3] = {0, 0, -9.81}, dt = 1e-6;
  int touched = 0;
  for (int step = 0; step <= 30000; step++) {
    if (step > 0)
      for (int i = 0; i < N; i++) {
        tubedem_body_kick(&seg[i], &f[i], &m, 0.5 * dt);
        tubedem_body_drift(&seg[i], &m, dt);
      }
    for (int i = 0; i < N; i++) {
      th_scale(f[i].force, g, info.gravity_mass);
      th_v3_set(f[i].torque, 0, 0, 0);
    }
    tubedem_status s = tubedem_tube_joint_forces(&info, N, seg, state, state, jin, jout, f);
    assert_int_equal(s, TUBEDEM_OK);
    double normal[3] = {0, 0, 1};
    for (int k = 0; k < N; k++) {
      double p0[3], p1[3];
      tubedem_body_segment_ends(&seg[k], 0.5 * info.segment_length, p0, p1);
      for (int part = 0; part < 2; part++) {
        const double *q = part == 0 ? p0 : p1;
        tubedem_contact_geometry geo;
        if (!tubedem_geometry_plane_capsule(plane.pos, normal, q, q, info.outer_radius, 0.0, &geo) ||
            !(geo.overlap > 0))
          continue;
        touched = 1;
        tubedem_contact_input in;
        tubedem_contact_output out;
        tubedem_contact_input_make(&geo, &plane, INFINITY, INFINITY, INFINITY, 0.0, &seg[k],
                                   info.outer_radius, m.mass, 0.5 * info.k_radial,
                                   0.5 * info.c_radial, &in);
        TH_ASSERT_OK(tubedem_contact_evaluate(cm, 1, &in, &out));
        tubedem_body_force fe;
        memset(&fe, 0, sizeof fe);
        tubedem_contact_scatter(&in, &out, &plane, &seg[k], &fe, &f[k]);
      }
    }
    if (step > 0)
      for (int i = 0; i < N; i++)
        tubedem_body_kick(&seg[i], &f[i], &m, 0.5 * dt);
  }
  assert_true(touched);
  TH_ASSERT_OK(tubedem_world_step(w, 30000));
  tubedem_body_state ws[N];
  TH_ASSERT_OK(tubedem_tube_get_segments(w, id, ws, N));
  /* bit for bit: the same kernels in the same order */
  assert_memory_equal(ws, seg, sizeof ws);
  unsigned char wstate[sizeof state];
  TH_ASSERT_OK(tubedem_tube_get_joint_states(w, id, wstate, ss * (N - 1)));
  assert_memory_equal(wstate, state, ss * (N - 1));
  tubedem_world_destroy(w);
  tubedem_contact_model_destroy(cm);
  tubedem_joint_law_destroy(law);
}

/* Two tubes, one dropped across the other onto a plane: the host's loop of
 * public kernels with tube-tube contacts (all pairs a < b that are not joined
 * neighbours, in (a, b) order, as host.h documents) against the world's step,
 * which scatters them per segment on its threads. */
static void test_host_matches_world_contacts(void **st)
{
  (void)st;
  tubedem_bending_params p = th_params_default();
  tubedem_joint_law *law = th_law_make(tubedem_joint_law_type_combined(), &p);
  tubedem_contact_model *cm = th_contact_linear_default();
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  wd.dt = 1e-6;
  wd.tube_contact = cm;
  wd.threads = 2; /* the per-segment scatter split over threads */
  tubedem_world *w = NULL;
  TH_ASSERT_OK(tubedem_world_create(&wd, &w, NULL));
  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.contact = cm;
  tubedem_element_id el;
  TH_ASSERT_OK(tubedem_world_add_element(w, &ed, &el));
  enum { N = 7, T = 2, NS = T * N };
  tubedem_tube_def td = tube_def(law);
  td.damping_ratio = 0.1;
  tubedem_tube_id id[T];
  tubedem_tube_info info[T];
  /* A along x resting just above the plane, B along y across A's middle,
   * falling onto it */
  const double r = 0.5 * td.outer_diameter, L = td.length;
  td.origin[2] = r + 1e-4;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id[0]));
  td.axis[0] = 0, td.axis[1] = 1;
  td.origin[0] = 0.5 * L, td.origin[1] = -0.5 * L, td.origin[2] = 3 * r + 2e-4;
  td.velocity[2] = -0.5;
  TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &id[1]));
  tubedem_body_state seg[NS];
  for (int t = 0; t < T; t++) {
    TH_ASSERT_OK(tubedem_tube_get_info(w, id[t], &info[t]));
    assert_int_equal(info[t].n_segments, N);
    TH_ASSERT_OK(tubedem_tube_get_segments(w, id[t], &seg[t * N], N));
  }
  size_t ss = tubedem_joint_law_get_state_size(info[0].law);
  unsigned char state[T][(N - 1) * 64];
  assert_true(ss * (N - 1) <= sizeof state[0]);
  for (int t = 0; t < T; t++)
    TH_ASSERT_OK(tubedem_joint_law_init_states(info[t].law, &info[t].joint, N - 1, state[t]));
  tubedem_body_mass m = {info[0].segment_mass, info[0].inertia_axial, info[0].inertia_transverse};
  const double S = info[0].segment_length, kd = info[0].k_radial, cd = info[0].c_radial;
  tubedem_body_force f[NS];
  tubedem_joint_input jin[N - 1];
  tubedem_joint_output jout[N - 1];
  tubedem_body_state plane;
  TH_ASSERT_OK(tubedem_element_get_state(w, el, &plane));
  const double g[3] = {0, 0, -9.81}, dt = 1e-6, normal[3] = {0, 0, 1};
  int crossed = 0;
  enum { STEPS = 6000 };
  for (int step = 0; step <= STEPS; step++) {
    if (step > 0)
      for (int i = 0; i < NS; i++) {
        tubedem_body_kick(&seg[i], &f[i], &m, 0.5 * dt);
        tubedem_body_drift(&seg[i], &m, dt);
      }
    for (int i = 0; i < NS; i++) {
      th_scale(f[i].force, g, info[0].gravity_mass);
      th_v3_set(f[i].torque, 0, 0, 0);
    }
    for (int t = 0; t < T; t++)
      assert_int_equal(tubedem_tube_joint_forces(&info[t], N, &seg[t * N], state[t], state[t], jin,
                                                 jout, &f[t * N]),
                       TUBEDEM_OK);
    double ends[NS][6];
    for (int k = 0; k < NS; k++)
      tubedem_body_segment_ends(&seg[k], 0.5 * S, ends[k], ends[k] + 3);
    for (int k = 0; k < NS; k++)
      for (int part = 0; part < 2; part++) {
        const double *q = ends[k] + 3 * part;
        tubedem_contact_geometry geo;
        if (!tubedem_geometry_plane_capsule(plane.pos, normal, q, q, r, 0.0, &geo) ||
            !(geo.overlap > 0))
          continue;
        tubedem_contact_input in;
        tubedem_contact_output out;
        tubedem_contact_input_make(&geo, &plane, INFINITY, INFINITY, INFINITY, 0.0, &seg[k], r,
                                   m.mass, 0.5 * kd, 0.5 * cd, &in);
        TH_ASSERT_OK(tubedem_contact_evaluate(cm, 1, &in, &out));
        tubedem_body_force fe;
        memset(&fe, 0, sizeof fe);
        tubedem_contact_scatter(&in, &out, &plane, &seg[k], &fe, &f[k]);
      }
    for (int a = 0; a < NS; a++)
      for (int b = a + 1; b < NS; b++) {
        if (a / N == b / N && b - a <= 1)
          continue; /* joined neighbours */
        tubedem_contact_geometry geo;
        if (!tubedem_geometry_capsule_capsule(ends[a], ends[a] + 3, r, ends[b], ends[b] + 3, r, 0.0,
                                              &geo) ||
            !(geo.overlap > 0))
          continue;
        crossed |= a / N != b / N;
        tubedem_contact_input in;
        tubedem_contact_output out;
        tubedem_contact_input_make(&geo, &seg[a], r, m.mass, kd, cd, &seg[b], r, m.mass, kd, cd,
                                   &in);
        TH_ASSERT_OK(tubedem_contact_evaluate(cm, 1, &in, &out));
        tubedem_contact_scatter(&in, &out, &seg[a], &seg[b], &f[a], &f[b]);
      }
    if (step > 0)
      for (int i = 0; i < NS; i++)
        tubedem_body_kick(&seg[i], &f[i], &m, 0.5 * dt);
  }
  assert_true(crossed); /* the tubes did meet */
  TH_ASSERT_OK(tubedem_world_step(w, STEPS));
  for (int t = 0; t < T; t++) {
    tubedem_body_state ws[N];
    TH_ASSERT_OK(tubedem_tube_get_segments(w, id[t], ws, N));
    assert_memory_equal(ws, &seg[t * N], sizeof ws);
  }
  tubedem_world_destroy(w);
  tubedem_contact_model_destroy(cm);
  tubedem_joint_law_destroy(law);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_world_def_errors),    cmocka_unit_test(test_tube_def_errors),
      cmocka_unit_test(test_stale_handles),       cmocka_unit_test(test_callbacks_and_lock),
      cmocka_unit_test(test_unstable_step_refused), cmocka_unit_test(test_critical_dt_is_safe),
      cmocka_unit_test(test_rest_on_plane),       cmocka_unit_test(test_host_matches_world),
      cmocka_unit_test(test_host_matches_world_contacts), cmocka_unit_test(test_limits),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
