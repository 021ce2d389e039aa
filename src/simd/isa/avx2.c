/* The four-lane variant, compiled with -mavx2 (CMakeLists.txt); used only
 * where the CPU has AVX2 (simd.c). Calls of 3 items go to its tail
 * (avx2_t3, generated from isa/tail.c.in), of 1 or 2 to w2. */
#if defined(TD_BATCH_X86) && defined(__x86_64__)
#if !defined(__AVX2__)
#error "isa/avx2.c needs -mavx2 (CMakeLists.txt)"
#endif
#define TD_W 4
#define TD_NARROWER tubedem_i_simd_w2
#define TD_TAIL_OR_NARROWER(n) ((n) == 3 ? &tubedem_i_simd_avx2_t3 : &TD_NARROWER)
#include "simd/batches.inl"

const td_simd_ops tubedem_i_simd_avx2 = TD_BATCH_OPS("avx2");
#else
typedef int tubedem_i_simd_avx2_unused; /* ISO C: no empty translation unit */
#endif
