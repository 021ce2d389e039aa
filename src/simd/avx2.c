/* Four lanes, compiled with -mavx2 (CMakeLists.txt); used only where the CPU has AVX2 (simd.c). */
#if defined(TD_BATCH_X86) && defined(__x86_64__)
#if !defined(__AVX2__)
#error "avx2.c needs -mavx2 (CMakeLists.txt)"
#endif
#define TD_W 4
#include "simd/simd.h"
#define TD_NARROWER tubedem_i_simd_w2
/* 3 items: one batch of four (avx2_t3.c, simd/tail.h); fewer: SSE2's */
#define TD_TAIL_OR_NARROWER(n) ((n) == 3 ? &tubedem_i_simd_avx2_t3 : &TD_NARROWER)
#include "simd/lanes.h"

#include "simd/capsule.h"
#include "simd/contact.h"
#include "simd/joint_kin.h"
#include "simd/kick_drift.h"
#include "simd/kick.h"
#include "simd/reach.h"
#include "simd/section.h"
#include "simd/segment.h"
#include "simd/joint_finish.h"
#include "simd/joint_input.h"

const td_simd_ops tubedem_i_simd_avx2 = {"avx2", kick_drift_batch, joint_kin_batch, capsule_pairs_batch,
                                         section_batch, joint_finish_batch,
                                         contact_linear_batch, element_reach_batch,
                                         kick_check_batch, joint_inputs_batch,
                                         segment_setup_batch, kick_check_drift_batch, section_finish_batch};
#else
typedef int tubedem_i_simd_avx2_unused; /* ISO C: no empty translation unit */
#endif
