/*
 * tests/random_vectors.h - deterministic random numbers and unit vectors for
 * the batched kernels' test (tests/test_batch.c) and benchmark
 * (bench/kernel_speed.c): both draw the same kinds of samples. Header-only,
 * static functions, no test framework.
 */
#ifndef TUBEDEM_TEST_RANDOM_VECTORS_H
#define TUBEDEM_TEST_RANDOM_VECTORS_H

#include <math.h>
#include <stdint.h>

/* deterministic uniform in [-1, 1) (a 64-bit LCG's top 53 bits) */
static inline double rnd(uint64_t *x)
{
  *x = *x * 6364136223846793005ull + 1442695040888963407ull;
  return (double)(*x >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

/* a random unit vector of n components (3, or 4 for a quaternion) */
static inline void rnd_unit(uint64_t *x, double *v, int n)
{
  double l = 0;
  for (int c = 0; c < n; c++) {
    v[c] = rnd(x);
    l += v[c] * v[c];
  }
  l = sqrt(l);
  for (int c = 0; c < n; c++)
    v[c] /= l;
}

#endif
