/*
 * tubedem/joint_law.h - the bending joint between two tube segments, and the
 * pluggable joint laws (the plug-in ABI).
 *
 * A tube is a chain of rigid hollow cylinders (segments). Two adjacent
 * segments A and B meet at a joint carrying two virtual disks: the end face
 * of A and the start face of B (Leblicq et al. 2015, Sec. 2, Fig. 1). This
 * header offers:
 *
 *   - the joint kernel tubedem_joint_evaluate(): from the two disks' poses and
 *     velocities, the forces and torques on both disks, the updated law state
 *     and the observables (bending angle, d_max, xi, delta, moment, energy).
 *     The world's own step loop and host-driven stepping both call exactly
 *     this function; there is no second copy of the joint physics;
 *   - joint law types: const vtables (tubedem_joint_law_type) in the manner
 *     of GSL's algorithm types, public and versioned, so that a user writes a
 *     law against this header alone;
 *   - joint law objects (tubedem_joint_law, opaque): a type bound to a
 *     validated copy of its parameters;
 *   - the built-in laws: linear (Lenaerts), ovalisation (Eq. 6), buckling
 *     (Eqs. 10-14) and the paper's combination (ovalisation, then buckling).
 *
 * Conventions (docs/model.md gives the reasons):
 *   - Quaternions are (w, x, y, z), unit, rotating body to world. A
 *     segment's body z axis is the tube axis, pointing from disk A to disk B
 *     of the joints along the tube (from segment i to segment i+1).
 *   - The relative rotation of a joint is phi = log(conj(q_a) * q_b), a
 *     rotation vector in A's body frame (identical in B's body frame). Its x,y
 *     part is the bending vector beta; its z part is the twist.
 *   - alpha = |beta| is the relative bending angle between the segments, and
 *     theta = alpha / 2 is the paper's angle of Eq. 2 (each segment deviates
 *     by theta from the chord), so that d_max = D sin(theta) exactly.
 *     theta_b and theta_b2 are thresholds on this theta.
 *   - The N bending springs sit on both disks at radius r and body angles
 *     2 pi i / N, i = 0..N-1, measured from body x towards body y.
 *
 * Thread rules: a tubedem_joint_law is immutable after creation; any number
 * of threads may evaluate joints through one law object concurrently, each
 * with its own state and output buffers. Law kernels must be reentrant.
 */
#ifndef TUBEDEM_JOINT_LAW_H
#define TUBEDEM_JOINT_LAW_H

#include "tubedem/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* The joint: geometry, common springs, input, kinematics, output            */
/* ------------------------------------------------------------------------ */

/*
 * What a joint is made of, besides its bending law. Filled with defaults by
 * tubedem_joint_def_init(); fields are only ever appended.
 *
 * The translational spring-damper ties the two disk centres together
 * isotropically (a penalty spherical joint with axial compliance): it acts
 * at the joint's midpoint, so it conserves momentum and angular momentum
 * exactly and its damper only dissipates. The twist spring-damper resists
 * rotation about the tube axis, which the paper's springs do not (see
 * docs/model.md, "torsion"). Set any of them to 0 to switch it off.
 */
typedef struct tubedem_joint_def {
  size_t struct_size;    /* sizeof(tubedem_joint_def), set by _init */
  double outer_radius;   /* r = D/2, m, > 0; the springs sit at this radius. Default 0.005 */
  double wall;           /* t, m, 0 < t <= r (r: a solid rod). Default 0.0005 */
  double segment_length; /* S, m, > 0 (Eqs. 5-6). Default 0.03 */
  int n_springs;         /* N, springs per joint; the law says which N it accepts. Default 20 */
  double k_trans;        /* N/m, >= 0: disk-centre spring. Default 0 */
  double c_trans;        /* N s/m, >= 0: disk-centre damper. Default 0 */
  double k_twist;        /* N m/rad, >= 0: torsion spring. Default 0 */
  double c_twist;        /* N m s/rad, >= 0: torsion damper. Default 0 */
} tubedem_joint_def;

/* Fill *def with the defaults above. struct_size is the caller's
 * sizeof(*def): a caller compiled against an older, shorter struct gets only
 * the fields it knows. Returns TUBEDEM_E_INVALID for NULL or a size smaller
 * than the first release's struct. */
TUBEDEM_API tubedem_status tubedem_joint_def_init(tubedem_joint_def *def, size_t struct_size);

/* Validate a def on its own (not against a law): finite, positive radius and
 * segment length, 0 < wall <= radius, N >= 1, non-negative springs. */
TUBEDEM_API tubedem_status tubedem_joint_def_check(const tubedem_joint_def *def,
                                                   tubedem_error *err);

