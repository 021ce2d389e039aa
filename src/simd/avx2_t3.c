/* The four-lane variant's tail of 3 items (simd/tail.h), compiled with -mavx2 (CMakeLists.txt). */
#if defined(TD_BATCH_X86) && defined(__x86_64__)
#if !defined(__AVX2__)
#error "avx2_t3.c needs -mavx2 (CMakeLists.txt)"
#endif
#define TD_TAIL_N 3
#define TD_TAIL_NAME tubedem_i_simd_avx2_t3
#define TD_W 4
#define TD_NARROWER tubedem_i_simd_w2
#define TD_TAIL_VARIANT "avx2"
#include "simd/tail.h"
#else
typedef int tubedem_i_simd_avx2_t3_unused; /* ISO C: no empty translation unit */
#endif
