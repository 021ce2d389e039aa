/* The two-lane variant: the baseline of any 64-bit target (SSE2 on
 * x86-64), with GCC or Clang (CMakeLists.txt defines TD_SIMD_VECTOR).
 * Calls of one item go to the scalar variant. */
#if defined(TD_SIMD_VECTOR)
#define TD_W 2
#define TD_NARROWER tubedem_i_simd_scalar
#include "simd/batches.inl"

const td_simd_ops tubedem_i_simd_w2 = TD_BATCH_OPS("w2");
#else
typedef int tubedem_i_simd_w2_unused; /* ISO C: no empty translation unit */
#endif
