/* Four lanes, compiled with -mavx2 (CMakeLists.txt); run only where the CPU
 * has AVX2 (batch.c). Without FMA: the same bits as the other variants. */
#if defined(TD_BATCH_X86)
#define TD_W 4
#define TD_NAME tubedem_i_kick_drift_avx2
#include "world/batch_impl.h"
#else
typedef int tubedem_i_batch_avx2_unused; /* ISO C: no empty translation unit */
#endif
