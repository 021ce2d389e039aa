/*
 * Batched kernels: the step's hottest per-item kernels, several items per
 * vector register, in one variant per instruction set. Every variant gives
 * the same bits as the scalar kernel it batches (simd/lanes.h says how), so
 * which one runs changes the speed only: the CPU's widest, unless the
 * environment variable TUBEDEM_ISA names another ("scalar", "w2", "avx2",
 * "avx512"; for benchmarks and tests). Internal.
 */
#ifndef TUBEDEM_SIMD_H
#define TUBEDEM_SIMD_H

#include <stddef.h>
#include <stdint.h>

#include "tubedem/contact_model.h"
#include "tubedem/joint_law.h"
#include "world/body_kernels.h"

enum { TD_ISA_SCALAR, TD_ISA_W2, TD_ISA_AVX2, TD_ISA_AVX512, TD_ISA_COUNT };

typedef struct td_simd_ops {
  const char *name;
  /* First half kick and drift: s1[i] is what td_body_kick then
   * td_body_drift make of s0[i] with f0[i] and m[i]. s1 must not overlap s0. */
  void (*kick_drift)(const tubedem_body_state *s0, const tubedem_body_force *f0,
                     const td_body_inv *m, double dt, tubedem_body_state *s1, size_t n);
  /* kin[i] as tubedem_joint_kinematics_compute(&in[i], &kin[i]). */
  void (*joint_kinematics)(const tubedem_joint_input *in, size_t n, tubedem_joint_kinematics *kin);
  /* Capsule pairs: g[i] as tubedem_geometry_capsule_capsule writes it for
   * segments a = ab[2 i], b = ab[2 i + 1] (ends at ends + 6 a and + 6 a + 3,
   * radius r[a]), margin 0. */
  void (*capsule_pairs)(const double *ends, const double *r, const uint32_t *ab, size_t n,
                        tubedem_contact_geometry *g);
  /* The built-in laws' kernel: as tubedem_i_section_evaluate_scalar
   * (laws/section.h). */
  void (*section)(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                  size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                  void *state_out, tubedem_joint_output *out);
  /* After the law: td_joint_finish_one (core/joint_kin.h) for each joint;
   * returns 0 if any output is not finite. */
  int (*joint_finish)(const tubedem_joint_def *def, size_t n, const tubedem_joint_kinematics *kin,
                      tubedem_joint_output *out);
  /* The built-in "linear" contact law's evaluate (contact/laws.c): as
   * tubedem_i_contact_linear_scalar. in and out must not overlap. */
  void (*contact_linear)(const tubedem_contact_params *p, size_t n, const tubedem_contact_input *in,
                         tubedem_contact_output *out);
} td_simd_ops;

/* contact/laws.c's linear law, contact by contact */
void tubedem_i_contact_linear_scalar(const tubedem_contact_params *p, size_t n,
                                     const tubedem_contact_input *in, tubedem_contact_output *out);

/* The variant in use (read once per process from the CPU and TUBEDEM_ISA;
 * safe to call from any thread). Never NULL. */
const td_simd_ops *tubedem_i_simd(void);

/* Variant `level` (TD_ISA_*), or NULL where this build or CPU lacks it; for
 * the tests and benchmarks. */
const td_simd_ops *tubedem_i_simd_variant(int level);

/* The variants' tables (simd.c, w2.c, avx2.c, avx512.c). Each hands a call
 * with fewer items than its lanes to the next narrower one. */
extern const td_simd_ops tubedem_i_simd_scalar;
extern const td_simd_ops tubedem_i_simd_w2;
#if defined(TD_BATCH_X86)
extern const td_simd_ops tubedem_i_simd_avx2;
extern const td_simd_ops tubedem_i_simd_avx512;
#endif

#endif
