/*
 * A variant's batches: the lane primitives and every lane template, and
 * TD_BATCH_OPS, its ops table. Included once by each per-ISA unit
 * (isa/w2.c, isa/avx2.c, isa/avx512.c) after it defines TD_W and
 * TD_NARROWER (and TD_TAIL_OR_NARROWER if it has tails), and by
 * tail_lanes.inl. The templates come in the order their macros need
 * (kick_drift_lanes.inl's body-state offsets, joint_kin_lanes.inl's joint
 * input offsets serve those after them).
 */
#include "simd/simd.h"
#include "simd/lanes.inl"

#include "simd/capsule_lanes.inl"
#include "simd/contact_lanes.inl"
#include "simd/joint_kin_lanes.inl"
#include "simd/kick_drift_lanes.inl"
#include "simd/kick_lanes.inl"
#include "simd/reach_lanes.inl"
#include "simd/section_lanes.inl"
#include "simd/segment_lanes.inl"
#include "simd/joint_finish_lanes.inl"
#include "simd/joint_input_lanes.inl"

/* The variant's table: every operation batched (simd.h's table says which
 * calls each hands on, and to what). */
#define TD_BATCH_OPS(variant_name)                                                                 \
  {                                                                                                \
    .name = (variant_name),                                                                        \
    .kick_drift = kick_drift_batch,                                                                \
    .joint_kinematics = joint_kin_batch,                                                           \
    .capsule_pairs = capsule_pairs_batch,                                                          \
    .section = section_batch,                                                                      \
    .joint_finish = joint_finish_batch,                                                            \
    .contact_linear = contact_linear_batch,                                                        \
    .element_reach = element_reach_batch,                                                          \
    .kick_check = kick_check_batch,                                                                \
    .joint_inputs = joint_inputs_batch,                                                            \
    .segment_setup = segment_setup_batch,                                                          \
    .kick_check_drift = kick_check_drift_batch,                                                    \
    .section_finish = section_finish_batch,                                                        \
  }
