/*
 * Which batched kernel runs: the widest the CPU has, unless TUBEDEM_ISA
 * names another (scalar, w2, avx2, avx512: for benchmarks and tests; every
 * variant gives the same bits, so the choice changes speed only).
 */
#include <stdlib.h>
#include <string.h>

#include "world/batch.h"

static void kick_drift_scalar(const tubedem_body_state *s0, const tubedem_body_force *f0,
                              const td_body_inv *m, double dt, tubedem_body_state *s1, size_t n)
{
  for (size_t i = 0; i < n; i++) {
    tubedem_body_state s;
    td_body_copy(&s, &s0[i]);
    td_body_kick(&s, &f0[i], &m[i]);
    td_body_drift(&s, &m[i], dt);
    td_body_copy(&s1[i], &s);
  }
}

_Static_assert(TD_KICK_DRIFT_VARIANTS == 4, "batch.c: one name per variant");
enum { TD_NVAR = TD_KICK_DRIFT_VARIANTS };
static const char *const variant_names[TD_NVAR] = {"scalar", "w2", "avx2", "avx512"};

static void variants(td_kick_drift_fn *f)
{
  f[0] = kick_drift_scalar;
  f[1] = tubedem_i_kick_drift_w2;
  f[2] = NULL;
  f[3] = NULL;
#if defined(TD_BATCH_X86)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2"))
    f[2] = tubedem_i_kick_drift_avx2;
  if (__builtin_cpu_supports("avx512f"))
    f[3] = tubedem_i_kick_drift_avx512;
#endif
}

td_kick_drift_fn tubedem_i_kick_drift_batch(void)
{
  td_kick_drift_fn f[TD_NVAR];
  variants(f);
  const char *want = getenv("TUBEDEM_ISA");
  if (want)
    for (int i = 0; i < TD_NVAR; i++)
      if (strcmp(want, variant_names[i]) == 0 && f[i])
        return f[i];
  for (int i = TD_NVAR - 1; i > 0; i--)
    if (f[i])
      return f[i];
  return f[0];
}

size_t tubedem_i_kick_drift_variants(const char **names, td_kick_drift_fn *fns)
{
  variants(fns);
  for (int i = 0; i < TD_NVAR; i++)
    names[i] = variant_names[i];
  return TD_NVAR;
}
