/*
 * tubedem/extensions.h - extensions of the paper's model that the diagnosis
 * (`tubedem diagnose`) fits in turn, each a real change of the model built
 * through the public plug-in interfaces:
 *
 *   id                 what it changes                       through
 *   rig_compliance     load train in series with the tube    rig model (displacement)
 *   seating            toe region before full contact        rig model (displacement)
 *   plastic_hinge      permanent set of the hinges           joint law "extended"
 *   viscoelastic       moments scale with the loading rate   joint law "extended"
 *   pre_peak_yield     moments saturate before the buckle    joint law "extended"
 *   support_friction   Coulomb mu at the supports            contact law parameter
 *   plastic_denting    plunger dent softens past a yield     contact law "plastic_dent"
 *   contact_stiffness  denting stiffness other than Eq. 17   the tube's radial springs
 *   fracture           a joint breaks at a bending angle     joint law "extended"
 *   specimen_variability  the specimens of a family differ   a population of models
 *                      (kb and the buckling thresholds)      (tubedem_model_draw)
 *
 * The identifiers are stable: model files and the diagnosis's JSON use them.
 * Each extension has at most TUBEDEM_EXT_MAX_PARAMS parameters (SI in the
 * API, file units in the model file's keys) and a neutral value at which the
 * model is the baseline again. tubedem_model_bend_run() (model_file.h) turns
 * a model with any set of extensions into a simulated bending test.
 *
 * Thread rules: the tables are immutable; the law kernels are reentrant.
 */
#ifndef TUBEDEM_EXTENSIONS_H
#define TUBEDEM_EXTENSIONS_H

#include "tubedem/base.h"
#include "tubedem/contact_model.h"
#include "tubedem/joint_law.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tubedem_extension {
  TUBEDEM_EXT_RIG_COMPLIANCE = 0,
  TUBEDEM_EXT_SEATING = 1,
  TUBEDEM_EXT_PLASTIC_HINGE = 2,
  TUBEDEM_EXT_VISCOELASTIC = 3,
  TUBEDEM_EXT_PRE_PEAK_YIELD = 4,
  TUBEDEM_EXT_SUPPORT_FRICTION = 5,
  TUBEDEM_EXT_PLASTIC_DENTING = 6,
  TUBEDEM_EXT_CONTACT_STIFFNESS = 7,
  TUBEDEM_EXT_FRACTURE = 8,
  TUBEDEM_EXT_SPECIMEN_VARIABILITY = 9,
  TUBEDEM_EXT_COUNT = 10
} tubedem_extension;

enum { TUBEDEM_EXT_MAX_PARAMS = 2 };

/* The reference rate of the viscoelastic extension, m/s (the paper's 1 mm/s):
 * its kb and buckling moments are those at this rate. */
#define TUBEDEM_VISCO_REFERENCE_RATE 1e-3

/* The sharpness of pre_peak_yield's saturation (see the extended law). */
#define TUBEDEM_YIELD_SHARPNESS 4.0

/* "rig_compliance", ..., or NULL for an id out of range. */
TUBEDEM_API const char *tubedem_extension_name(int ext);
/* The id of a name, or -1. */
TUBEDEM_API int tubedem_extension_find(const char *name);
/* One sentence: what the extension models and what it does to the curve. */
TUBEDEM_API const char *tubedem_extension_summary(int ext);
/* Number of parameters (1 or 2), 0 for an id out of range. */
TUBEDEM_API int tubedem_extension_param_count(int ext);

typedef struct tubedem_extension_param_info {
  const char *key;   /* model-file key, with its unit: "compliance_mm_per_kN" */
  double to_si;      /* SI value = file value * to_si */
  double lo, hi;     /* bounds for fitting, SI */
  double neutral;    /* the value at which the extension does nothing, SI */
  int log_scale;     /* 1: fit in log space (lo > 0) */
} tubedem_extension_param_info;

/* Describe parameter k of ext. TUBEDEM_E_INVALID for ids out of range. */
TUBEDEM_API tubedem_status tubedem_extension_param(int ext, int k,
                                                   tubedem_extension_param_info *info);

/* ------------------------------------------------------------------------ */
/* The extended joint law: the paper's combined law with three additions    */
/* ------------------------------------------------------------------------ */

