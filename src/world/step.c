/*
 * The step (tubedem_world_step): the integrator's two halves, the step's
 * order, commit or refusal, the stability check and the callbacks.
 *
 * A step is velocity Verlet with the exact free rotation of a symmetric
 * top as its drift (world.h, kernels/body.h): the first half kicks every
 * segment with the committed forces and drifts it (tubedem_i_step_first_half),
 * the forces are evaluated at the new positions (forces.c), and the second
 * half kicks it with them (tubedem_i_step_second_half). Both halves are
 * fused into the force evaluation's first and last passes, so that a
 * segment's state is still in cache when the next stage reads it. The
 * step works on the trial buffers and commits by swapping them, only when
 * every body is finite.
 *
 * Drift ahead. The second half kicks each body with its new forces and,
 * while the body is in registers, also makes the next step's first half
 * from the same committed state and forces, into a third state buffer
 * (td_drift_ahead): the next step starts from it instead of reading every
 * body again. The same kernel on the same inputs, so the same bits; it is
 * used only when nothing changed in between (no refresh of the forces,
 * which every change to tubes, segments or masses triggers, the same dt,
 * the next step number, no state loaded; tests/test_drift_ahead.c goes
 * through each). It saves a pass over the bodies' states, forces and
 * masses: 5% of the step of 10000 tubes, whose states stream from memory.
 */
#include <stdio.h>
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "kernels/body.h"
#include "simd/simd.h"
#include "world/parallel.h"
#include "world/world_private.h"

/* ------------------------------------------------------------------------ */
/* The integrator's two halves                                              */
/* ------------------------------------------------------------------------ */

/* The first half kick and drift of segments a..b-1, batched, and their
 * largest displacement since the pair list was built into tl->moved. */
static void drift_range(tubedem_world *w, td_tl *tl, size_t a, size_t b)
{
  if (b <= a)
    return;
  const double dt = w->def.dt;
  tubedem_body_state *s1 = w->seg[1];
  tubedem_i_simd()->kick_drift(&w->seg[0][a], &w->force[0][a], &w->minv[a], dt, &s1[a], b - a);
  tl->moved = td_moved_max(w, a, b, s1, tl->moved);
}

/* (world_private.h) Contiguous segments go in one batched call. */
void tubedem_i_step_first_half(tubedem_world *w, td_tl *tl, size_t t0, size_t t1)
{
  size_t a = 0, b = 0; /* the current run of contiguous segments */
  for (size_t ti = t0; ti < t1; ti++) {
    const td_tube *tb = &w->tubes[ti];
    if (!(tb->generation & 1u) || tb->nseg == 0)
      continue;
    if (tb->seg0 != b) {
      drift_range(w, tl, a, b);
      a = tb->seg0;
    }
    b = tb->seg0 + tb->nseg;
  }
  drift_range(w, tl, a, b);
}

/* (world_private.h) Each body's kick reads only its own force row, which
 * the force evaluation has completed for this thread's segments. */
void tubedem_i_step_second_half(tubedem_world *w, td_tl *tl, size_t lo, size_t hi)
{
  tubedem_body_state *s1 = w->seg[1];
  const tubedem_body_force *f = w->force[1];
  if (w->ahead.make) {
    /* the kick and the next step's kick and drift, one load of each body
     * (simd/kick_lanes.inl), in blocks whose new states are still in cache for
     * their displacement measure */
    const double dt = w->def.dt;
    double moved = 0.0;
    enum { BLOCK = 64 };
    for (size_t a = lo; a < hi; a += BLOCK) {
      const size_t b = hi - a < BLOCK ? hi : a + BLOCK;
      size_t bad = tubedem_i_simd()->kick_check_drift(&s1[a], &f[a], &w->minv[a], dt, &w->ahead.seg[a], b - a);
      if (bad < b - a && tl->bad == SIZE_MAX)
        tl->bad = a + bad;
      moved = td_moved_max(w, a, b, w->ahead.seg, moved);
    }
    tl->ahead_moved = moved;
  } else {
    /* batched (simd/kick_lanes.inl) */
    size_t bad = tubedem_i_simd()->kick_check(&s1[lo], &f[lo], &w->minv[lo], hi - lo);
    if (bad < hi - lo)
      tl->bad = lo + bad;
  }
}

