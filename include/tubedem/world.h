/*
 * tubedem/world.h - the world: tubes, machine elements, contacts, stepping.
 *
 * A world owns tubes (chains of rigid capsule segments joined by joint laws)
 * and machine elements (planes, cylinders, boxes; static or moved at a
 * prescribed velocity). tubedem_world_step() advances it with a
 * velocity-Verlet scheme whose rotation part integrates each axisymmetric
 * segment's free motion exactly (see "Integrator" below). The step is built
 * from the public kernels of joint_law.h, contact_model.h and host.h: a host
 * that calls them in the same order reproduces it to the last bit.
 *
 * Integrator (symplectic splitting, as for rigid bodies in Dullweber,
 * Leimkuhler and McLachlan 1997): half kick of momenta and world angular
 * momenta with the stored forces; drift: positions along velocities, and
 * orientations by the exact free rotation of a symmetric top
 * R <- exp(dt [L]x / I1) R exp(dt L3 (1/I3 - 1/I1) [e_z]x); forces at the
 * new positions (velocity-dependent forces see the half-step velocities);
 * half kick. Energy errors stay bounded for undamped springs instead of
 * drifting; orientations stay unit quaternions.
 *
 * Ownership: the world copies every def it is given. Joint laws and contact
 * models are referenced, not copied: they must outlive the world.
 *
 * Thread rules: a world is not thread-safe; use it from one thread at a
 * time. Distinct worlds may be stepped concurrently. Callbacks run on the
 * thread that called tubedem_world_step(), with the world locked: they may
 * read anything, and every function that would change the world returns
 * TUBEDEM_E_LOCKED.
 *
 * Errors: functions return a status; the world's last message is kept for
 * tubedem_world_last_error() and also passed to the log callback, if any.
 * A call that fails changes nothing. A step that fails (time step above the
 * stable limit, a non-finite force, a callback's stop) leaves the world
 * exactly as it was before that step.
 */
#ifndef TUBEDEM_WORLD_H
#define TUBEDEM_WORLD_H

#include "tubedem/base.h"
#include "tubedem/contact_model.h"
#include "tubedem/joint_law.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tubedem_world tubedem_world; /* opaque */

/* Handles of objects inside a world: an index and a generation, so that a
 * handle to a removed object is detected (TUBEDEM_E_STALE), never followed.
 * The zero handle is never valid. */
typedef struct tubedem_tube_id {
  uint32_t index;
  uint32_t generation;
} tubedem_tube_id;

typedef struct tubedem_element_id {
  uint32_t index;
  uint32_t generation;
} tubedem_element_id;

typedef enum tubedem_log_level {
  TUBEDEM_LOG_ERROR = 0,
  TUBEDEM_LOG_WARNING = 1,
  TUBEDEM_LOG_INFO = 2
} tubedem_log_level;

typedef void (*tubedem_log_fn)(tubedem_log_level level, const char *message, void *user_data);

/* What a step does when the time step exceeds the estimated stable limit. */
typedef enum tubedem_stability_policy {
  TUBEDEM_STABILITY_REFUSE = 0, /* return TUBEDEM_E_UNSTABLE, change nothing (default) */
  TUBEDEM_STABILITY_WARN = 1,   /* log a warning once per time-step value, and step */
  TUBEDEM_STABILITY_IGNORE = 2  /* step; non-finite results are still refused */
} tubedem_stability_policy;

typedef struct tubedem_world_def {
  size_t struct_size;  /* sizeof(tubedem_world_def), set by _init */
  double gravity[3];   /* m/s^2. Default (0, 0, -9.81) */
  double dt;           /* time step, s, > 0. Default 1e-6 (the paper's) */
  int stability;       /* tubedem_stability_policy. Default REFUSE */
  double stability_margin; /* the step is judged against margin * critical dt, 0 < margin <= 1.
                              Default 0.9 */
  const tubedem_contact_model *tube_contact; /* tube-tube contacts; NULL: none. Default NULL */
  int self_contact;    /* 1: a tube's segments that are not neighbours touch. Default 1 */
  double contact_margin; /* m, >= 0: broad-phase slack. Default 0 */
  tubedem_log_fn log;  /* may be NULL */
  void *log_user_data;
  tubedem_allocator allocator; /* alloc NULL: the C library */
  int threads;         /* worker threads for the step, 0 to TUBEDEM_MAX_THREADS; 0: as OpenMP
                          decides (OMP_NUM_THREADS, else the cores). Results do not depend on
                          it (see tubedem_world_set_threads). Without OpenMP the step runs on
                          the calling thread whatever this says. Default 1 */
  double contact_skin; /* m, >= 0: the tube-tube pair list (Verlet list) keeps every pair
                          within contact_margin + skin when built, and is rebuilt once some
                          segment's axis has moved by 0.45 skin; 0: half the smallest
                          tube radius. Only speed depends on it, never results. Default 0 */
} tubedem_world_def;

