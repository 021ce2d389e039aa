/* Eight lanes, compiled with -mavx512f (CMakeLists.txt); used only where the CPU has AVX-512F (simd.c). */
#if defined(TD_BATCH_X86) && defined(__x86_64__)
#if !defined(__AVX512F__)
#error "avx512.c needs -mavx512f (CMakeLists.txt)"
#endif
#define TD_W 8
#include "simd/simd.h"
#define TD_NARROWER tubedem_i_simd_avx2
/* 5 to 7 items: one batch of eight lanes (avx512_t5.c .. _t7.c, simd/tail.h); others: AVX2's */
#define TD_TAIL_OR_NARROWER(n) ((n) >= 5 && (n) < 8 ? tubedem_i_simd_avx512_tail[(n) - 5] : &TD_NARROWER)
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

const td_simd_ops *const tubedem_i_simd_avx512_tail[3] = {&tubedem_i_simd_avx512_t5, &tubedem_i_simd_avx512_t6,
                                                          &tubedem_i_simd_avx512_t7};

const td_simd_ops tubedem_i_simd_avx512 = {"avx512", kick_drift_batch, joint_kin_batch, capsule_pairs_batch,
                                         section_batch, joint_finish_batch,
                                         contact_linear_batch, element_reach_batch,
                                         kick_check_batch, joint_inputs_batch,
                                         segment_setup_batch, kick_check_drift_batch, section_finish_batch};
#else
typedef int tubedem_i_simd_avx512_unused; /* ISO C: no empty translation unit */
#endif
