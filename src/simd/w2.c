/* Two lanes: the baseline of any 64-bit target (SSE2 on x86-64), with
 * GCC or Clang (CMakeLists.txt defines TD_SIMD_VECTOR). */
#if defined(TD_SIMD_VECTOR)
#define TD_W 2
#include "simd/lanes.h"
#include "simd/simd.h"
#define TD_NARROWER tubedem_i_simd_scalar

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

const td_simd_ops tubedem_i_simd_w2 = {"w2", kick_drift_batch, joint_kin_batch, capsule_pairs_batch,
                                         section_batch, joint_finish_batch,
                                         contact_linear_batch, element_reach_batch,
                                         kick_check_batch, joint_inputs_batch,
                                         segment_setup_batch, kick_check_drift_batch, section_finish_batch};
#else
typedef int tubedem_i_simd_w2_unused; /* ISO C: no empty translation unit */
#endif
