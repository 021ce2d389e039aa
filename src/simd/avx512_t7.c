/* The wide variant's tail of 7 items (simd/tail.h), compiled with -mavx512f (CMakeLists.txt). */
#if defined(TD_BATCH_X86) && defined(__x86_64__)
#if !defined(__AVX512F__)
#error "avx512_t7.c needs -mavx512f (CMakeLists.txt)"
#endif
#define TD_TAIL_N 7
#define TD_TAIL_NAME tubedem_i_simd_avx512_t7
#define TD_W 8
#define TD_NARROWER tubedem_i_simd_avx2
#define TD_TAIL_VARIANT "avx512"
#include "simd/tail.h"
#else
typedef int tubedem_i_simd_avx512_t7_unused; /* ISO C: no empty translation unit */
#endif
