/* Two lanes: the baseline of any 64-bit target (SSE2 on x86-64). */
#define TD_W 2
#define TD_NAME tubedem_i_kick_drift_w2
#include "world/batch_impl.h"