/*
 * The state of a joint's two disks, in the world frame. The velocities are
 * those of the material points at the disk centres; omega is each segment's
 * angular velocity. Owned by the caller (the world, or a host simulator).
 */
typedef struct tubedem_joint_input {
  double pos_a[3];   /* centre of disk A, m */
  double rot_a[4];   /* orientation of segment A, unit quaternion (w, x, y, z) */
  double vel_a[3];   /* m/s */
  double omega_a[3]; /* rad/s */
  double pos_b[3];
  double rot_b[4];
  double vel_b[3];
  double omega_b[3];
} tubedem_joint_input;

/*
 * Derived kinematics that the kernel computes once per joint and hands to the
 * law. A law may use the raw input as well (kin->input).
 */
typedef struct tubedem_joint_kinematics {
  const tubedem_joint_input *input;
  double rotvec[3];      /* phi, A's body frame, rad; |phi| <= pi */
  double rotvec_rate[3]; /* d(phi)/dt, A's body frame, rad/s */
  double bend[2];        /* beta = (phi_x, phi_y), rad */
  double bend_rate[2];   /* d(beta)/dt, rad/s */
  double alpha;          /* |beta|, relative bending angle, rad */
  double compress_dir[2];/* unit in-plane direction (body frame) of the most compressed
                            fibre: beta/alpha x z; (1, 0) when alpha == 0 */
  double torque_map[9];  /* row-major 3x3: world torque on B = -torque_map * m for a
                            generalised moment m = dE/dphi (A frame); that is
                            R_a * J_l(phi)^-T. Torque on A is the opposite. */
} tubedem_joint_kinematics;

/*
 * What a joint kernel reports. Forces and torques are in the world frame;
 * torques are about the respective disk centres. For an evaluation of a
 * well-formed joint, force_a = -force_b and the torques balance about any
 * point (Newton's third law, to round-off).
 */
typedef struct tubedem_joint_output {
  double force_a[3];
  double torque_a[3];
  double force_b[3];
  double torque_b[3];
  double moment[3];   /* generalised moment dE/dphi + damping, A's body frame, N m:
                         bending (x, y) and twist (z) */
  double bend_moment; /* |moment_xy|, N m */
  double alpha;       /* relative bending angle, rad */
  double theta;       /* Eq. 2 angle, alpha / 2, rad */
  double d_max;       /* Eq. 2: D sin(theta), m (continuous bending direction) */
  double xi;          /* Eq. 6 dimensionless ovalisation, 0 when the law has none */
  double delta;       /* flattening by buckling (Eqs. 10-11), m, after this evaluation */
  double energy;      /* stored elastic energy of the joint, J (see each law) */
} tubedem_joint_output;

/* Compute the kinematics of one joint. Exposed for law writers and hosts;
 * tubedem_joint_evaluate() calls it for you. */
TUBEDEM_API void tubedem_joint_kinematics_compute(const tubedem_joint_input *input,
                                                  tubedem_joint_kinematics *kin);

/* Add to out the torques on both disks of a generalised moment m (A's body
 * frame, m = dE/dphi plus damping; the torques oppose it), and add m to
 * out->moment. This is how a law turns its moment into torques. */
TUBEDEM_API void tubedem_joint_apply_moment(const tubedem_joint_kinematics *kin,
                                            const double m[3], tubedem_joint_output *out);

/* ------------------------------------------------------------------------ */
/* Joint law types (the plug-in vtable)                                      */
/* ------------------------------------------------------------------------ */

/* Bumped when the layout or meaning of tubedem_joint_law_type changes. */
#define TUBEDEM_JOINT_LAW_ABI 1u

/*
 * A joint law type. Define one as a static const object and pass it to
 * tubedem_joint_law_create(); it must outlive every law made from it.
 *
 * params: the law's parameter block, params_size bytes, which the library
 * copies at creation. state: state_size bytes per joint, owned by the
 * caller of the kernel (the world or a host), initialised by init_state,
 * updated only through evaluate. state_size may be 0.
 */
