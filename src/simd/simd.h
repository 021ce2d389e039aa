/*
 * Batched kernels: the step's hottest per-item kernels, several items per
 * vector register, in one variant per instruction set. Every variant gives
 * the same bits as the scalar kernel it batches (lanes.inl says how), so
 * which one runs changes the speed only: the CPU's widest, unless the
 * environment variable TUBEDEM_ISA names another ("scalar", "w2", "avx2",
 * "avx512"; for benchmarks and tests; a name this build or CPU lacks is
 * ignored). Internal.
 *
 * The variants (isa/ holds the units; CMakeLists.txt generates the tail
 * units from isa/tail.c.in):
 *
 *   variant  lanes  unit          built with   its tails (items)        below it
 *   scalar   1      scalar.c      -            -                        -
 *   w2       2      isa/w2.c      (baseline)   -                        scalar
 *   avx2     4      isa/avx2.c    -mavx2       avx2_t3 (3)              w2
 *   avx512   8      isa/avx512.c  -mavx512f    avx512_t5 .. _t7 (5-7)   avx2
 *
 * The operations (td_simd_ops below), the scalar kernel each stands for
 * (kernels/), its lane template, and what each variant does with it: L a
 * loop over the scalar kernel, B batches of its lanes, t its tails batch
 * it too (else they hand it to the variant below). A call with fewer items
 * than the variant's lanes goes to its tail for that count where it has
 * one ("tail"), else to the variant below ("below").
 *
 *   operation         scalar kernel               lane template           sc w2 avx2 avx512 short call
 *   kick_drift        td_body_kick, td_body_drift kick_drift_lanes.inl    L  B  B t  B t    tail
 *   kick_check        td_body_kick, _finite       kick_lanes.inl          L  B  B t  B t    tail (the rest)
 *   kick_check_drift  the two above               kick_lanes.inl          L  B  B t  B t    tail
 *   segment_setup     td_body_segment_ends        segment_lanes.inl       L  B  B t  B t    tail
 *   joint_inputs      td_joint_input              joint_input_lanes.inl   L  B  B t  B t    tail
 *   joint_kinematics  td_joint_kinematics         joint_kin_lanes.inl     L  B  B t  B t    tail
 *   section           td_section_evaluate         section_lanes.inl       L  B  B    B      below
 *   joint_finish      td_joint_finish_one         joint_finish_lanes.inl  L  B  B    B      below
 *   section_finish    section, then joint_finish  joint_finish_lanes.inl  L  B  B t  B t    tail
 *   capsule_pairs     td_capsule_capsule          capsule_lanes.inl       L  B  B t  B t    tail
 *   contact_linear    td_contact_law_one          contact_lanes.inl       L  B  B t  B t    tail
 *   element_reach     td_element_in_reach         reach_lanes.inl         L  B  B    B      below
 *
 * batches.inl includes lanes.inl (the lane primitives) and every template
 * for a unit, and fills its table; tail_lanes.inl does the same for a
 * tail. tests/test_batch.c compares every variant and tail against the
 * scalar one, bit for bit, for every count up to 8.
 */
#ifndef TUBEDEM_SIMD_H
#define TUBEDEM_SIMD_H

#include <stddef.h>
#include <stdint.h>

#include "tubedem/contact_model.h"
#include "tubedem/joint_law.h"
#include "kernels/body.h"
#include "kernels/reach.h"

enum { TD_ISA_SCALAR, TD_ISA_W2, TD_ISA_AVX2, TD_ISA_AVX512, TD_ISA_COUNT };

