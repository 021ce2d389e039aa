/*
 * tubedem/bulk.h - the bulk scene: a pile of many tubes deposited in a box
 * and compressed by a moving plate (a baler), for examples and benchmarks.
 *
 * Scene (docs/bulk.md): n_tubes straight tubes of random length
 * U(length_min, length_max) and outer diameter U(diameter_min,
 * diameter_max), wall wall_fraction * D, placed without overlap in
 * horizontal layers (tubes along x in even layers, along y in odd ones,
 * each turned by a random yaw that keeps it inside its own slot) in a square
 * box of side box_side. The box is five planes (floor and four walls),
 * elements 0 to 4 of the world; the plate is element 5, present from the
 * start and parked 10 mm above the placed tubes, so that the world has the
 * same elements in every phase.
 * Phases:
 *   1. SETTLING: gravity deposits the tubes; the pile is settled once the
 *      RMS speed sqrt(2 KE / M) of all tubes is below settle_speed (checked
 *      every check_interval steps, after at least settle_time_min), or at
 *      settle_time_max.
 *   2. COMPRESSING: a plate (a plane, solid above) is placed plate_gap
 *      above the pile's highest point and moved down at plate_speed until it
 *      is at compress_ratio times the pile height. The plate force (what the
 *      tubes push it up with, N, averaged over each sample interval) is
 *      recorded against the plate travel every sample_travel.
 *   3. DONE.
 * Both tube-tube contacts (capsule-capsule, friction) and wall contacts are
 * on; the joints run the paper's combined law (tubedem_bending_params_init
 * defaults) with kb from EI and cb from damping_ratio.
 *
 * The generator is deterministic: the same def gives the same initial state
 * on every machine (a counter-based 64-bit generator of our own, no libc
 * rand()), and the run is the world's own stepping, so the same def gives
 * bit-identical results whatever `threads` is.
 *
 * Thread rules: a scene is not thread-safe (it owns one world); distinct
 * scenes may run concurrently.
 */
#ifndef TUBEDEM_BULK_H
#define TUBEDEM_BULK_H

#include "tubedem/base.h"
#include "tubedem/world.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tubedem_bulk_def {
  size_t struct_size;     /* sizeof(tubedem_bulk_def), set by _init */
  int n_tubes;            /* N, 1 to 10000000. Default 100 */
  uint64_t seed;          /* generator seed. Default 1 */
  double length_min, length_max;     /* m, 0 < min <= max. Default 0.2, 0.3 */
  double diameter_min, diameter_max; /* outer diameter, m, 0 < min <= max. Default 0.004, 0.016 */
  double wall_fraction;   /* wall / D, 0 < f < 0.5. Default 0.1 */
  double youngs_modulus;  /* E, Pa, > 0. Default 1e9 */
  double poisson;         /* -1 < nu < 0.5. Default 0.3 */
  double density;         /* kg/m^3, > 0. Default 1000 */
  int n_segments;         /* per tube, >= 2. Default 7 */
  int n_springs;          /* per joint (the combined law takes N >= 4). Default 20 */
  double damping_ratio;   /* of the tubes' joints and dents (tubedem_tube_def), >= 0.
                             Default 0.1 (more halves the stable time step) */
  double inertia_scale;   /* tubedem_tube_def's, >= 1. Default 1 (true inertia) */
  double friction;        /* Coulomb mu, tube-tube and tube-wall, >= 0. Default 0.4 */
  double gamma_t;         /* Werner-Haff coefficient, N s/m, >= 0 (contact_model.h). Default 0.5:
                             small enough not to limit the time step of these light segments
                             (a 4 mm segment weighs 0.13 g), see docs/bulk.md */
  double contact_stiffness; /* linear normal stiffness k_n of every contact, N/m, > 0, in series
                               with the tubes' denting springs (Eq. 17). Default 1e6 */
  double contact_damping_ratio; /* normal dashpot, >= 0. Default 0.3 */
  double box_side;        /* m, >= 0; 0: 0.35 * sqrt(N / 100). Default 0 */
  double dt;              /* s, >= 0; 0: dt_fraction of tubedem_world_get_critical_dt. Default 0 */
  double dt_fraction;     /* 0 < f <= 0.9 (the world refuses above its margin 0.9).
                             Default 0.8 */
  int threads;            /* the world's threads (world.h), >= 0. Default 1 */
  double settle_speed;    /* RMS speed, m/s, > 0. Default 0.05: Werner-Haff friction has no
                             static part, so a tube resting on a slope creeps at
                             m g sin(slope) / gamma_t, centimetres per second here */
  double settle_time_min; /* s, >= 0. Default 0.1 */
  double settle_time_max; /* s, > 0. Default 1 */
  int check_interval;     /* steps between settling checks, >= 1. Default 200 */
  double settle_spin_damping; /* 0 <= f < 1: at every settling check the segments' spin about
                                 their own axes is multiplied by 1 - f. Werner-Haff friction
                                 has no rolling resistance, so a tube that rolls off the pile
                                 rolls on the floor for ever; this stands in for it while
                                 settling only (never while compressing). Default 0.5 */
  double plate_gap;       /* m, >= 0. Default 0.001 */
  double plate_speed;     /* m/s, > 0. Default 0.2 */
  double compress_ratio;  /* final plate height / pile height, 0 < r < 1. Default 0.5 */
  double sample_travel;   /* m between recorded samples, > 0. Default 2e-4 */
} tubedem_bulk_def;