/* The most worker threads a world accepts. */
#define TUBEDEM_MAX_THREADS 256

/* The largest speed (m/s), spin (rad/s) and coordinate (m) a segment may
 * have. Far beyond any machine that handles tubes, near enough that a
 * body's energy and the world's sums stay finite. A setter given more, or
 * a state blob holding more, is refused (TUBEDEM_E_INVALID, TUBEDEM_E_PARSE);
 * a step that would leave more (an unstable time step, absurd forces) fails
 * with TUBEDEM_E_NUMERIC and leaves the world unchanged: a step that
 * returns TUBEDEM_OK leaves every state finite and within these. */
#define TUBEDEM_MAX_SPEED 1e4
#define TUBEDEM_MAX_SPIN 1e7
#define TUBEDEM_MAX_COORD 1e6

TUBEDEM_API tubedem_status tubedem_world_def_init(tubedem_world_def *def, size_t struct_size);

/* Create an empty world. On failure *out is untouched and err says why. */
TUBEDEM_API tubedem_status tubedem_world_create(const tubedem_world_def *def, tubedem_world **out,
                                                tubedem_error *err);
/* NULL is a no-op. Not from a callback. */
TUBEDEM_API void tubedem_world_destroy(tubedem_world *world);

/* The message of the last failed call on this world ("" if none). Valid until
 * the next call on the world. */
TUBEDEM_API const char *tubedem_world_last_error(const tubedem_world *world);

/* ------------------------------------------------------------------------ */
/* Tubes                                                                    */
/* ------------------------------------------------------------------------ */

enum {
  /* kb = 2 E I / (N r^2 S), so that a joint is as stiff as a segment of the
   * material (model.md Sec. 5). Built-in laws only. */
  TUBEDEM_TUBE_KB_FROM_EI = 1u << 0,
  /* cb from damping_ratio (critical damping of the joint's bending mode).
   * Built-in laws only; otherwise the law's own cb is used. */
  TUBEDEM_TUBE_CB_FROM_RATIO = 1u << 1
};

typedef struct tubedem_tube_def {
  size_t struct_size;      /* sizeof(tubedem_tube_def), set by _init */
  double outer_diameter;   /* D, m, > 0. Default 0.00824 (copper, Table 1) */
  double wall;             /* t, m, 0 < t <= D/2 (D/2: a solid rod). Default 0.00064 */
  double length;           /* L, m, > 0. Default 0.2 */
  int n_segments;          /* >= 1. Default 7 (the paper's) */
  int n_springs;           /* N per joint, as the law accepts. Default 20 */
  double youngs_modulus;   /* E, Pa, > 0. Default 120e9 (copper) */
  double poisson;          /* nu, -1 < nu < 0.5. Default 0.34 */
  double density;          /* kg/m^3, used when mass_per_length is 0. Default 8960 */
  double mass_per_length;  /* kg/m, >= 0; 0: density times the wall's area. Default 0 */
  double inertia_scale;    /* >= 1: segments' mass and inertia multiplied for the
                              integrator (not for gravity), to allow a larger stable step
                              in quasi-static runs. Default 1 */
  const tubedem_joint_law *law; /* the joints' bending law. Required */
  unsigned flags;          /* TUBEDEM_TUBE_* above. Default 0 */
  double damping_ratio;    /* of critical, >= 0, for c_trans, c_twist, c_radial (and cb with
                              TUBEDEM_TUBE_CB_FROM_RATIO). Default 0 */
  double k_trans;          /* joint axial (and shear) stiffness, N/m; 0: Eq. 15 with L = S,
                              E A / S. Default 0 */
  double k_twist;          /* joint torsion, N m/rad; 0: G J / S with G = E / (2 (1 + nu)).
                              Default 0 */
  double k_radial;         /* denting stiffness per segment, N/m; 0: Eq. 17 with L = S.
                              INFINITY: rigid. Default 0 */
  double origin[3];        /* centre of the first end, m. Default (0, 0, 0) */
  double axis[3];          /* direction from first to last end (normalised). Default (1, 0, 0) */
  double roll;             /* rotation of the segments' body x about the axis, rad. Default 0 */
  double velocity[3];      /* initial velocity of every segment, m/s. Default 0 */
} tubedem_tube_def;

TUBEDEM_API tubedem_status tubedem_tube_def_init(tubedem_tube_def *def, size_t struct_size);

