/*
 * tubedem/host.h - host-driven stepping: the kernels the world's step is
 * made of, for simulators that own the body states and their integrator.
 *
 * A host (a DEM code of its own, LAMMPS, a game engine) keeps every segment's
 * tubedem_body_state itself, and asks tubedem for forces through:
 *   - tubedem_tube_joint_input()  : a joint's input from its two segments;
 *   - tubedem_joint_evaluate()    : the joint kernel (joint_law.h);
 *   - tubedem_tube_joint_scatter(): the joint's forces onto the two segments;
 *   - tubedem_geometry_*() and tubedem_contact_evaluate() (contact_model.h)
 *     with tubedem_contact_input_make() and tubedem_contact_scatter();
 * and, if it wants tubedem's integrator, tubedem_body_kick() and
 * tubedem_body_drift(). tubedem_world_step() is these calls in this order:
 *
 *   for each body: kick(h = dt/2, stored force); drift(dt)
 *   forces = gravity; for each tube: joint inputs -> evaluate -> scatter;
 *   for each contact (sorted by body pair): geometry -> make -> evaluate -> scatter
 *   for each body: kick(h = dt/2, new force)
 *
 * Every function here is pure: it reads what it is passed and writes only
 * its outputs. No global state, no allocation: a distributed host evaluates
 * the joints and contacts it owns, on the ranks that own them.
 */
#ifndef TUBEDEM_HOST_H
#define TUBEDEM_HOST_H

#include "tubedem/base.h"
#include "tubedem/contact_model.h"
#include "tubedem/joint_law.h"
#include "tubedem/world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Mass properties of an axisymmetric rigid body (body z the axis). */
typedef struct tubedem_body_mass {
  double mass;               /* kg, > 0; INFINITY for a kinematic body */
  double inertia_axial;      /* kg m^2 */
  double inertia_transverse; /* kg m^2 */
} tubedem_body_mass;

/* Force and torque on a body; torque about its centre of mass. World frame. */
typedef struct tubedem_body_force {
  double force[3];
  double torque[3];
} tubedem_body_force;

/* Derive a tube's properties from its def without a world: masses,
 * inertias, the joint def (Eqs. 15 and 17 with L = S, G J / S), and for
 * built-in laws the kb and cb that the def's flags ask for (info->law is
 * def->law: when flags derive kb or cb, create a law with info->kb, info->cb
 * yourself). */
TUBEDEM_API tubedem_status tubedem_tube_derive(const tubedem_tube_def *def, tubedem_tube_info *info,
                                               tubedem_error *err);

/* Straight initial states of a tube's segments (as the world places them). */
TUBEDEM_API tubedem_status tubedem_tube_initial_states(const tubedem_tube_def *def,
                                                       tubedem_body_state *states, size_t n);

/* v += h F / m; L = L(omega) + h tau; omega = omega(L). */
TUBEDEM_API void tubedem_body_kick(tubedem_body_state *state, const tubedem_body_force *force,
                                   const tubedem_body_mass *mass, double h);

/* x += dt v; R <- exact free rotation of the symmetric top over dt
 * (world angular momentum constant). */
TUBEDEM_API void tubedem_body_drift(tubedem_body_state *state, const tubedem_body_mass *mass,
                                    double dt);

/* Kinetic energy of a body, J. */
TUBEDEM_API double tubedem_body_kinetic_energy(const tubedem_body_state *state,
                                               const tubedem_body_mass *mass);

/* End points of a segment's axis, centre -/+ half_length along body z: the
 * capsule the world hands to the geometry functions. */
TUBEDEM_API void tubedem_body_segment_ends(const tubedem_body_state *state, double half_length,
                                           double p0[3], double p1[3]);

/* Velocity of the body's material point at `point`, m/s. */
TUBEDEM_API void tubedem_body_point_velocity(const tubedem_body_state *state, const double point[3],
                                             double velocity[3]);

/* The joint between segment a (its end face, +S/2 along its axis) and the
 * next segment b (its start face, -S/2). */
TUBEDEM_API void tubedem_tube_joint_input(const tubedem_body_state *a, const tubedem_body_state *b,
                                          double segment_length, tubedem_joint_input *input);

/* Add a joint's output to the two segments' forces (torques moved from the
 * disk centres to the centres of mass). */
TUBEDEM_API void tubedem_tube_joint_scatter(const tubedem_joint_input *input,
                                            const tubedem_body_state *a,
                                            const tubedem_body_state *b,
                                            const tubedem_joint_output *output,
                                            tubedem_body_force *fa, tubedem_body_force *fb);

/*
 * All joints of one tube: for n_segments host states seg[], evaluate the
 * n_segments - 1 joints through info->law and add their forces to forces[].
 * work_in and work_out hold n_segments - 1 entries each (the caller's
 * memory; work_out keeps the outputs). state_in/state_out: the joints' law
 * states (may be equal).
 */
TUBEDEM_API tubedem_status tubedem_tube_joint_forces(const tubedem_tube_info *info,
                                                     size_t n_segments,
                                                     const tubedem_body_state *seg,
                                                     const void *state_in, void *state_out,
                                                     tubedem_joint_input *work_in,
                                                     tubedem_joint_output *work_out,
                                                     tubedem_body_force *forces);

/* A contact input from geometry and the two bodies (B a segment; A a segment
 * or an element: pass mass_a INFINITY and k_dent_a INFINITY for elements). */
TUBEDEM_API void tubedem_contact_input_make(const tubedem_contact_geometry *geometry,
                                            const tubedem_body_state *a, double radius_a,
                                            double mass_a, double k_dent_a, double c_dent_a,
                                            const tubedem_body_state *b, double radius_b,
                                            double mass_b, double k_dent_b, double c_dent_b,
                                            tubedem_contact_input *input);

/* Add a contact's force to B (and its opposite to A, if fa is not NULL) at the
 * contact point. */
TUBEDEM_API void tubedem_contact_scatter(const tubedem_contact_input *input,
                                         const tubedem_contact_output *output,
                                         const tubedem_body_state *a, const tubedem_body_state *b,
                                         tubedem_body_force *fa, tubedem_body_force *fb);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_HOST_H */
