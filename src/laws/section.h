/* Internal: the spring section shared by the four built-in laws, as the
 * laws call it (its kernel: kernels/section_kernel.h). */
#ifndef TUBEDEM_LAWS_SECTION_H
#define TUBEDEM_LAWS_SECTION_H

#include "joint/joint_internal.h"
#include "kernels/section_kernel.h"
#include "tubedem/joint_law.h"

/*
 * A built-in law: the section kernel with the features it adds (TD_SEC_*),
 * its public table, and the fused kernel it registers with every law
 * object made of it (TD_SECTION_IMPL, handed over by
 * tubedem_joint_law_create in laws/builtin.c). impl comes first: the
 * fused kernel finds its law's features from it.
 */
typedef struct td_section_law {
  td_joint_law_impl impl;
  int features;
  tubedem_joint_law_type type;
} td_section_law;

/* The section's fused kernel (section.c): zeroed outputs, the section and
 * the joint kernel's own springs in one pass (simd/'s section_finish). */
int tubedem_i_section_prepare(const td_joint_law_impl *self, const void *params, double *cache);
int tubedem_i_section_evaluate_finish(const td_joint_law_impl *self, const struct td_simd_ops *simd,
                                      const void *params, const double *cache, const tubedem_joint_def *def,
                                      size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                                      void *state_out, tubedem_joint_output *out);
#define TD_SECTION_IMPL                                                                              {.prepare = tubedem_i_section_prepare,                                                              .evaluate_finish = tubedem_i_section_evaluate_finish,                                              .bending_params = 1}

/* The four built-in laws (linear.c, ovalisation.c, buckling.c, combined.c). */
extern const td_section_law tubedem_i_law_linear, tubedem_i_law_ovalisation, tubedem_i_law_buckling,
    tubedem_i_law_combined;

/* Checks of the parameter block for the features a law uses. */
tubedem_status tubedem_i_bending_check(const void *params, const tubedem_joint_def *def, int features,
                                int min_springs, int spring_multiple, tubedem_error *err);

/* The kernel body of every built-in law (its vtable's evaluate). */
void tubedem_i_section_evaluate(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                         size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                         void *state_out, tubedem_joint_output *out);

void tubedem_i_section_springs(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                        const void *state, const double beta[2], double *xy);

void tubedem_i_section_stiffness_bound(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                int features, double *k_rot, double *c_rot);

void tubedem_i_buckling_init_state(const void *params, const tubedem_joint_def *def, void *state);

#endif
