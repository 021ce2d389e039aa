/* Eight lanes, compiled with -mavx512f (CMakeLists.txt); run only where the
 * CPU has AVX-512F (batch.c). */
#if defined(TD_BATCH_X86)
#define TD_W 8
#define TD_NAME tubedem_i_kick_drift_avx512
#include "world/batch_impl.h"
#else
typedef int tubedem_i_batch_avx512_unused; /* ISO C: no empty translation unit */
#endif
