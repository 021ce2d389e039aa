/*
 * Batched kernels of the world's step: the same arithmetic as the per-body
 * kernels of body_kernels.h, several bodies per vector register. Internal.
 */
#ifndef TUBEDEM_WORLD_BATCH_H
#define TUBEDEM_WORLD_BATCH_H

#include <stddef.h>

#include "world/body_kernels.h"

/* First half kick and drift of bodies 0..n-1: s1[i] is what td_body_kick
 * then td_body_drift make of s0[i] with f0[i] and m[i] (bit for bit).
 * s1 must not overlap s0. */
typedef void (*td_kick_drift_fn)(const tubedem_body_state *s0, const tubedem_body_force *f0,
                                 const td_body_inv *m, double dt, tubedem_body_state *s1, size_t n);

/* The widest variant this CPU runs (chosen once, thread-safe). */
td_kick_drift_fn tubedem_i_kick_drift_batch(void);

/* Every variant, for the tests and benchmarks: fills names[] and fns[]
 * (TD_KICK_DRIFT_VARIANTS entries each, "scalar" first: the per-body kernels
 * in a loop); a variant this CPU cannot run gets a NULL function. */
enum { TD_KICK_DRIFT_VARIANTS = 4 };
size_t tubedem_i_kick_drift_variants(const char **names, td_kick_drift_fn *fns);

/* One per instruction set (batch_*.c). */
void tubedem_i_kick_drift_w2(const tubedem_body_state *, const tubedem_body_force *, const td_body_inv *,
                             double, tubedem_body_state *, size_t);
#if defined(TD_BATCH_X86)
void tubedem_i_kick_drift_avx2(const tubedem_body_state *, const tubedem_body_force *,
                               const td_body_inv *, double, tubedem_body_state *, size_t);
void tubedem_i_kick_drift_avx512(const tubedem_body_state *, const tubedem_body_force *,
                                 const td_body_inv *, double, tubedem_body_state *, size_t);
#endif

#endif
