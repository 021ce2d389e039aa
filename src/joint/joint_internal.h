/*
 * Internal: the joint layer's interface to the layers above it.
 *
 * A law object may carry a fused kernel of its own (td_joint_law_impl):
 * the law and the joint kernel's own springs in one pass over the joints,
 * so that each output is stored once. The joint layer does not know which
 * laws have one: whoever creates the object hands it over
 * (tubedem_i_joint_law_create). The built-in laws do so from
 * tubedem_joint_law_create (laws/builtin.c); any other law, a user's
 * included, gets the generic path (type->evaluate, then the def's springs).
 */
#ifndef TUBEDEM_JOINT_JOINT_INTERNAL_H
#define TUBEDEM_JOINT_JOINT_INTERNAL_H

#include "tubedem/joint_law.h"

/* Doubles a law may keep per object from its parameters (prepare). */
enum { TD_LAW_CACHE = 2 };

typedef struct td_joint_law_impl td_joint_law_impl;
struct td_simd_ops;
struct td_joint_law_impl {
  /* Constants of the parameter block taken once per law object into
   * cache[0..TD_LAW_CACHE); returns 0 when there are none. May be NULL. */
  int (*prepare)(const td_joint_law_impl *self, const void *params, double *cache);
  /* For count joints: out zeroed, the law, then the def's own springs and
   * the bending moment's size (what the generic path does); returns 0 if
   * any output is not finite. cache: what prepare kept, or NULL; simd: the
   * batched kernels in use (simd/simd.h). */
  int (*evaluate_finish)(const td_joint_law_impl *self, const struct td_simd_ops *simd, const void *params,
                         const double *cache, const tubedem_joint_def *def, size_t count,
                         const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                         tubedem_joint_output *out);
  /* 1: params is a tubedem_bending_params whose kb and cb a tube may
   * derive (TUBEDEM_TUBE_KB_FROM_EI, _CB_FROM_RATIO). */
  int bending_params;
};

/* tubedem_joint_law_create with the law's fused kernel (impl, which must
 * outlive the object; NULL: none). */
tubedem_status tubedem_i_joint_law_create(const tubedem_joint_law_type *type, const td_joint_law_impl *impl,
                                          const void *params, const tubedem_allocator *alloc,
                                          tubedem_joint_law **out, tubedem_error *err);

/* The law's tubedem_bending_params when its kernel declared them
 * (bending_params), else NULL (a NULL law too). */
const tubedem_bending_params *tubedem_i_joint_law_bending(const tubedem_joint_law *law);

/* tubedem_joint_evaluate for joints whose kinematics are already in kin[]
 * (kin[i].input set): the law, then the def's own springs. No checks of
 * the arguments: internal callers pass valid ones. */
tubedem_status tubedem_i_joint_evaluate_kin(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                            size_t count, const tubedem_joint_kinematics *kin,
                                            const void *state_in, void *state_out, tubedem_joint_output *out);

#endif
