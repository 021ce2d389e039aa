/*
 * tubedem/bend.h - the combined bending and denting test of Leblicq et al.
 * 2015 (Sec. 2.3) as one library call, for examples and calibration.
 *
 * Scene: a straight tube along world x, centred on x = 0, resting on two
 * support cylinders (axes along y) at x = -span/2 and +span/2; a plunger
 * cylinder above x = 0 moves down at `rate` from first touch, to
 * max_travel, and optionally back up to unload_travel. Gravity -z. The
 * plunger force (what the tube pushes back with, positive when pressing)
 * and its travel are recorded every sample_travel of travel, and the peak is
 * tracked at every step.
 *
 * The run is the world's own stepping (world.h) of this scene; nothing of
 * the physics is special to it.
 *
 * Thread rules: a call uses only its arguments; concurrent calls are safe.
 */
#ifndef TUBEDEM_BEND_H
#define TUBEDEM_BEND_H

#include "tubedem/base.h"
#include "tubedem/joint_law.h"
#include "tubedem/world.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { TUBEDEM_BEND_MAX_JOINTS = 64 };

/* The most samples a run may record (the plunger's path over sample_travel)
 * and the most steps it may take (path / (rate dt)): a def asking for more
 * is refused with the field named (TUBEDEM_E_INVALID). 1e10 steps are
 * hours at the fastest step; a def beyond is a mistake of units, or wants
 * the accelerated mode. */
#define TUBEDEM_BEND_MAX_SAMPLES 1e9
#define TUBEDEM_BEND_MAX_STEPS 1e10

typedef struct tubedem_bend_sample tubedem_bend_sample; /* below */

typedef struct tubedem_bend_def {
  size_t struct_size;    /* sizeof(tubedem_bend_def), set by _init */
  double span;           /* distance between the support axes, m, > 0. Default 0.2 */
  /* The tube: geometry, material, segments, springs, damping. tube.length 0
   * means span + 2 outer_diameter (the measurement format's default);
   * tube.law NULL means the combined law built from `bending`. Origin and
   * axis are set by the scene. Defaults: copper 8.24 x 0.64 mm (Table 1),
   * 7 segments, 20 springs, damping_ratio 0.2 with cb from it. */
  tubedem_tube_def tube;
  tubedem_bending_params bending; /* used when tube.law is NULL. Default Table 2, Cu200 12.9 */
  double support_radius; /* m, > 0. Default 0.01 */
  double plunger_radius; /* m, > 0. Default 0.01 */
  double friction_support; /* Coulomb mu at the supports, >= 0. Default 0.4 (Sec. 2.4) */
  double friction_plunger; /* at the plunger, >= 0. Default 0.4 */
  double contact_stiffness;/* normal stiffness of the steel contacts, N/m, > 0, in series with
                              the tube's radial (denting) springs. Default 1e8 */
  double gamma_t;        /* Werner-Haff coefficient of the support and plunger contacts, N s/m,
                            >= 0. Default 200 (see tubedem_contact_params) */
  double rate;           /* plunger speed, m/s, > 0. Default 1e-3 (the paper's 1 mm/s) */
  double max_travel;     /* plunger travel at which loading stops, m, > 0. Default 0.01 */
  double unload_travel;  /* travel to return to after max_travel, m; < 0: no unloading.
                            Default -1 */
  double sample_travel;  /* travel between recorded samples, m, > 0. Default 2e-5 */
  double dt;             /* s; 0: dt_fraction of the critical time step. Default 0 */
  double dt_fraction;    /* 0 < f <= 0.9. Default 0.5 */
  /* Called every sample with the fraction done (0..1); non-zero return stops
   * the run (TUBEDEM_E_CALLBACK, samples so far kept). May be NULL. */
  int (*progress)(double fraction, void *user_data);
  void *progress_user_data;
  /* Contact models of the two supports and of the plunger (a user law, or a
   * built-in one with other parameters; see contact_model.h). NULL: the
   * built-in linear law from contact_stiffness, friction_* and gamma_t.
   * Referenced, not copied: they must outlive the call. Default NULL. */
  const tubedem_contact_model *support_contact;
  const tubedem_contact_model *plunger_contact;
  /* 1: unloading ends once the plunger has lost the tube for good: after
   * 0.1 mm of upward travel without force (a shorter loss of contact, a
   * bounce, does not end it), before unload_travel is reached; the rest of
   * the curve would be zeros. 0: unload to unload_travel. Default 0. */
  int unload_stop_at_zero;
  /* Travel, m, >= 0, over which the upward speed rises from 0 to rate after
   * the turn at max_travel. With tube.inertia_scale >> 1 an instant reversal
   * leaves the heavy tube behind for a while (a brief loss of contact that a
   * real tube does not show); a ramp of some tenths of a millimetre lets it
   * follow. 0: instant reversal. Default 0. */
  double unload_ramp;
  /* Called after each recorded sample with the scene's world (read it: the
   * tube is its only tube, the elements are the two supports then the
   * plunger; write VTK frames with tubedem/vtk.h, say) and the sample just
   * recorded. The world must not be changed. Non-zero return stops the run
   * (TUBEDEM_E_CALLBACK). May be NULL. Default NULL. */
  int (*frame)(const tubedem_world *world, const tubedem_bend_sample *sample, void *user_data);
  void *frame_user_data;
  /* The plunger's distance from mid-span along the tube, m; |value| <
   * span / 2. Default 0. A perfectly centred plunger on a tube with an odd
   * number of segments loads two joints alike: they would buckle together,
   * where a real tube (and the paper's 1 mm/s simulation, through
   * round-off) buckles at one of them while the other unloads. With an
   * inertia-scaled tube (the accelerated mode) that choice grows too slowly
   * from round-off; an offset of a few 1e-4 of the span makes it at once.
   * tubedem_bend_def_from_measurement() sets 3e-4 of the span in the
   * accelerated mode. */
  double plunger_offset;
  /* Quasi-static servo, >= 0; 0: off (the plunger keeps its prescribed
   * speed). When on, the plunger stops whenever the tube moves in a way its
   * pace does not explain -- the kinetic energy of the tube over that of
   * the whole tube moving at the plunger's speed (1/2 M rate^2, M as
   * integrated), or the fastest joint's bending rate over 3 rate / span --
   * by more than `servo`, and starts again along the starting half cosine
   * once both have fallen below servo / 20 (or after five starting ramps: a
   * tube sliding off its supports never comes to rest, and is then not held
   * again before it has been at rest once). A tube that snaps
   * through (a buckle, a fracture) then does so at constant travel, as it
   * does at the paper's 1 mm/s, where the snap is fast next to the
   * plunger; an inertia-scaled tube would otherwise go on being pressed
   * while it falls, and ring after it. Samples are taken by travel, so
   * none falls in a stop. tubedem_bend_def_from_measurement() sets 2 in the
   * accelerated mode. Default 0. */
  double servo;
} tubedem_bend_def;

