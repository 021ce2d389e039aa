/*
 * Internal to the bulk scene (bulk.c, bulk_place.c): the scene's struct
 * and what its two files share.
 */
#ifndef TUBEDEM_SCENES_BULK_PRIVATE_H
#define TUBEDEM_SCENES_BULK_PRIVATE_H

#include "core/alloc.h"
#include "tubedem/bulk.h"
#include "tubedem/world.h"

/* Clearance between neighbouring slots and from the walls, m. Large enough
 * that round-off of the placement can never make two capsules touch. */
#define BULK_GAP 0.002

struct tubedem_bulk {
  tubedem_bulk_def def;
  tubedem_allocator alloc;
  tubedem_world *world;
  tubedem_joint_law *law;
  tubedem_contact_model *contact;
  tubedem_element_id plate;
  int phase;
  double box_side, initial_top, critical_dt;
  int layers;
  double pile_height, plate_z0, plate_target, settle_time, max_speed;
  int settled;
  double total_mass, rms_speed;
  /* plate force accumulated by the post-step callback over a sample */
  double force_sum;
  uint64_t force_steps;
  uint64_t steps_per_sample;
  tubedem_bulk_sample *samples;
  size_t n_samples, cap_samples;
};

/* The error of a world call, with what the scene was doing. */
static inline tubedem_status td_bulk_world_fail(tubedem_world *w, tubedem_status s, tubedem_error *err,
                                                 const char *what)
{
  return tubedem_error_set(err, s, "bulk: %s: %s", what, tubedem_world_last_error(w));
}

/* Draw the tubes of the def's seed and add them to the world, in layers of
 * slots (bulk_place.c); sets layers, initial_top and total_mass. */
tubedem_status tubedem_i_bulk_place(tubedem_bulk *b, tubedem_error *err);

#endif