TUBEDEM_API tubedem_status tubedem_bulk_def_init(tubedem_bulk_def *def, size_t struct_size);

typedef struct tubedem_bulk tubedem_bulk; /* opaque */

typedef enum tubedem_bulk_phase {
  TUBEDEM_BULK_SETTLING = 0,
  TUBEDEM_BULK_COMPRESSING = 1,
  TUBEDEM_BULK_DONE = 2
} tubedem_bulk_phase;

/* One point of the plate curve. */
typedef struct tubedem_bulk_sample {
  double time;   /* s, world time */
  double travel; /* plate travel from where it was placed, m, positive down */
  double force;  /* mean upward force of the tubes on the plate over the interval, N */
  double height; /* plate height above the floor, m */
} tubedem_bulk_sample;

typedef struct tubedem_bulk_info {
  size_t struct_size;   /* set by the callee */
  int phase;            /* tubedem_bulk_phase */
  double box_side;      /* m */
  double initial_top;   /* highest point of the placed tubes, m */
  int layers;           /* layers used by the placement */
  double dt;            /* s */
  double critical_dt;   /* s, of the world as created (without the plate) */
  double pile_height;   /* settled pile's highest point, m (NaN while settling) */
  double plate_height;  /* m (parked above the placed tubes while settling) */
  double plate_target;  /* compress_ratio * pile_height, m (NaN while settling) */
  double settle_time;   /* world time at which the pile was judged settled, s (NaN before) */
  int settled;          /* 1: by settle_speed, 0: by settle_time_max (or not yet) */
  double max_speed;     /* fastest segment at the last settling check, m/s
                           (tubedem_world_get_max_speed) */
  double rms_speed;     /* sqrt(2 KE / M) at the last settling check, m/s */
  size_t n_samples;
  double fraction_done; /* estimate, 0..1: settling counts as the first part by time over
                           settle_time_max, compression by travel */
} tubedem_bulk_info;

/*
 * Build the scene: contact models, the law, the world (def->threads), the
 * box and the tubes. On failure *out is untouched and err names the field
 * (or the world's message). The world's time step is set from def->dt or
 * dt_fraction of its critical time step.
 */
TUBEDEM_API tubedem_status tubedem_bulk_create(const tubedem_bulk_def *def, tubedem_bulk **out,
                                               tubedem_error *err);
/* NULL is a no-op. */
TUBEDEM_API void tubedem_bulk_destroy(tubedem_bulk *bulk);

/* The scene's world (owned by the scene; valid until tubedem_bulk_destroy).
 * Read it freely between calls; changing it yourself voids the scene's
 * bookkeeping. */
TUBEDEM_API tubedem_world *tubedem_bulk_get_world(tubedem_bulk *bulk);

/*
 * Advance the scene by at most max_steps steps, through phase changes; stops
 * early when DONE. *done_steps (may be NULL) receives the steps taken. A
 * failing step ends the call with the world's status (the world's message in
 * tubedem_world_last_error()); the scene stays consistent.
 */
TUBEDEM_API tubedem_status tubedem_bulk_advance(tubedem_bulk *bulk, uint64_t max_steps,
                                                uint64_t *done_steps);

TUBEDEM_API tubedem_status tubedem_bulk_get_info(const tubedem_bulk *bulk, tubedem_bulk_info *info);

/* Copy the first n recorded samples (n <= info.n_samples). */
TUBEDEM_API tubedem_status tubedem_bulk_get_samples(const tubedem_bulk *bulk,
                                                    tubedem_bulk_sample *samples, size_t n);

/*
 * Checkpoints of the scene (checkpoint.h format): the world's state and the
 * scene's bookkeeping (phase, pile height, plate, recorded samples) as the
 * file's host bytes. Load into a scene created with the same def (same
 * n_tubes and seed; the thread count may differ): the run then continues
 * bit-identically. A checkpoint taken while compressing may be loaded into a
 * fresh scene (the plate is added first). Errors as checkpoint.h's; a
 * refused file leaves world and scene unchanged, except for the one case
 * named in the message (scene data that does not fit a world that did).
 */
TUBEDEM_API tubedem_status tubedem_bulk_checkpoint_save(const tubedem_bulk *bulk, const char *path,
                                                        tubedem_error *err);
TUBEDEM_API tubedem_status tubedem_bulk_checkpoint_load(tubedem_bulk *bulk, const char *path,
                                                        tubedem_error *err);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_BULK_H */