typedef struct td_simd_ops {
  const char *name;
  /* First half kick and drift: s1[i] is what td_body_kick then
   * td_body_drift make of s0[i] with f0[i] and m[i]. s1 must not overlap s0. */
  void (*kick_drift)(const tubedem_body_state *s0, const tubedem_body_force *f0,
                     const td_body_inv *m, double dt, tubedem_body_state *s1, size_t n);
  /* kin[i] as td_joint_kinematics(&in[i], &kin[i]) (kernels/joint_kin.h). */
  void (*joint_kinematics)(const tubedem_joint_input *in, size_t n, tubedem_joint_kinematics *kin);
  /* Capsule pairs: g[i] as td_capsule_capsule (kernels/capsule.h) writes it for
   * segments a = ab[2 i], b = ab[2 i + 1] (ends at ends + 6 a and + 6 a + 3,
   * radius r[a]), margin 0. */
  void (*capsule_pairs)(const double *ends, const double *r, const uint32_t *ab, size_t n,
                        tubedem_contact_geometry *g);
  /* The built-in laws' kernel: as td_section_evaluate with cs2 NULL
   * (kernels/section_kernel.h). */
  void (*section)(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                  size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                  void *state_out, tubedem_joint_output *out);
  /* After the law: td_joint_finish_one (kernels/joint_kin.h) for each joint;
   * returns 0 if any output is not finite. */
  int (*joint_finish)(const tubedem_joint_def *def, size_t n, const tubedem_joint_kinematics *kin,
                      tubedem_joint_output *out);
  /* The built-in "linear" contact law's evaluate (contact/laws.c): as
   * td_contact_law_one (kernels/contact_law.h) with TD_LAW_LINEAR for each.
   * in and out must not overlap. */
  void (*contact_linear)(const tubedem_contact_params *p, size_t n, const tubedem_contact_input *in,
                         tubedem_contact_output *out);
  /* Which of elements 0..ne-1 (ne <= 64; ec: TD_ER_SIZE doubles each) can
   * reach segments 0..n-1 of seg, every point of each within sreach of its
   * centre: bit e of mask[i] for element e and segment i. Conservative (a
   * clear bit is never a contact); the same bits from every variant. */
  void (*element_reach)(const double *ec, size_t ne, const tubedem_body_state *seg, size_t n,
                        double sreach, uint64_t *mask);
  /* The second half kick, td_body_kick(&s[i], &f[i], &m[i]) in place for
   * each body; returns the first i whose state (after the kick) or force
   * holds a non-finite value, or n. */
  size_t (*kick_check)(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m, size_t n);
  /* td_joint_input(&seg[j], &seg[j + 1], S, &in[j]) for the n - 1 joints
   * of a tube of n segments (n >= 1). */
  void (*joint_inputs)(const tubedem_body_state *seg, size_t n, double S, tubedem_joint_input *in);
  /* For segments 0..n-1: f[i].force = g gmass[i] (v3_scale), f[i].torque =
   * 0, and td_body_segment_ends(&seg[i], half, ends + 6 i, ends + 6 i + 3). */
  void (*segment_setup)(const tubedem_body_state *seg, size_t n, double half, const double *gmass,
                        const double *g, tubedem_body_force *f, double *ends);
  /* kick_check, then kick_drift of what it leaves: s[i] kicked in place (a
   * step's second half kick) and s_next[i] what kick_drift makes of that
   * s[i] with the same f[i] (the next step's first half kick and drift,
   * done ahead: its forces at its start are these). Returns as kick_check.
   * s_next must not overlap s. */
  size_t (*kick_check_drift)(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m,
                             double dt, tubedem_body_state *s_next, size_t n);
  /* A built-in law and the kernel's own springs: out zeroed, then section,
   * then joint_finish (what evaluate_with in core/joint.c does for any
   * law), fused where the section renders a batch; returns as
   * joint_finish. cs2: td_buckling_phase2_cs of p (kernels/section_kernel.h),
   * or NULL to have it taken when needed. */
  int (*section_finish)(const tubedem_bending_params *p, const double *cs2, const tubedem_joint_def *def,
                        int features, size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                        void *state_out, tubedem_joint_output *out);
} td_simd_ops;

/* The variant in use (read once per process from the CPU and TUBEDEM_ISA;
 * safe to call from any thread). Never NULL. */
const td_simd_ops *tubedem_i_simd(void);

/* Make ops the variant in use (NULL: choose again), for tests that compare
 * whole runs on each variant in one process; call it only while no kernel runs. */
void tubedem_i_simd_set(const td_simd_ops *ops);

/* Variant `level` (TD_ISA_*), or NULL where this build or CPU lacks it; for
 * the tests and benchmarks. */
const td_simd_ops *tubedem_i_simd_variant(int level);

/* The variants' tables (scalar.c, isa/w2.c, isa/avx2.c, isa/avx512.c), as
 * in the table at the top. */
extern const td_simd_ops tubedem_i_simd_scalar;
#if defined(TD_SIMD_VECTOR)
extern const td_simd_ops tubedem_i_simd_w2;
#endif
#if defined(TD_BATCH_X86) && defined(__x86_64__)
extern const td_simd_ops tubedem_i_simd_avx2;
extern const td_simd_ops tubedem_i_simd_avx512;
/* The wide variant's tails, for exactly 5, 6 and 7 items (tail_lanes.inl
 * with lanes.inl's TD_TAIL_N, generated from isa/tail.c.in): what avx512
 * hands those counts to. Only the entries the batches hand on are batched
 * there; the rest forward to avx2. */
extern const td_simd_ops tubedem_i_simd_avx512_t5, tubedem_i_simd_avx512_t6, tubedem_i_simd_avx512_t7;
extern const td_simd_ops *const tubedem_i_simd_avx512_tail[3];
/* the same for avx2 and 3 items */
extern const td_simd_ops tubedem_i_simd_avx2_t3;
#endif

#endif