/*
 * Joint law "extended" (state: tubedem_extended_state). With hinge = 0,
 * rate_factor = 1 and yield_moment = INFINITY it is the combined law exactly.
 *
 *   plastic hinge: a plastic rotation beta_p, in series with the elastic
 *     joint. Once the relative angle alpha passes the buckling onset
 *     2 theta_b, each further increase of its largest value so far adds
 *     hinge times that increase to |beta_p|, along the current bending
 *     direction. The combined law sees beta - beta_p. On unloading the
 *     moment reaches zero at beta = beta_p: a permanent set.
 *   viscoelastic: moments and forces multiplied by rate_factor, which the
 *     caller computes from the test's true loading rate v as
 *     (v / TUBEDEM_VISCO_REFERENCE_RATE)^n. That is the constant-rate
 *     response of a viscoelastic solid with a power-law relaxation modulus
 *     E(t) ~ t^-n, whose stress at a given strain scales as rate^n. It is
 *     set from the true rate, so that an accelerated (inertia-scaled)
 *     simulation keeps the material's time scale.
 *   pre-peak yield: the moment m of the combined law saturates as
 *     m / (1 + (|m| / yield_moment)^s)^(1/s), s = TUBEDEM_YIELD_SHARPNESS:
 *     a rounded elastic-plastic knee at yield_moment before the buckle.
 *
 *   fracture: once the relative angle alpha first reaches fracture_angle
 *     the joint is broken for good (state `broken`), and everything the law
 *     gives is multiplied by fracture_residual: the moment drops at once to
 *     that fraction of what the joint would carry intact, as a plant stem or
 *     a brittle tube that cracks and keeps some strength in its unbroken
 *     fibres. A criterion on the angle (a curvature over the segment), not
 *     on the moment, because a yielded joint's moment stops growing while
 *     it goes on bending until it breaks.
 *
 * cb in `bending` is used as given (the tube's CB_FROM_RATIO flag applies to
 * built-in laws only; tubedem_model_bend_run() sets it).
 */
typedef struct tubedem_extended_law_params {
  size_t struct_size;             /* sizeof(tubedem_extended_law_params) */
  tubedem_bending_params bending; /* the combined law's parameters */
  double hinge;                   /* 0 <= hinge < 1. Default 0 */
  double rate_factor;             /* > 0. Default 1 */
  double yield_moment;            /* N m, > 0, INFINITY for none. Default INFINITY */
  double fracture_angle;          /* relative angle, rad, > 0, INFINITY for none. Default
                                     INFINITY */
  double fracture_residual;       /* 0 <= value <= 1: what a broken joint keeps. Default 0 */
} tubedem_extended_law_params;

typedef struct tubedem_extended_state {
  tubedem_buckling_state buckling; /* the combined law's plastic state */
  double beta_p[2];                /* plastic hinge rotation, A's body frame, rad */
  double alpha_max;                /* largest relative angle so far, rad */
  double broken;                   /* 1 once the joint has broken (fracture), else 0 */
} tubedem_extended_state;

TUBEDEM_API tubedem_status tubedem_extended_law_params_init(tubedem_extended_law_params *p,
                                                            size_t struct_size);
TUBEDEM_API const tubedem_joint_law_type *tubedem_joint_law_type_extended(void);

/* ------------------------------------------------------------------------ */
/* The plastic-dent contact law                                             */
/* ------------------------------------------------------------------------ */

/*
 * Contact law "plastic_dent": the built-in linear law (with the tube's
 * denting springs in series and Werner-Haff friction), whose normal force
 * F beyond yield_force is reduced to yield_force + ratio (F - yield_force):
 * past the yield the dent grows 1/ratio times faster with force. The law
 * keeps no history (contacts carry no state), so unloading retraces the
 * loading path: nonlinear denting, not permanent denting.
 */
typedef struct tubedem_plastic_dent_params {
  size_t struct_size;          /* sizeof(tubedem_plastic_dent_params) */
  tubedem_contact_params base; /* the linear law's parameters */
  double yield_force;          /* N, > 0. Default 100 */
  double ratio;                /* 0 < ratio <= 1. Default 1 (no change) */
} tubedem_plastic_dent_params;

TUBEDEM_API tubedem_status tubedem_plastic_dent_params_init(tubedem_plastic_dent_params *p,
                                                            size_t struct_size);
TUBEDEM_API const tubedem_contact_law_type *tubedem_contact_law_type_plastic_dent(void);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_EXTENSIONS_H */