typedef struct tubedem_joint_law_type {
  size_t struct_size;   /* sizeof(tubedem_joint_law_type) */
  uint32_t abi_version; /* TUBEDEM_JOINT_LAW_ABI */
  const char *name;     /* short identifier, "buckling" */
  size_t params_size;
  size_t state_size;

  /* Validate params alone (def == NULL), or params against a joint (def
   * given: say which n_springs you accept, for instance). Report through
   * tubedem_error_set(). Required. */
  tubedem_status (*check)(const void *params, const tubedem_joint_def *def, tubedem_error *err);

  /* Write the state of an undeformed joint. May be NULL when state_size is 0. */
  void (*init_state)(const void *params, const tubedem_joint_def *def, void *state);

  /*
   * The kernel. For each of count joints (arrays indexed alike; states with
   * a stride of state_size bytes) read kin[i] and state_in[i], write
   * state_out[i] (which may be the same memory as state_in[i]) and add the
   * law's forces and torques and its observables to out[i], which the caller
   * has zeroed. Must be pure: no globals, no allocation, no I/O. Required.
   */
  void (*evaluate)(const void *params, const tubedem_joint_def *def, size_t count,
                   const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                   tubedem_joint_output *out);

  /* Release what the library's copy of params owns, if anything. May be NULL. */
  void (*destroy)(void *params);

  /* Upper bounds of the law's tangent rotational stiffness (N m/rad) and
   * damping (N m s/rad) about a bending axis, for the critical time step.
   * May be NULL: the world then refuses to estimate a stable step. */
  void (*stiffness_bound)(const void *params, const tubedem_joint_def *def, double *k_rot,
                          double *c_rot);

  /* Positions (x, y pairs, body frame of A, m) of the N springs of a joint in
   * the given state when bent by beta, for plotting and tests. May be NULL. */
  void (*springs)(const void *params, const tubedem_joint_def *def, const void *state,
                  const double beta[2], double *xy);
} tubedem_joint_law_type;

/* The built-in types. */
TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_type_linear(void);
TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_type_ovalisation(void);
TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_type_buckling(void);
TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_type_combined(void);

/* A built-in type by name ("linear", "ovalisation", "buckling", "combined"),
 * or NULL. */
TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_type_find(const char *name);

/*
 * Parameters of the four built-in laws (one struct for all four, so that a
 * calibrated set moves between them; each law reads the fields it names).
 *
 *   linear:      kb, cb. Moment kb * sum(y_i^2) * alpha = kb N r^2 / 2 * alpha.
 *   ovalisation: kb, cb, p_ov. Springs moved by (1 + xi, 1 - xi) (Eq. 6, Fig. 4).
 *   buckling:    kb, cb, theta_b, b, theta_b2, b2, pivot (p_ov is not read).
 *   combined:    all of them: ovalisation first, then buckling (Sec. 2.2).
 *
 * The paper reports theta_b, theta_b2 in degrees; the API takes radians.
 */
typedef enum tubedem_pivot {
  TUBEDEM_PIVOT_CENTROID = 0, /* springs act about the centroid of their reconfigured
                                 positions (the section turns about its own neutral axis) */
  TUBEDEM_PIVOT_CENTRE = 1    /* about the undeformed centre, as a literal reading of the
                                 paper; its moment rises again once delta > r */
} tubedem_pivot;

typedef struct tubedem_bending_params {
  size_t struct_size; /* sizeof(tubedem_bending_params), set by _init */
  double kb;          /* bending spring stiffness, each of N springs, N/m, >= 0 */
  double cb;          /* damper of each bending spring, N s/m, >= 0 */
  double p_ov;        /* ovalisation parameter of Eq. 6, 1/m^2, >= 0 */
  double theta_b;     /* buckling threshold (Eq. 10), rad, >= 0 */
  double b;           /* buckling parameter (Eq. 7), rad/rad, > 0. Eq. 10's argument
                         b (theta - theta_b) is held at pi once reached, so that delta
                         never decreases (Table 2's Cu300-17.4 set reaches it) */
  double theta_b2;    /* second-phase threshold (Eq. 11), rad, > theta_b */
  double b2;          /* second-phase parameter (Eq. 11), rad, > 0 */
  int pivot;          /* tubedem_pivot. Default TUBEDEM_PIVOT_CENTROID */
} tubedem_bending_params;

/* Defaults: Table 2, copper, L = 200 mm, D/t = 12.9, with cb = 0:
 * kb = 0.945e6 N/m, p_ov = 0.0029 1/m^2, theta_b = 1.21 deg, b = 112.4,
 * theta_b2 = 2.13 deg, b2 = 0.0176 rad, pivot = centroid. */
TUBEDEM_API tubedem_status tubedem_bending_params_init(tubedem_bending_params *params,
                                                       size_t struct_size);

/*
 * Flattening by buckling as a function of theta (Eqs. 10-14), capped at
 * D - 2t: delta = 0 below theta_b; r (1 - cos(b (theta - theta_b))) up to
 * theta_b2, the cosine's argument held at pi; a2 theta / (theta + b2) + c2
 * beyond, a2 and c2 from value and slope continuity at theta_b2. Pure; for tests, plots and user laws.
 * Returns NaN if params or def is NULL.
 */
