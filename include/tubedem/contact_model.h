/*
 * tubedem/contact_model.h - contact laws (pluggable, like joint laws) and the
 * contact kernel.
 *
 * A contact is between two bodies A and B: two tube segments (capsules), or a
 * segment and a machine element. Geometry (which points touch, the normal,
 * the overlap) is found by the world; a contact law turns it into a force.
 * The built-in laws combine
 *   - a normal law: a linear spring-dashpot, or Hertz's law for two crossed
 *     cylinders' elastic approach (F = (4/3) E* sqrt(R*) d^(3/2)) with a
 *     dashpot;
 *   - the tubes' radial (denting) compliance in series with it: the paper's
 *     radial spring-dampers (Eq. 17), so that a plunger dents the tube before
 *     it bends it (Sec. 2.3);
 *   - the Werner-Haff tangential law (Haff and Werner 1986): a tangential
 *     force opposing the slip velocity, gamma_t |v_t|, capped by Coulomb's
 *     mu F_n. It keeps no history, so contacts carry no state.
 *
 * Thread rules: as for joint laws; a contact model is immutable after
 * creation and its kernel is reentrant.
 */
#ifndef TUBEDEM_CONTACT_MODEL_H
#define TUBEDEM_CONTACT_MODEL_H

#include "tubedem/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * One contact as the world (or a host) found it. The normal points from A to
 * B; overlap > 0 means the surfaces interpenetrate. The contact point is
 * midway between the surfaces.
 */
typedef struct tubedem_contact_input {
  double point[3];    /* m, world */
  double normal[3];   /* unit, from A towards B */
  double overlap;     /* m, > 0 in contact */
  double rel_vel[3];  /* velocity of B's material point minus A's at the contact point, m/s */
  double radius_a;    /* curvature radius of A at the contact (for Hertz), m; INFINITY for flat */
  double radius_b;
  double k_dent_a;    /* radial (denting) stiffness of A, N/m; INFINITY for a rigid body */
  double k_dent_b;
  double c_dent_a;    /* damper in parallel with k_dent_a, N s/m; 0 for none */
  double c_dent_b;
  double mass_a;      /* kg, for damping ratios; INFINITY for a kinematic element */
  double mass_b;
} tubedem_contact_input;

typedef struct tubedem_contact_output {
  double force[3];    /* on B, world, N; A receives the opposite at the same point */
  double normal_force;/* >= 0, N */
  double tangential_force; /* magnitude, N */
  double dent;        /* part of the overlap taken by the denting springs, m */
  double energy;      /* elastic energy stored in the contact, J */
  int sliding;        /* 1 if the Coulomb cap was reached */
} tubedem_contact_output;

#define TUBEDEM_CONTACT_LAW_ABI 1u

typedef struct tubedem_contact_law_type {
  size_t struct_size;   /* sizeof(tubedem_contact_law_type) */
  uint32_t abi_version; /* TUBEDEM_CONTACT_LAW_ABI */
  const char *name;
  size_t params_size;
  /* Validate params. Required. */
  tubedem_status (*check)(const void *params, tubedem_error *err);
  /* For count contacts, write out[i] from in[i] (out zeroed by the caller).
   * Pure, reentrant, no allocation. Required. */
  void (*evaluate)(const void *params, size_t count, const tubedem_contact_input *in,
                   tubedem_contact_output *out);
  /* Upper bounds of the normal stiffness (N/m) and of the damping (N s/m, the
   * larger of the normal dashpot and any tangential viscous coefficient) at
   * the given overlap, for the critical time step. Required. */
  void (*stiffness_bound)(const void *params, const tubedem_contact_input *in, double *k,
                          double *c);
  void (*destroy)(void *params); /* may be NULL */
} tubedem_contact_law_type;

/* Built-in types: "linear" (k_n) and "hertz" (youngs_modulus, the pair's E*).
 * Both share tubedem_contact_params, add the bodies' denting in series, a
 * normal dashpot from damping_ratio and Werner-Haff friction. */
TUBEDEM_API const tubedem_contact_law_type *tubedem_contact_law_type_linear(void);
TUBEDEM_API const tubedem_contact_law_type *tubedem_contact_law_type_hertz(void);
TUBEDEM_API const tubedem_contact_law_type *tubedem_contact_law_type_find(const char *name);

