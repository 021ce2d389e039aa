/*
 * The world's tubes (world.h, "Tubes"): adding one (its segments, joints
 * and joint-law states appended to the flat arrays), removing one (the
 * later rows moved down), reading and setting its segments, reading its
 * joints and law states, and listing the live tubes. A tube's own
 * properties are derived in tube_def.c.
 */
#include <string.h>

#include "core/mathx.h"
#include "world/world_internal.h"
#include "world/world_private.h"

static td_tube *tube_get(const tubedem_world *w, tubedem_tube_id id)
{
  if (!w || id.index >= w->n_tubes)
    return NULL;
  td_tube *t = &w->tubes[id.index];
  if (t->generation != id.generation || !(t->generation & 1u))
    return NULL;
  return t;
}

/* Grow a set of parallel arrays from cap to at least need elements, all or
 * none: on failure every array keeps its memory and content. */
static int grow_set(const tubedem_allocator *a, const td_arr *arr, int count, size_t *cap,
                    size_t need, size_t first)
{
  if (need <= *cap)
    return 1;
  void *fresh[16];
  if (count > (int)(sizeof fresh / sizeof fresh[0]))
    return 0;
  size_t n = *cap ? *cap : first;
  while (n < need)
    n *= 2;
  for (int i = 0; i < count; i++) {
    fresh[i] = tubedem_i_alloc(a, n * arr[i].elem);
    if (!fresh[i]) {
      for (int k = 0; k < i; k++)
        tubedem_i_free(a, fresh[k], n * arr[k].elem);
      return 0;
    }
  }
  for (int i = 0; i < count; i++) {
    if (*arr[i].ptr && *cap)
      memcpy(fresh[i], *arr[i].ptr, *cap * arr[i].elem);
    tubedem_i_free(a, *arr[i].ptr, *cap * arr[i].elem);
    *arr[i].ptr = fresh[i];
  }
  *cap = n;
  return 1;
}

/* The per-segment arrays (world_private.h). */
int tubedem_i_world_segment_arrays(tubedem_world *w, td_arr *a)
{
  const td_arr segs[] = {
      {(void **)&w->seg[0], sizeof *w->seg[0]},     {(void **)&w->seg[1], sizeof *w->seg[1]},
      {(void **)&w->force[0], sizeof *w->force[0]}, {(void **)&w->force[1], sizeof *w->force[1]},
      {(void **)&w->mass, sizeof *w->mass},         {(void **)&w->radius, sizeof(double)},
      {(void **)&w->kdent, sizeof(double)},         {(void **)&w->cdent, sizeof(double)},
      {(void **)&w->gmass, sizeof(double)},         {(void **)&w->seg_tube, sizeof(uint32_t)},
      {(void **)&w->bp.cell, 3 * sizeof(int32_t)},  {(void **)&w->bp.ref, 6 * sizeof(double)},
      {(void **)&w->ends, 6 * sizeof(double)},      {(void **)&w->minv, sizeof *w->minv},
      {(void **)&w->ahead.seg, sizeof *w->ahead.seg},
  };
  const int n = (int)(sizeof segs / sizeof segs[0]);
  _Static_assert(sizeof segs / sizeof segs[0] <= TD_SEGMENT_ARRAYS_MAX, "segment_arrays: at most 16");
  memcpy(a, segs, sizeof segs);
  return n;
}

/* Make room for ns more segments, nj more joints and sb more state bytes. */
static int reserve_bodies(tubedem_world *w, size_t ns, size_t nj, size_t sb)
{
  td_arr segs[TD_SEGMENT_ARRAYS_MAX];
  const int nsa = tubedem_i_world_segment_arrays(w, segs);
  const td_arr joints[] = {
      {(void **)&w->jout[0], sizeof *w->jout[0]},
      {(void **)&w->jout[1], sizeof *w->jout[1]},
  };
  const td_arr states[] = {{(void **)&w->jstate[0], 1}, {(void **)&w->jstate[1], 1}};
  return grow_set(&w->alloc, segs, nsa, &w->cap_seg, w->n_seg + ns, 64) &&
         grow_set(&w->alloc, joints, 2, &w->cap_joint, w->n_joint + nj, 64) &&
         grow_set(&w->alloc, states, 2, &w->cap_state, w->state_bytes + sb, 1024);
}