TUBEDEM_API tubedem_status tubedem_bend_def_init(tubedem_bend_def *def, size_t struct_size);

/*
 * Put def (span, tube and travel already set) in the accelerated
 * quasi-static mode that calibration uses: tube.inertia_scale 1000 (less
 * for a tube whose first bending period, scaled, would pass 0.34 s: a
 * simply supported beam's, 2 pi sqrt(s M / (48 E I / span^3)); Table 2's
 * tubes have at most 0.339 s) and rate 10 mm/s (the
 * 1 mm/s curve within 0.1% of its peak), the plunger
 * offset by 3e-4 of the span and the servo at 2 (the buckle localises and
 * snaps at constant travel, as at 1 mm/s), 0.9 of the critical time step,
 * and a reversal ramped over 0.3 mm when the test unloads. A test at the
 * paper's 1 mm/s is reproduced within 1% of its peak before it and within
 * a few per cent of it after the drop (tests/test_accelerated_mode.c).
 * TUBEDEM_E_INVALID for a NULL or uninitialised def.
 */
TUBEDEM_API tubedem_status tubedem_bend_def_accelerate(tubedem_bend_def *def);

/* The ten configurations of Tables 1 and 2 (index 0..9: copper L=200 D/t
 * 12.9, 13.4, 17.4; copper L=300 the same; PVC L=200 D/t 10.7, 12.3; PVC
 * L=300 the same): span, tube geometry and material, and the fitted
 * bending parameters (theta in radians, b in rad/rad, b2 in rad). */
TUBEDEM_API tubedem_status tubedem_bend_def_table2(tubedem_bend_def *def, int index);
/* "Cu200-12.9" etc., or NULL for an index out of range. */
TUBEDEM_API const char *tubedem_bend_table2_label(int index);
enum { TUBEDEM_BEND_TABLE2_COUNT = 10 };

struct tubedem_bend_sample {
  double time;       /* s since first touch */
  double travel;     /* plunger travel, m, positive down */
  double force;      /* plunger force, N, positive pressing on the tube */
  double deflection; /* mid-span drop of the tube's centreline, m */
  double kinetic;    /* kinetic energy of the tube, J */
  double work;       /* plunger work so far, J */
};

typedef struct tubedem_bend_result {
  size_t struct_size;
  double peak_force;        /* N: the largest force of loading before the force first falls
                               below half of it (the collapse), checked at every step */
  double peak_travel;       /* plunger travel at the peak, m */
  double max_kinetic_ratio; /* max of kinetic / plunger work over samples with work > 1% of the
                               final work */
  double dt;                /* time step used, s */
  uint64_t steps;
  int n_joints;
  double delta[TUBEDEM_BEND_MAX_JOINTS]; /* final flattening per joint, m */
  double alpha_max[TUBEDEM_BEND_MAX_JOINTS]; /* largest bending angle per joint, rad */
  double support_reaction;  /* sum of the supports' vertical force at the peak, N */
} tubedem_bend_result;

/*
 * Run the test. samples (capacity cap, may be NULL with cap 0) receives the
 * curve; *count how many were written (it stops filling at cap, the run goes
 * on). result may be NULL. On a bad def nothing runs and err names the
 * field. A failing step (TUBEDEM_E_UNSTABLE, TUBEDEM_E_NUMERIC) ends the run
 * with that status; what was recorded stays.
 */
TUBEDEM_API tubedem_status tubedem_bend_run(const tubedem_bend_def *def,
                                            tubedem_bend_sample *samples, size_t cap,
                                            size_t *count, tubedem_bend_result *result,
                                            tubedem_error *err);

/* The most samples tubedem_bend_run() records for def: the capacity that
 * holds the whole curve, counted by the library (floor(path /
 * sample_travel) + 2) so that a program need not convert a double to a
 * count itself. The def is checked as the run checks it (a travel or
 * sample_travel giving more than TUBEDEM_BEND_MAX_SAMPLES is refused,
 * naming sample_travel). */
TUBEDEM_API tubedem_status tubedem_bend_sample_count(const tubedem_bend_def *def, size_t *count,
                                                     tubedem_error *err);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_BEND_H */