/* ------------------------------------------------------------------------ */
/* Stepping                                                                 */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_world_set_callbacks(tubedem_world *w, const tubedem_step_callbacks *cb)
{
  TD_LOCKED_CHECK(w);
  if (!cb) {
    w->have_cb = 0;
    memset(&w->cb, 0, sizeof w->cb);
    return TUBEDEM_OK;
  }
  if (cb->struct_size < sizeof *cb)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID,
                       "callbacks struct_size = %zu: expected >= %zu", cb->struct_size, sizeof *cb);
  w->cb = *cb;
  w->have_cb = 1;
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_set_dt(tubedem_world *w, double dt)
{
  TD_LOCKED_CHECK(w);
  if (!isfinite(dt) || dt <= 0)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "dt = %g s: expected a finite value > 0", dt);
  w->def.dt = dt;
  return TUBEDEM_OK;
}

double tubedem_world_get_dt(const tubedem_world *w) { return w ? w->def.dt : NAN; }
double tubedem_world_get_time(const tubedem_world *w) { return w ? w->time : NAN; }
uint64_t tubedem_world_get_step_count(const tubedem_world *w) { return w ? w->steps : 0; }

static tubedem_status stability_check(tubedem_world *w)
{
  if (w->def.stability == TUBEDEM_STABILITY_IGNORE)
    return TUBEDEM_OK;
  double crit;
  tubedem_status s = tubedem_world_get_critical_dt(w, &crit);
  if (s != TUBEDEM_OK) {
    if (w->def.stability == TUBEDEM_STABILITY_WARN)
      return TUBEDEM_OK;
    return tubedem_i_world_error(w, TUBEDEM_E_UNSTABLE,
                       "step: cannot bound the stable time step (%s: a joint or contact law offers "
                       "no stiffness bound); set stability to TUBEDEM_STABILITY_WARN or _IGNORE to "
                       "step anyway",
                       tubedem_status_string(s));
  }
  double limit = w->def.stability_margin * crit;
  if (w->def.dt <= limit)
    return TUBEDEM_OK;
  if (w->def.stability == TUBEDEM_STABILITY_WARN) {
    if (w->def.dt != w->warned_dt && w->def.log) {
      char msg[256];
      snprintf(msg, sizeof msg, "dt = %g s exceeds %g x the critical time step %g s", w->def.dt,
               w->def.stability_margin, crit);
      w->def.log(TUBEDEM_LOG_WARNING, msg, w->def.log_user_data);
    }
    w->warned_dt = w->def.dt;
    return TUBEDEM_OK;
  }
  return tubedem_i_world_error(w, TUBEDEM_E_UNSTABLE,
                     "step: dt = %g s exceeds the stable limit %g s (margin %g x critical %g s); "
                     "lower dt, raise inertia_scale, or set stability to WARN",
                     w->def.dt, limit, w->def.stability_margin, crit);
}

static void swap_ptr(void **a, void **b)
{
  void *t = *a;
  *a = *b;
  *b = t;
}

/* Make the trial buffers the committed ones. */
static void commit(tubedem_world *w)
{
  swap_ptr((void **)&w->seg[0], (void **)&w->seg[1]);
  swap_ptr((void **)&w->force[0], (void **)&w->force[1]);
  swap_ptr((void **)&w->jout[0], (void **)&w->jout[1]);
  swap_ptr((void **)&w->jstate[0], (void **)&w->jstate[1]);
  swap_ptr((void **)&w->contacts[0], (void **)&w->contacts[1]);
  size_t c = w->cap_contacts[0];
  w->cap_contacts[0] = w->cap_contacts[1];
  w->cap_contacts[1] = c;
  w->n_contacts[0] = w->n_contacts[1];
  for (size_t e = 0; e < w->n_elements; e++) {
    td_element *el = &w->elements[e];
    el->state[0] = el->state[1];
    v3_copy(el->force[0], el->force[1]);
    v3_copy(el->torque[0], el->torque[1]);
  }
}

static tubedem_status force_error(tubedem_world *w, tubedem_status s)
{
  if (s == TUBEDEM_E_NOMEM)
    return tubedem_i_world_error(w, s, "step: out of memory (contacts or broad phase); the world is unchanged");
  if (s == TUBEDEM_E_NUMERIC)
    return tubedem_i_world_error(w, s,
                       "step %llu: a joint or contact force is not finite; the world is unchanged "
                       "(is dt stable?)",
                       (unsigned long long)w->steps);
  return tubedem_i_world_error(w, s, "step: force evaluation failed: %s", tubedem_status_string(s));
}

/* Forces of the committed state (after tubes, elements or poses changed), so
 * that the first half kick of the next step uses them. */