/* Joint states are 16-byte aligned per tube so that any law's struct fits. */
static size_t align16(size_t n) { return (n + 15u) & ~(size_t)15u; }

tubedem_status tubedem_world_add_tube(tubedem_world *w, const tubedem_tube_def *def,
                                      tubedem_tube_id *id)
{
  TD_LOCKED_CHECK(w);
  tubedem_error e;
  tubedem_error_clear(&e);
  if (!def)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "tubedem_world_add_tube: def is NULL");
  if (!def->law)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "tubedem_world_add_tube: law is NULL (required)");
  tubedem_tube_info info;
  if (tubedem_tube_derive(def, &info, &e) != TUBEDEM_OK)
    return tubedem_i_world_from_err(w, &e);
  /* a law of our own when kb or cb were derived */
  tubedem_joint_law *own = NULL;
  if (def->flags & (TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO)) {
    if (!isfinite(info.kb))
      return tubedem_i_world_error(w, TUBEDEM_E_INVALID,
                         "tube flags = %u: deriving kb or cb needs a built-in law, not '%s'",
                         def->flags, tubedem_joint_law_get_name(def->law));
    tubedem_bending_params p;
    memcpy(&p, tubedem_joint_law_get_params(def->law), sizeof p);
    p.kb = info.kb;
    p.cb = info.cb;
    if (tubedem_joint_law_create(tubedem_joint_law_get_type(def->law), &p, &w->alloc, &own, &e) !=
        TUBEDEM_OK)
      return tubedem_i_world_from_err(w, &e);
    info.law = own;
  }
  if (tubedem_joint_law_check_def(info.law, &info.joint, &e) != TUBEDEM_OK) {
    tubedem_joint_law_destroy(own);
    return tubedem_i_world_from_err(w, &e);
  }
  size_t ns = (size_t)info.n_segments, nj = (size_t)info.n_joints;
  size_t ss = tubedem_joint_law_get_state_size(info.law);
  size_t sb = align16(ss * nj);
  size_t slot = w->n_tubes;
  for (size_t i = 0; i < w->n_tubes; i++)
    if (!(w->tubes[i].generation & 1u)) {
      slot = i;
      break;
    }
  int ok = reserve_bodies(w, ns, nj, sb);
  if (ok && slot == w->n_tubes)
    ok = tubedem_i_grow(&w->alloc, (void **)&w->tubes, &w->cap_tubes, w->n_tubes + 1, sizeof *w->tubes);
  if (!ok) {
    tubedem_joint_law_destroy(own);
    return tubedem_i_world_error(w, TUBEDEM_E_NOMEM, "tubedem_world_add_tube: out of memory");
  }
  /* segments are appended at the end, whatever the slot */
  td_tube *t = &w->tubes[slot];
  uint32_t gen = (slot == w->n_tubes) ? 1u : t->generation + 1u;
  memset(t, 0, sizeof *t);
  t->generation = gen;
  t->def = *def;
  t->def.struct_size = sizeof t->def;
  t->info = info;
  t->own_law = own;
  t->seg0 = w->n_seg;
  t->nseg = ns;
  t->joint0 = w->n_joint;
  t->njoint = nj;
  t->state0 = w->state_bytes;
  t->state_size = ss;
  tubedem_tube_initial_states(def, &w->seg[0][t->seg0], ns);
  tubedem_body_mass bm = {info.segment_mass, info.inertia_axial, info.inertia_transverse};
  for (size_t i = 0; i < ns; i++) {
    size_t k = t->seg0 + i;
    w->mass[k] = bm;
    w->radius[k] = info.outer_radius;
    w->kdent[k] = info.k_radial;
    w->cdent[k] = info.c_radial;
    w->gmass[k] = info.gravity_mass;
    w->seg_tube[k] = (uint32_t)slot;
    memset(&w->force[0][k], 0, sizeof w->force[0][k]);
  }
  if (ss > 0)
    tubedem_joint_law_init_states(info.law, &info.joint, nj, w->jstate[0] + t->state0);
  memset(&w->jout[0][t->joint0], 0, nj * sizeof w->jout[0][0]);
  w->n_seg += ns;
  w->n_joint += nj;
  w->state_bytes += sb;
  if (slot == w->n_tubes)
    w->n_tubes++;
  w->crit_dt = NAN;
  w->minv_h = NAN;
  w->dirty = 1;
  w->rc.generation++;
  w->bp.valid = 0;
  if (id) {
    id->index = (uint32_t)slot;
    id->generation = gen;
  }
  return TUBEDEM_OK;
}

