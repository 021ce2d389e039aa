/*
 * Which variant of the batched kernels runs (simd.h): the CPU's widest,
 * unless TUBEDEM_ISA names another.
 */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "simd/simd.h"

const td_simd_ops *tubedem_i_simd_variant(int level)
{
  switch (level) {
  case TD_ISA_SCALAR:
    return &tubedem_i_simd_scalar;
#if defined(TD_SIMD_VECTOR)
  case TD_ISA_W2:
    return &tubedem_i_simd_w2;
#endif
#if defined(TD_BATCH_X86) && defined(__x86_64__)
  case TD_ISA_AVX2:
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") ? &tubedem_i_simd_avx2 : NULL;
  case TD_ISA_AVX512:
    __builtin_cpu_init();
    /* it hands calls of 5 to 7 items to its tails (avx512_t5 ..), under 5 to AVX2 */
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2") ? &tubedem_i_simd_avx512
                                                                              : NULL;
#endif
  default:
    return NULL;
  }
}

static const td_simd_ops *choose(void)
{
  const char *want = getenv("TUBEDEM_ISA");
  if (want)
    for (int l = 0; l < TD_ISA_COUNT; l++) {
      const td_simd_ops *o = tubedem_i_simd_variant(l);
      if (o && strcmp(want, o->name) == 0)
        return o;
    }
  for (int l = TD_ISA_COUNT - 1; l > 0; l--) {
    const td_simd_ops *o = tubedem_i_simd_variant(l);
    if (o)
      return o;
  }
  return &tubedem_i_simd_scalar;
}

/* Every thread that finds it unset computes the same answer, so a race
 * only repeats the work. */
static _Atomic(const td_simd_ops *) chosen;

void tubedem_i_simd_set(const td_simd_ops *ops)
{
  atomic_store_explicit(&chosen, ops, memory_order_release);
}

const td_simd_ops *tubedem_i_simd(void)
{
  const td_simd_ops *o = atomic_load_explicit(&chosen, memory_order_acquire);
  if (!o) {
    o = choose();
    atomic_store_explicit(&chosen, o, memory_order_release);
  }
  return o;
}
