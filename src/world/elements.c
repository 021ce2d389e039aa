/*
 * Machine elements (world.h, "Machine elements"): planes, cylinders and
 * boxes, static or moved at a prescribed velocity; adding, removing,
 * prescribing their motion and pose, reading their state and the force
 * the tubes put on them.
 */
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "world/world_private.h"

tubedem_status tubedem_element_def_init(tubedem_element_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->kind = TUBEDEM_ELEMENT_PLANE;
  def->rotation[0] = 1.0;
  def->radius = 0.01;
  def->half_length = 0.05;
  def->half_extents[0] = def->half_extents[1] = def->half_extents[2] = 0.05;
  return TUBEDEM_OK;
}

static td_element *element_get(const tubedem_world *w, tubedem_element_id id)
{
  if (!w || id.index >= w->n_elements)
    return NULL;
  td_element *e = &w->elements[id.index];
  if (e->generation != id.generation || !(e->generation & 1u))
    return NULL;
  return e;
}

static tubedem_status check_vec(tubedem_error *err, const char *what, const double *v)
{
  for (int i = 0; i < 3; i++)
    if (!isfinite(v[i]))
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "%s[%d] = %g: expected finite", what, i, v[i]);
  return TUBEDEM_OK;
}

static tubedem_status check_element_def(const tubedem_element_def *d, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "element def", d));
  if (d->struct_size < sizeof *d)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "element def struct_size = %zu: expected >= %zu (call "
                             "tubedem_element_def_init)",
                             d->struct_size, sizeof *d);
  if (d->kind < TUBEDEM_ELEMENT_PLANE || d->kind > TUBEDEM_ELEMENT_BOX)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "element kind = %d: expected PLANE (0), CYLINDER (1) or BOX (2)", d->kind);
  TD_TRY(check_vec(err, "position", d->position));
  TD_TRY(check_vec(err, "velocity", d->velocity));
  TD_TRY(check_vec(err, "omega", d->omega));
  double qn = q_norm(d->rotation);
  if (!isfinite(qn) || fabs(qn - 1.0) > 1e-6)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "rotation = (%g, %g, %g, %g): expected a unit quaternion", d->rotation[0],
                             d->rotation[1], d->rotation[2], d->rotation[3]);
  if (d->kind == TUBEDEM_ELEMENT_CYLINDER) {
    TD_TRY(td_check_pos(err, "radius", d->radius, "m"));
    TD_TRY(td_check_nonneg(err, "half_length", d->half_length, "m"));
  }
  if (d->kind == TUBEDEM_ELEMENT_BOX)
    for (int i = 0; i < 3; i++)
      if (!isfinite(d->half_extents[i]) || d->half_extents[i] <= 0)
        return tubedem_error_set(err, TUBEDEM_E_INVALID,
                                 "half_extents[%d] = %g m: expected a finite value > 0", i,
                                 d->half_extents[i]);
  TD_TRY(td_check_null(err, "contact", d->contact));
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_add_element(tubedem_world *w, const tubedem_element_def *def,
                                         tubedem_element_id *id)
{
  TD_LOCKED_CHECK(w);
  tubedem_error e;
  tubedem_error_clear(&e);
  if (check_element_def(def, &e) != TUBEDEM_OK)
    return tubedem_i_world_from_err(w, &e);
  size_t slot = w->n_elements;
  for (size_t i = 0; i < w->n_elements; i++)
    if (!(w->elements[i].generation & 1u)) {
      slot = i;
      break;
    }
  if (slot == w->n_elements &&
      !tubedem_i_grow(&w->alloc, (void **)&w->elements, &w->cap_elements, w->n_elements + 1, sizeof *w->elements))
    return tubedem_i_world_error(w, TUBEDEM_E_NOMEM, "tubedem_world_add_element: out of memory");
  td_element *el = &w->elements[slot];
  uint32_t gen = (slot == w->n_elements) ? 1u : el->generation + 1u;
  memset(el, 0, sizeof *el);
  el->generation = gen;
  el->def = *def;
  el->def.struct_size = sizeof el->def;
  tubedem_body_state *s = &el->state[0];
  v3_copy(s->pos, def->position);
  memcpy(s->rot, def->rotation, sizeof s->rot);
  q_normalize(s->rot);
  v3_copy(s->vel, def->velocity);
  v3_copy(s->omega, def->omega);
  if (slot == w->n_elements)
    w->n_elements++;
  w->crit_dt = NAN;
  w->dirty = 1;
  w->rc.generation++;
  if (id) {
    id->index = (uint32_t)slot;
    id->generation = gen;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_remove_element(tubedem_world *w, tubedem_element_id id)
{
  TD_LOCKED_CHECK(w);
  td_element *e = element_get(w, id);
  if (!e)
    return tubedem_i_world_error(w, TUBEDEM_E_STALE, "tubedem_world_remove_element: element {%u, %u} does not "
                                           "exist", id.index, id.generation);
  e->generation++;
  w->n_contacts[0] = 0;
  w->crit_dt = NAN;
  w->dirty = 1;
  w->rc.generation++;
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_set_velocity(tubedem_world *w, tubedem_element_id id,
                                            const double velocity[3], const double omega[3])
{
  TD_LOCKED_CHECK(w);
  td_element *e = element_get(w, id);
  if (!e)
    return tubedem_i_world_error(w, TUBEDEM_E_STALE, "tubedem_element_set_velocity: stale element {%u, %u}",
                       id.index, id.generation);
  tubedem_error err;
  static const double zero[3] = {0, 0, 0};
  if (!velocity)
    velocity = zero;
  if (!omega)
    omega = zero;
  if (check_vec(&err, "velocity", velocity) != TUBEDEM_OK || check_vec(&err, "omega", omega) != TUBEDEM_OK)
    return tubedem_i_world_from_err(w, &err);
  v3_copy(e->state[0].vel, velocity);
  v3_copy(e->state[0].omega, omega);
  /* Not dirty: the forces stored from the last step stand for the first half
   * kick of the next one (the new velocity acts from that step on, like any
   * prescription that changes between steps). Recomputing them would double
   * the cost of every step of a ramped plunger. */
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_set_pose(tubedem_world *w, tubedem_element_id id,
                                        const double position[3], const double rot[4])
{
  TD_LOCKED_CHECK(w);
  td_element *e = element_get(w, id);
  if (!e)
    return tubedem_i_world_error(w, TUBEDEM_E_STALE, "tubedem_element_set_pose: stale element {%u, %u}",
                       id.index, id.generation);
  tubedem_error err;
  if (position && check_vec(&err, "position", position) != TUBEDEM_OK)
    return tubedem_i_world_from_err(w, &err);
  if (rot) {
    double qn = q_norm(rot);
    if (!isfinite(qn) || fabs(qn - 1.0) > 1e-6)
      return tubedem_i_world_error(w, TUBEDEM_E_INVALID,
                         "tubedem_element_set_pose: rot = (%g, %g, %g, %g): expected a unit "
                         "quaternion",
                         rot[0], rot[1], rot[2], rot[3]);
  }
  if (position)
    v3_copy(e->state[0].pos, position);
  if (rot) {
    memcpy(e->state[0].rot, rot, sizeof e->state[0].rot);
    q_normalize(e->state[0].rot);
  }
  w->dirty = 1;
  w->rc.generation++;
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_get_state(const tubedem_world *w, tubedem_element_id id,
                                         tubedem_body_state *state)
{
  const td_element *e = element_get(w, id);
  if (!e)
    return TUBEDEM_E_STALE;
  if (!state)
    return TUBEDEM_E_INVALID;
  *state = e->state[0];
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_get_force(const tubedem_world *w, tubedem_element_id id,
                                         double force[3], double torque[3])
{
  const td_element *e = element_get(w, id);
  if (!e)
    return TUBEDEM_E_STALE;
  if (force)
    v3_copy(force, e->force[0]);
  if (torque)
    v3_copy(torque, e->torque[0]);
  return TUBEDEM_OK;
}