/* Add a straight tube. Checks the def and the law against the joint
 * (tubedem_joint_law_check_def). On failure nothing is added. */
TUBEDEM_API tubedem_status tubedem_world_add_tube(tubedem_world *world, const tubedem_tube_def *def,
                                                  tubedem_tube_id *id);
TUBEDEM_API tubedem_status tubedem_world_remove_tube(tubedem_world *world, tubedem_tube_id id);

/* The live tubes, in slot order: *count receives how many; ids (if not
 * NULL) the first n of them. */
TUBEDEM_API tubedem_status tubedem_world_get_tubes(const tubedem_world *world, tubedem_tube_id *ids,
                                                   size_t n, size_t *count);

/* The state of one rigid body: a segment or an element. */
typedef struct tubedem_body_state {
  double pos[3];   /* centre of mass, m */
  double rot[4];   /* unit quaternion (w, x, y, z), body to world; body z is the axis */
  double vel[3];   /* m/s */
  double omega[3]; /* rad/s, world frame */
} tubedem_body_state;

/* Derived properties of a tube (what the world computed from its def). */
typedef struct tubedem_tube_info {
  size_t struct_size;       /* set by the callee */
  int n_segments;
  int n_joints;             /* n_segments - 1 */
  double segment_length;    /* S, m */
  double segment_mass;      /* kg, as integrated (times inertia_scale) */
  double gravity_mass;      /* kg, as weighed */
  double inertia_axial;     /* kg m^2, about the axis, as integrated */
  double inertia_transverse;/* kg m^2, about a diameter through the centre, as integrated */
  double outer_radius;      /* m */
  double k_radial;          /* N/m per segment */
  double c_radial;          /* N s/m per segment */
  double kb;                /* N/m: the bending springs' stiffness in use (built-in laws),
                               else NaN */
  double cb;                /* N s/m, likewise */
  tubedem_joint_def joint;  /* the joints' def (geometry, axial and twist spring-dampers) */
  const tubedem_joint_law *law; /* the law the joints run (the tube's own copy when kb or cb
                                   were derived); owned by the world */
} tubedem_tube_info;

TUBEDEM_API tubedem_status tubedem_tube_get_info(const tubedem_world *world, tubedem_tube_id id,
                                                 tubedem_tube_info *info);

/* Copy the tube's n_segments segment states out, or in (set: velocities and
 * poses as given, e.g. to start from a bent shape; orientations are
 * normalised). n must equal the segment count. */
TUBEDEM_API tubedem_status tubedem_tube_get_segments(const tubedem_world *world, tubedem_tube_id id,
                                                     tubedem_body_state *states, size_t n);
TUBEDEM_API tubedem_status tubedem_tube_set_segments(tubedem_world *world, tubedem_tube_id id,
                                                     const tubedem_body_state *states, size_t n);

/* The joints' outputs of the last force evaluation (angle, theta, d_max, xi,
 * delta, moment, energy, forces), n = n_joints. */
TUBEDEM_API tubedem_status tubedem_tube_get_joints(const tubedem_world *world, tubedem_tube_id id,
                                                   tubedem_joint_output *joints, size_t n);

/* The joints' law states (n_joints * state_size bytes). */
TUBEDEM_API tubedem_status tubedem_tube_get_joint_states(const tubedem_world *world,
                                                         tubedem_tube_id id, void *states,
                                                         size_t size);

/* ------------------------------------------------------------------------ */
/* Machine elements                                                          */
/* ------------------------------------------------------------------------ */

typedef enum tubedem_element_kind {
  TUBEDEM_ELEMENT_PLANE = 0,    /* through position, normal = body z; solid below */
  TUBEDEM_ELEMENT_CYLINDER = 1, /* axis = body z, radius, half_length; ends rounded (a capsule) */
  TUBEDEM_ELEMENT_BOX = 2       /* half_extents along body x, y, z; solid */
} tubedem_element_kind;

typedef struct tubedem_element_def {
  size_t struct_size; /* sizeof(tubedem_element_def), set by _init */
  int kind;           /* tubedem_element_kind. Default PLANE */
  double position[3]; /* m. Default 0 */
  double rotation[4]; /* unit quaternion. Default identity */
  double radius;      /* cylinder, m. Default 0.01 */
  double half_length; /* cylinder, m. Default 0.05 */
  double half_extents[3]; /* box, m. Default 0.05 each */
  double velocity[3]; /* prescribed, m/s. Default 0 */
  double omega[3];    /* prescribed, rad/s, world frame. Default 0 */
  const tubedem_contact_model *contact; /* required */
} tubedem_element_def;

