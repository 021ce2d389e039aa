/* Internal: the spring section shared by the four built-in laws. */
#ifndef TUBEDEM_SECTION_H
#define TUBEDEM_SECTION_H

#include "tubedem/joint_law.h"

enum { TD_SEC_OVAL = 1, TD_SEC_BUCKLE = 2 };

/* Checks of the parameter block for the features a law uses. */
tubedem_status tubedem_i_bending_check(const void *params, const tubedem_joint_def *def, int features,
                                int min_springs, int spring_multiple, tubedem_error *err);

/* The kernel body of every built-in law. */
void tubedem_i_section_evaluate(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                         size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                         void *state_out, tubedem_joint_output *out);

/* The same, one joint after another (what the batched variants of
 * simd/section.h stand for; their reference and fallback). */
void tubedem_i_section_evaluate_scalar(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                       int features, size_t count, const tubedem_joint_kinematics *kin,
                                       const void *state_in, void *state_out, tubedem_joint_output *out);
/* The same with Eq. 11's constants cs2 given (td_buckling_phase2_cs in
 * laws/section_kernel.h), or NULL. */
void tubedem_i_section_evaluate_cs(const tubedem_bending_params *p, const double *cs2,
                                   const tubedem_joint_def *def, int features, size_t count,
                                   const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                                   tubedem_joint_output *out);

void tubedem_i_section_springs(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                        const void *state, const double beta[2], double *xy);

void tubedem_i_section_stiffness_bound(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                int features, double *k_rot, double *c_rot);

void tubedem_i_buckling_init_state(const void *params, const tubedem_joint_def *def, void *state);

#endif