TUBEDEM_API double tubedem_buckling_delta(const tubedem_bending_params *params,
                                          const tubedem_joint_def *def, double theta);

/* Eq. 6: xi = p_ov r^2 d_max^2 / S^2, limited to 1 (a fully flattened ring). */
TUBEDEM_API double tubedem_ovalisation_xi(double p_ov, const tubedem_joint_def *def,
                                          double d_max);

/* ------------------------------------------------------------------------ */
/* Joint law objects                                                         */
/* ------------------------------------------------------------------------ */

typedef struct tubedem_joint_law tubedem_joint_law; /* opaque */

/*
 * Create a law from a type (built-in or the user's) and its parameters.
 * The type is checked (struct_size, abi_version, required entries), then
 * the parameters (type->check with def == NULL); on success *out owns a
 * copy of params. On failure *out is untouched and err says why.
 * alloc may be NULL; if given, it is copied and used for this object.
 */
TUBEDEM_API tubedem_status tubedem_joint_law_create(const tubedem_joint_law_type *type,
                                                    const void *params,
                                                    const tubedem_allocator *alloc,
                                                    tubedem_joint_law **out, tubedem_error *err);

/* Destroy a law (NULL is a no-op). Objects that use it (tubes) must go first. */
TUBEDEM_API void tubedem_joint_law_destroy(tubedem_joint_law *law);

TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_get_type(const tubedem_joint_law *law);
/* The library's copy of the parameters (params_size bytes), read-only. */
TUBEDEM_API const void *tubedem_joint_law_get_params(const tubedem_joint_law *law);
TUBEDEM_API size_t tubedem_joint_law_get_state_size(const tubedem_joint_law *law);
TUBEDEM_API const char *tubedem_joint_law_get_name(const tubedem_joint_law *law);

/* Check a joint def against the law (a spring count it cannot use, ...). */
TUBEDEM_API tubedem_status tubedem_joint_law_check_def(const tubedem_joint_law *law,
                                                       const tubedem_joint_def *def,
                                                       tubedem_error *err);

/* Initialise count states (stride state_size) for undeformed joints. */
TUBEDEM_API tubedem_status tubedem_joint_law_init_states(const tubedem_joint_law *law,
                                                         const tubedem_joint_def *def,
                                                         size_t count, void *states);

/*
 * THE JOINT KERNEL. Evaluate count joints that share a law and a def:
 * kinematics from input[i], the law's forces and torques, the def's
 * translational and twist spring-dampers, observables, and the law's new
 * state in state_out (stride state_size; may equal state_in, then updated in
 * place; may be NULL only if state_size is 0). out[i] is overwritten.
 * Passing the same state_in to repeated calls evaluates trial states without
 * committing plastic memory, which a host's multi-stage integrator needs.
 * No allocation, no global state.
 *
 * Returns TUBEDEM_E_INVALID for NULL arguments (nothing written), and
 * TUBEDEM_E_NUMERIC if any output is not finite (outputs written; a caller
 * that commits nothing on error keeps its state_in).
 */
TUBEDEM_API tubedem_status tubedem_joint_evaluate(const tubedem_joint_law *law,
                                                  const tubedem_joint_def *def, size_t count,
                                                  const tubedem_joint_input *input,
                                                  const void *state_in, void *state_out,
                                                  tubedem_joint_output *out);

/* Upper bounds of the joint's rotational stiffness and damping about a bending
 * axis (law plus nothing else), N m/rad and N m s/rad. TUBEDEM_E_UNSUPPORTED
 * when the law gives no bound. */
TUBEDEM_API tubedem_status tubedem_joint_law_stiffness_bound(const tubedem_joint_law *law,
                                                             const tubedem_joint_def *def,
                                                             double *k_rot, double *c_rot);

/* Spring positions (2 * def->n_springs doubles: x, y in A's body frame) of a
 * joint in `state` bent by beta. TUBEDEM_E_UNSUPPORTED if the law has none. */
TUBEDEM_API tubedem_status tubedem_joint_law_springs(const tubedem_joint_law *law,
                                                     const tubedem_joint_def *def,
                                                     const void *state, const double beta[2],
                                                     double *xy);

/* Plastic state of the built-in buckling and combined laws, for read-back
 * and checkpoints. Other laws' states are opaque. */
typedef struct tubedem_buckling_state {
  double delta;  /* largest flattening reached, m; never decreases */
  double dir[2]; /* unit direction (A's body frame) towards the flattened side */
} tubedem_buckling_state;

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_JOINT_LAW_H */