typedef struct tubedem_contact_params {
  size_t struct_size;     /* sizeof(tubedem_contact_params), set by _init */
  double k_n;             /* linear law: normal stiffness, N/m, > 0. Default 1e7 */
  double youngs_modulus;  /* Hertz: effective modulus E* of the pair, Pa, > 0. Default 1e9 */
  double damping_ratio;   /* normal dashpot as a ratio of critical damping of the pair's
                             reduced mass on the series stiffness, >= 0. Default 0.3 */
  double friction;        /* Coulomb's mu, >= 0. Default 0.4 (steel on copper/PVC, Sec. 2.4) */
  double gamma_t;         /* Werner-Haff tangential coefficient, N s/m, >= 0. Default 200.
                             Below a slip of mu Fn / gamma_t the friction is viscous, above
                             it Coulomb's. An explicit step needs dt < 2 m_eff / gamma_t (m_eff
                             about a quarter of a segment's mass at its end), which
                             tubedem_world_get_critical_dt() counts: the default keeps the paper's
                             dt = 1e-6 s stable for its copper tubes */
  int denting;            /* 1: the bodies' k_dent act in series with the normal law. Default 1 */
} tubedem_contact_params;

TUBEDEM_API tubedem_status tubedem_contact_params_init(tubedem_contact_params *params,
                                                       size_t struct_size);

typedef struct tubedem_contact_model tubedem_contact_model; /* opaque */

/* Create a model from a type and its params (copied). On failure *out is
 * untouched and err names the offending parameter. */
TUBEDEM_API tubedem_status tubedem_contact_model_create(const tubedem_contact_law_type *type,
                                                        const void *params,
                                                        const tubedem_allocator *alloc,
                                                        tubedem_contact_model **out,
                                                        tubedem_error *err);
TUBEDEM_API void tubedem_contact_model_destroy(tubedem_contact_model *model);
TUBEDEM_API const tubedem_contact_law_type *tubedem_contact_model_get_type(
    const tubedem_contact_model *model);
TUBEDEM_API const void *tubedem_contact_model_get_params(const tubedem_contact_model *model);

/* THE CONTACT KERNEL: the world's step and host-driven stepping both call it.
 * out[i] is overwritten. TUBEDEM_E_NUMERIC if a force is not finite. */
TUBEDEM_API tubedem_status tubedem_contact_evaluate(const tubedem_contact_model *model, size_t count,
                                                    const tubedem_contact_input *in,
                                                    tubedem_contact_output *out);

TUBEDEM_API tubedem_status tubedem_contact_stiffness_bound(const tubedem_contact_model *model,
                                                           const tubedem_contact_input *in,
                                                           double *k, double *c);

/*
 * Contact geometry, offered to hosts so that they find contacts as the world
 * does. A capsule is the set of points within radius of the segment p0-p1.
 * Each returns 1 and fills point, normal (from the first shape towards the
 * second), overlap and the parameters s (and t) of the closest points along
 * the segments (0 at p0, 1 at p1) when the shapes are closer than `margin`
 * (overlap > -margin); 0 otherwise.
 */
typedef struct tubedem_contact_geometry {
  double point[3];
  double normal[3];
  double overlap;
  double s, t;
} tubedem_contact_geometry;

TUBEDEM_API int tubedem_geometry_capsule_capsule(const double a0[3], const double a1[3], double ra,
                                                 const double b0[3], const double b1[3], double rb,
                                                 double margin, tubedem_contact_geometry *g);
/* plane through `origin` with unit `normal`; the solid side is below it.
 * The normal reported points from the plane to the capsule. */
TUBEDEM_API int tubedem_geometry_plane_capsule(const double origin[3], const double normal[3],
                                               const double p0[3], const double p1[3], double r,
                                               double margin, tubedem_contact_geometry *g);
/* box: centre, orientation (unit quaternion w,x,y,z), half extents; solid.
 * The normal points from the box to the capsule. */
TUBEDEM_API int tubedem_geometry_box_capsule(const double centre[3], const double rot[4],
                                             const double half[3], const double p0[3],
                                             const double p1[3], double r, double margin,
                                             tubedem_contact_geometry *g);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_CONTACT_MODEL_H */