TUBEDEM_API tubedem_status tubedem_element_def_init(tubedem_element_def *def, size_t struct_size);
TUBEDEM_API tubedem_status tubedem_world_add_element(tubedem_world *world,
                                                     const tubedem_element_def *def,
                                                     tubedem_element_id *id);
TUBEDEM_API tubedem_status tubedem_world_remove_element(tubedem_world *world, tubedem_element_id id);
/* Prescribe an element's velocity and angular velocity (NULL: zero). It acts
 * from the next step on; the forces of the last step are kept for that step's
 * first half kick (a velocity-dependent contact force sees the new velocity at
 * the step's force evaluation). */
TUBEDEM_API tubedem_status tubedem_element_set_velocity(tubedem_world *world, tubedem_element_id id,
                                                        const double velocity[3],
                                                        const double omega[3]);
/* Move an element to a pose (position, m; unit quaternion rot, normalised;
 * NULL keeps either), e.g. to place a plate where a scene needs it. The
 * stored forces are recomputed before the next step. */
TUBEDEM_API tubedem_status tubedem_element_set_pose(tubedem_world *world, tubedem_element_id id,
                                                    const double position[3], const double rot[4]);
/* Pose and prescribed velocity (pos = position, rot, vel, omega). */
TUBEDEM_API tubedem_status tubedem_element_get_state(const tubedem_world *world,
                                                     tubedem_element_id id,
                                                     tubedem_body_state *state);
/* Force and torque (about the element's position) that the tubes exerted on
 * the element in the last step, N and N m, world frame. */
TUBEDEM_API tubedem_status tubedem_element_get_force(const tubedem_world *world,
                                                     tubedem_element_id id, double force[3],
                                                     double torque[3]);

/* ------------------------------------------------------------------------ */
/* Stepping                                                                  */
/* ------------------------------------------------------------------------ */

/* Return 0 to go on, non-zero to stop stepping (the step then fails with
 * TUBEDEM_E_CALLBACK: a pre-step stop leaves the world as it was; a post-step
 * stop keeps the completed step). */
typedef int (*tubedem_step_fn)(tubedem_world *world, double time, void *user_data);

typedef struct tubedem_step_callbacks {
  size_t struct_size;     /* sizeof(tubedem_step_callbacks) */
  tubedem_step_fn pre;    /* before each step; may be NULL */
  tubedem_step_fn post;   /* after each completed step; may be NULL */
  void *user_data;
} tubedem_step_callbacks;

/* Install (copy) callbacks; NULL removes them. */
TUBEDEM_API tubedem_status tubedem_world_set_callbacks(tubedem_world *world,
                                                       const tubedem_step_callbacks *callbacks);


/* Advance n_steps steps of the world's dt. Stops at the first failing step,
 * which leaves the world as it was before that step; the steps before it
 * stay done (read tubedem_world_get_step_count()). */
TUBEDEM_API tubedem_status tubedem_world_step(tubedem_world *world, uint64_t n_steps);

TUBEDEM_API tubedem_status tubedem_world_set_dt(tubedem_world *world, double dt);

/* Change the worker thread count (as world def `threads`); results do not
 * change. tubedem_world_get_threads() is the count in use (1 without OpenMP).
 *
 * Threads (world def `threads` > 1, with OpenMP): every body's forces are
 * summed in host.h's order whatever the thread count, so results are
 * bit-identical for any count (docs/bulk.md says how the step shares its
 * work). Callbacks still run on the calling thread. The allocator may be
 * called from the worker threads, one call at a time (they are serialised). */
TUBEDEM_API tubedem_status tubedem_world_set_threads(tubedem_world *world, int threads);
TUBEDEM_API int tubedem_world_get_threads(const tubedem_world *world);
TUBEDEM_API double tubedem_world_get_dt(const tubedem_world *world);
TUBEDEM_API double tubedem_world_get_time(const tubedem_world *world);
TUBEDEM_API uint64_t tubedem_world_get_step_count(const tubedem_world *world);

/*
 * An estimate of the largest stable time step of what is in the world: the
 * central-difference limit 2 / omega_max (sqrt(1 + z^2) - z) for every
 * joint's and contact's stiffest mode (omega from Gershgorin bounds of the
 * segment's stiffness over its mass and inertia, z its damping ratio).
 * Contacts are judged at an overlap of 1% of the tube radius. Returns
 * TUBEDEM_E_UNSUPPORTED if a law offers no stiffness bound. An empty world
 * gives INFINITY.
 */
TUBEDEM_API tubedem_status tubedem_world_get_critical_dt(const tubedem_world *world, double *dt);