/* Remove the tube's segment range (and likewise joints, states) by moving
 * the later ones down. */
tubedem_status tubedem_world_remove_tube(tubedem_world *w, tubedem_tube_id id)
{
  TD_LOCKED_CHECK(w);
  td_tube *t = tube_get(w, id);
  if (!t)
    return tubedem_i_world_error(w, TUBEDEM_E_STALE, "tubedem_world_remove_tube: tube {%u, %u} does not exist",
                       id.index, id.generation);
  size_t s0 = t->seg0, ns = t->nseg, j0 = t->joint0, nj = t->njoint, b0 = t->state0;
  size_t sb = align16(t->state_size * nj);
  size_t tail_s = w->n_seg - s0 - ns, tail_j = w->n_joint - j0 - nj, tail_b = w->state_bytes - b0 - sb;
  memmove(&w->seg[0][s0], &w->seg[0][s0 + ns], tail_s * sizeof w->seg[0][0]);
  memmove(&w->force[0][s0], &w->force[0][s0 + ns], tail_s * sizeof w->force[0][0]);
  memmove(&w->mass[s0], &w->mass[s0 + ns], tail_s * sizeof w->mass[0]);
  memmove(&w->minv[s0], &w->minv[s0 + ns], tail_s * sizeof w->minv[0]);
  memmove(&w->radius[s0], &w->radius[s0 + ns], tail_s * sizeof(double));
  memmove(&w->kdent[s0], &w->kdent[s0 + ns], tail_s * sizeof(double));
  memmove(&w->cdent[s0], &w->cdent[s0 + ns], tail_s * sizeof(double));
  memmove(&w->gmass[s0], &w->gmass[s0 + ns], tail_s * sizeof(double));
  memmove(&w->seg_tube[s0], &w->seg_tube[s0 + ns], tail_s * sizeof(uint32_t));
  memmove(&w->jout[0][j0], &w->jout[0][j0 + nj], tail_j * sizeof w->jout[0][0]);
  if (tail_b)
    memmove(w->jstate[0] + b0, w->jstate[0] + b0 + sb, tail_b);
  w->n_seg -= ns;
  w->n_joint -= nj;
  w->state_bytes -= sb;
  for (size_t i = 0; i < w->n_tubes; i++) {
    td_tube *u = &w->tubes[i];
    if (!(u->generation & 1u) || u == t)
      continue;
    if (u->seg0 > s0)
      u->seg0 -= ns;
    if (u->joint0 > j0)
      u->joint0 -= nj;
    if (u->state0 > b0)
      u->state0 -= sb;
  }
  tubedem_joint_law_destroy(t->own_law);
  t->own_law = NULL;
  t->generation++; /* even: dead */
  /* contacts of the last step refer to old indices: drop them */
  w->n_contacts[0] = 0;
  w->crit_dt = NAN;
  w->dirty = 1;
  w->rc.generation++;
  w->bp.valid = 0;
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_get_info(const tubedem_world *w, tubedem_tube_id id,
                                     tubedem_tube_info *info)
{
  const td_tube *t = tube_get(w, id);
  if (!t || !info)
    return t ? TUBEDEM_E_INVALID : TUBEDEM_E_STALE;
  *info = t->info;
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_get_segments(const tubedem_world *w, tubedem_tube_id id,
                                         tubedem_body_state *states, size_t n)
{
  const td_tube *t = tube_get(w, id);
  if (!t)
    return TUBEDEM_E_STALE;
  if (!states || n != t->nseg)
    return TUBEDEM_E_INVALID;
  memcpy(states, &w->seg[0][t->seg0], n * sizeof *states);
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_set_segments(tubedem_world *w, tubedem_tube_id id,
                                         const tubedem_body_state *states, size_t n)
{
  TD_LOCKED_CHECK(w);
  td_tube *t = tube_get(w, id);
  if (!t)
    return tubedem_i_world_error(w, TUBEDEM_E_STALE, "tubedem_tube_set_segments: stale tube {%u, %u}",
                       id.index, id.generation);
  if (!states)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "tubedem_tube_set_segments: states is NULL");
  if (n != t->nseg)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "tubedem_tube_set_segments: n = %zu: expected %zu",
                       n, t->nseg);
  for (size_t i = 0; i < n; i++) {
    const tubedem_body_state *s = &states[i];
    int ok = v3_finite(s->pos) && v3_finite(s->vel) && v3_finite(s->omega) && q_norm(s->rot) > 0.5 &&
             isfinite(q_norm(s->rot));
    if (!ok)
      return tubedem_i_world_error(w, TUBEDEM_E_INVALID,
                         "tubedem_tube_set_segments: states[%zu] is not finite or its quaternion "
                         "is far from unit (|q| = %g)",
                         i, q_norm(s->rot));
    const double x = v3_norm(s->pos), v = v3_norm(s->vel), om = v3_norm(s->omega);
    if (!(x <= TUBEDEM_MAX_COORD && v <= TUBEDEM_MAX_SPEED && om <= TUBEDEM_MAX_SPIN))
      return tubedem_i_world_error(w, TUBEDEM_E_INVALID,
                         "tubedem_tube_set_segments: states[%zu]: |pos| %g m, |vel| %g m/s, "
                         "|omega| %g rad/s: expected at most TUBEDEM_MAX_COORD %g, "
                         "TUBEDEM_MAX_SPEED %g, TUBEDEM_MAX_SPIN %g",
                         i, x, v, om, TUBEDEM_MAX_COORD, TUBEDEM_MAX_SPEED, TUBEDEM_MAX_SPIN);
  }
  for (size_t i = 0; i < n; i++) {
    w->seg[0][t->seg0 + i] = states[i];
    q_normalize(w->seg[0][t->seg0 + i].rot);
  }
  w->dirty = 1;
  w->rc.generation++;
  w->bp.valid = 0;
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_get_joints(const tubedem_world *w, tubedem_tube_id id,
                                       tubedem_joint_output *joints, size_t n)
{
  const td_tube *t = tube_get(w, id);
  if (!t)
    return TUBEDEM_E_STALE;
  if ((n > 0 && !joints) || n != t->njoint)
    return TUBEDEM_E_INVALID;
  memcpy(joints, &w->jout[0][t->joint0], n * sizeof *joints);
  return TUBEDEM_OK;
}

const tubedem_joint_output *tubedem_i_tube_joints(const tubedem_world *w, tubedem_tube_id id, size_t *n)
{
  const td_tube *t = tube_get(w, id);
  *n = t ? t->njoint : 0;
  return t && t->njoint ? &w->jout[0][t->joint0] : NULL;
}

tubedem_status tubedem_tube_get_joint_states(const tubedem_world *w, tubedem_tube_id id,
                                             void *states, size_t size)
{
  const td_tube *t = tube_get(w, id);
  if (!t)
    return TUBEDEM_E_STALE;
  size_t need = t->state_size * t->njoint;
  if (size != need || (need > 0 && !states))
    return TUBEDEM_E_INVALID;
  if (need)
    memcpy(states, w->jstate[0] + t->state0, need);
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_get_tubes(const tubedem_world *w, tubedem_tube_id *ids, size_t n,
                                       size_t *count)
{
  if (!w || !count)
    return TUBEDEM_E_INVALID;
  size_t c = 0;
  for (size_t i = 0; i < w->n_tubes; i++) {
    if (!(w->tubes[i].generation & 1u))
      continue;
    if (ids && c < n) {
      ids[c].index = (uint32_t)i;
      ids[c].generation = w->tubes[i].generation;
    }
    c++;
  }
  *count = c;
  return TUBEDEM_OK;
}

