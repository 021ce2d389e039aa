/*
 * The world's internals that the library's own scenes and the tests (linked
 * with the static library) reach; hidden symbols, not part of the ABI.
 */
#ifndef TUBEDEM_WORLD_INTERNAL_H
#define TUBEDEM_WORLD_INTERNAL_H

#include <stdint.h>

#include "tubedem/world.h"

/* Whether steps drift the next step ahead (step.c; default 1).
 * Off, every step drifts at its start: tests compare the two bit for bit. */
void tubedem_i_world_set_drift_ahead(tubedem_world *w, int on);
/* Keep each tube's element reach masks between steps (on, the default) or
 * take them afresh at every force evaluation (off: for tests). */
void tubedem_i_world_set_reach_cache(tubedem_world *w, int on);

/* The committed outputs of tube id's joints, in place (valid until the
 * world next steps or changes), and their number in *n; NULL (and *n = 0)
 * for a stale id or a tube without joints.
 * For the library's own scenes, which read a joint's angle every step
 * (tubedem_tube_get_joints copies all of every output). */
const tubedem_joint_output *tubedem_i_tube_joints(const tubedem_world *w, tubedem_tube_id id, size_t *n);

/* How many steps so far started from a drift done ahead. */
uint64_t tubedem_i_world_steps_ahead(const tubedem_world *w);

#endif
