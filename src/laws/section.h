/* Internal: the spring section shared by the four built-in laws, as the
 * laws call it (its kernel: kernels/section_kernel.h). */
#ifndef TUBEDEM_LAWS_SECTION_H
#define TUBEDEM_LAWS_SECTION_H

#include "kernels/section_kernel.h"
#include "tubedem/joint_law.h"

/* Checks of the parameter block for the features a law uses. */
tubedem_status tubedem_i_bending_check(const void *params, const tubedem_joint_def *def, int features,
                                int min_springs, int spring_multiple, tubedem_error *err);

/* The kernel body of every built-in law. */
void tubedem_i_section_evaluate(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                         size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                         void *state_out, tubedem_joint_output *out);


void tubedem_i_section_springs(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                        const void *state, const double beta[2], double *xy);

void tubedem_i_section_stiffness_bound(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                int features, double *k_rot, double *c_rot);

void tubedem_i_buckling_init_state(const void *params, const tubedem_joint_def *def, void *state);

#endif