/* Energies, J: kinetic (as integrated), elastic (joints and contacts, as the
 * laws report), gravitational potential (relative to z = 0). */
typedef struct tubedem_world_energy {
  double kinetic;
  double elastic;
  double gravity;
} tubedem_world_energy;
TUBEDEM_API tubedem_status tubedem_world_get_energy(const tubedem_world *world,
                                                    tubedem_world_energy *energy);

/* What a body of a contact is. */
typedef enum tubedem_body_kind {
  TUBEDEM_BODY_SEGMENT = 0, /* a tube's segment */
  TUBEDEM_BODY_ELEMENT = 1  /* a machine element */
} tubedem_body_kind;

/* A body of a contact: its kind and index. A segment's index is world-wide
 * (tube after tube in tubedem_world_get_tubes order, each tube's segments
 * in order); an element's is its slot, tubedem_element_id.index. */
typedef struct tubedem_body_ref {
  int32_t kind;   /* tubedem_body_kind */
  uint32_t index;
} tubedem_body_ref;

/* Contacts of the last step, for output and inspection. Tube-tube
 * contacts come with a.index < b.index. */
typedef struct tubedem_contact_record {
  tubedem_body_ref a; /* a segment or an element */
  tubedem_body_ref b; /* a segment */
  double point[3];
  double normal[3];
  double force[3];    /* on B */
  double overlap;
} tubedem_contact_record;
TUBEDEM_API size_t tubedem_world_get_contact_count(const tubedem_world *world);
TUBEDEM_API tubedem_status tubedem_world_get_contacts(const tubedem_world *world,
                                                      tubedem_contact_record *out, size_t n);

/* The largest z of any tube's surface, m: over the segments, the centre's
 * z plus the vertical reach of the half axis plus the radius (the height of
 * a pile, for z up). Elements do not count. -INFINITY for a world without
 * tubes, NaN for NULL. */
TUBEDEM_API double tubedem_world_get_max_z(const tubedem_world *world);

/* The fastest segment: max of |v| + |omega_perp| S/2 + |omega_axial| r (a
 * bound of the speed of its material points), m/s; 0 without tubes, NaN for
 * NULL. */
TUBEDEM_API double tubedem_world_get_max_speed(const tubedem_world *world);

/* Counters for benchmarks and tuning. */
typedef struct tubedem_world_stats {
  size_t struct_size;   /* set by the callee */
  int threads;          /* in use */
  size_t segments, joints;
  size_t pairs;         /* tube-tube pairs in the current Verlet list */
  size_t contacts;      /* contacts of the last step */
  uint64_t pair_builds; /* Verlet list builds so far */
  double skin;          /* m, of the last build */
  size_t bytes;         /* memory the world holds (its arrays' capacities), bytes */
} tubedem_world_stats;
TUBEDEM_API tubedem_status tubedem_world_get_stats(const tubedem_world *world,
                                                   tubedem_world_stats *stats);

/*
 * The world's dynamic state as a self-describing blob (native byte order):
 * time, step count, dt, every segment's state and stored force (the forces
 * the next step's first half kick uses), the joints' last outputs and law
 * states (plastic memory included), the elements' poses, prescribed
 * velocities and last forces, the contacts of the last step, and whether
 * the stored forces are stale. What the defs determine (tubes, laws,
 * elements' shapes, contact models, callbacks) is not in it: restore into a
 * world built by the same calls (same defs, same order). Contacts carry no
 * history (Werner-Haff friction), so nothing else defines the next step,
 * and a restored world steps bit-identically to the one that was saved.
 * checkpoint.h puts this blob in a versioned, checksummed file.
 *
 * tubedem_world_get_state_size: bytes the blob takes now.
 * tubedem_world_save_state: write it into buf (size >= that), *written
 *   (may be NULL) its length. TUBEDEM_E_INVALID if buf is too small.
 * tubedem_world_load_state: check everything (sizes, tube and element
 *   tables, a fingerprint of the masses, radii, springs and shapes, finite
 *   bodies) and only then replace the state; on any failure the world is
 *   unchanged and err / tubedem_world_last_error() say what differed
 *   (TUBEDEM_E_PARSE), or TUBEDEM_E_LOCKED from a callback.
 */
TUBEDEM_API tubedem_status tubedem_world_get_state_size(const tubedem_world *world, size_t *size);
TUBEDEM_API tubedem_status tubedem_world_save_state(const tubedem_world *world, void *buf,
                                                    size_t size, size_t *written);
TUBEDEM_API tubedem_status tubedem_world_load_state(tubedem_world *world, const void *buf,
                                                    size_t size, tubedem_error *err);


#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_WORLD_H */