static tubedem_status refresh_forces(tubedem_world *w)
{
  w->ahead.valid = 0;
  memcpy(w->seg[1], w->seg[0], w->n_seg * sizeof *w->seg[1]);
  for (size_t e = 0; e < w->n_elements; e++)
    w->elements[e].state[1] = w->elements[e].state[0];
  tubedem_status s = tubedem_i_compute_forces(w, INFINITY, 0, 0);
  if (s != TUBEDEM_OK)
    return force_error(w, s);
  for (size_t i = 0; i < w->n_seg; i++)
    if (!td_body_sane(&w->seg[1][i], &w->force[1][i]))
      return force_error(w, TUBEDEM_E_NUMERIC);
  commit(w);
  w->dirty = 0;
  return TUBEDEM_OK;
}

/* One step on the trial buffers; commit by swapping on success. */
static tubedem_status step_once(tubedem_world *w)
{
  const double dt = w->def.dt;
  if (!tubedem_i_world_tl_reserve(w))
    return force_error(w, TUBEDEM_E_NOMEM);
  const int nt = w->nthreads;
  for (int t = 0; t < nt; t++) {
    w->tl[t].moved = 0;
    w->tl[t].bad = SIZE_MAX;
  }
  if (!(w->minv_h == 0.5 * dt)) {
    for (size_t i = 0; i < w->n_seg; i++)
      td_body_prepare(&w->mass[i], 0.5 * dt, &w->minv[i]);
    w->minv_h = 0.5 * dt;
  }
  static const tubedem_body_mass kinematic = {INFINITY, INFINITY, INFINITY};
  for (size_t e = 0; e < w->n_elements; e++) {
    td_element *el = &w->elements[e];
    el->state[1] = el->state[0];
    if (el->generation & 1u)
      tubedem_body_drift(&el->state[1], &kinematic, dt);
  }
  /* The first half kick and drift: done ahead by the last step when nothing
   * changed since (the same kernel on the same committed state, forces, dt
   * and masses, so the same bits), else fused into the force evaluation's
   * first pass (tubedem_i_step_first_half). The second half kick is fused
   * into its last (tubedem_i_step_second_half), and drifts the next step
   * ahead. A failed step leaves no drift ahead. */
  /* (the step number and dirty flag are belt and braces: load_state and
   * refresh_forces, the only ways to change either between steps, already
   * clear ahead_valid) */
  const int ahead = w->ahead.valid && w->ahead.steps == w->steps && w->ahead.dt == dt && !w->dirty;
  w->ahead.valid = 0;
  if (ahead) {
    swap_ptr((void **)&w->seg[1], (void **)&w->ahead.seg);
    w->ahead.n++;
  }
  w->ahead.make = w->ahead.on;
  tubedem_status s = tubedem_i_compute_forces(w, ahead ? w->ahead.moved : INFINITY, 1, !ahead);
  w->ahead.make = 0;
  if (s != TUBEDEM_OK)
    return force_error(w, s);
  size_t bad = SIZE_MAX;
  for (int t = 0; t < nt; t++)
    if (w->tl[t].bad < bad)
      bad = w->tl[t].bad;
  if (bad != SIZE_MAX)
    return tubedem_i_world_error(w, TUBEDEM_E_NUMERIC,
                       "step %llu: segment %zu left finite values; the world is unchanged (is dt "
                       "stable?)",
                       (unsigned long long)w->steps, bad);
  commit(w);
  w->steps++;
  if (w->ahead.on) {
    w->ahead.valid = 1;
    w->ahead.steps = w->steps;
    w->ahead.dt = dt;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_step(tubedem_world *w, uint64_t n_steps)
{
  TD_LOCKED_CHECK(w);
  TD_TRY(stability_check(w));
  if (w->dirty)
    TD_TRY(refresh_forces(w));
  /* keep the time exact across dt changes */
  double t0 = w->time;
  uint64_t s0 = w->steps;
  for (uint64_t k = 0; k < n_steps; k++) {
    if (w->have_cb && w->cb.pre) {
      w->locked = 1;
      int stop = w->cb.pre(w, w->time, w->cb.user_data);
      w->locked = 0;
      if (stop)
        return tubedem_i_world_error(w, TUBEDEM_E_CALLBACK, "step: the pre-step callback asked to stop at t = %g s",
                           w->time);
    }
    tubedem_status s = step_once(w);
    if (s != TUBEDEM_OK)
      return s;
    w->time = t0 + (double)(w->steps - s0) * w->def.dt;
    if (w->have_cb && w->cb.post) {
      w->locked = 1;
      int stop = w->cb.post(w, w->time, w->cb.user_data);
      w->locked = 0;
      if (stop)
        return tubedem_i_world_error(w, TUBEDEM_E_CALLBACK,
                           "step: the post-step callback asked to stop at t = %g s", w->time);
    }
  }
  return TUBEDEM_OK;
}

