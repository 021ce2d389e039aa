/* The eight-lane variant, compiled with -mavx512f (CMakeLists.txt); used
 * only where the CPU has AVX-512F and AVX2 (simd.c). Calls of 5 to 7 items
 * go to its tails (avx512_t5 to _t7, generated from isa/tail.c.in), fewer
 * to avx2. */
#if defined(TD_BATCH_X86) && defined(__x86_64__)
#if !defined(__AVX512F__)
#error "isa/avx512.c needs -mavx512f (CMakeLists.txt)"
#endif
#define TD_W 8
#define TD_NARROWER tubedem_i_simd_avx2
#define TD_TAIL_OR_NARROWER(n) ((n) >= 5 && (n) < 8 ? tubedem_i_simd_avx512_tail[(n) - 5] : &TD_NARROWER)
#include "simd/batches.inl"

const td_simd_ops *const tubedem_i_simd_avx512_tail[3] = {&tubedem_i_simd_avx512_t5, &tubedem_i_simd_avx512_t6,
                                                          &tubedem_i_simd_avx512_t7};

const td_simd_ops tubedem_i_simd_avx512 = TD_BATCH_OPS("avx512");
#else
typedef int tubedem_i_simd_avx512_unused; /* ISO C: no empty translation unit */
#endif
