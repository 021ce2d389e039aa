/* bench-link: static */
/*
 * kernel_speed: the step's batched kernels against their per-body form, on
 * the same inputs. Each round times every variant back to back (so a VM's
 * drifting clock hits them alike) and takes its ratio to "scalar"; the
 * figures are medians over the rounds.
 *
 *   build/release/bench/kernel_speed [--rounds N]
 *
 * Prints CSV: kernel, variant, bodies, ns per body, ratio to scalar.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "world/batch.h"

static double rnd(uint64_t *x)
{
  *x = *x * 6364136223846793005ull + 1442695040888963407ull;
  return (double)(*x >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

/* bodies as a pile's: unit orientations, slow turning, small forces */
static void make(size_t n, tubedem_body_state *s, tubedem_body_force *f, td_body_inv *m, double h)
{
  uint64_t x = 777;
  for (size_t i = 0; i < n; i++) {
    double q[4], nn = 0;
    for (int c = 0; c < 4; c++) {
      q[c] = rnd(&x);
      nn += q[c] * q[c];
    }
    nn = sqrt(nn);
    for (int c = 0; c < 4; c++)
      s[i].rot[c] = q[c] / nn;
    for (int c = 0; c < 3; c++) {
      s[i].pos[c] = 0.1 * rnd(&x);
      s[i].vel[c] = 0.01 * rnd(&x);
      s[i].omega[c] = 5.0 * rnd(&x);
      f[i].force[c] = 1e-3 * rnd(&x);
      f[i].torque[c] = 1e-6 * rnd(&x);
    }
    double mass = 1e-3 * (1.5 + rnd(&x));
    tubedem_body_mass bm = {mass, 1e-9 * mass, 1e-7 * mass};
    td_body_prepare(&bm, h, &m[i]);
  }
}

int main(int argc, char **argv)
{
  int rounds = 15;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--rounds") == 0 && i + 1 < argc) {
      rounds = atoi(argv[++i]);
      if (rounds < 1 || rounds > 1000) {
        fprintf(stderr, "kernel_speed: --rounds %s: expected 1 to 1000\n", argv[i]);
        return 2;
      }
    } else {
      fprintf(stderr, "usage: kernel_speed [--rounds N]\n");
      return 2;
    }
  }
  const char *names[TD_KICK_DRIFT_VARIANTS];
  td_kick_drift_fn fns[TD_KICK_DRIFT_VARIANTS];
  size_t nv = tubedem_i_kick_drift_variants(names, fns);
  static const size_t sizes[2] = {7, 7000}; /* a bending test's tube; a 1000-tube pile */
  const double dt = 1e-6;
  printf("kernel,variant,bodies,ns_per_body,ratio_to_scalar\n");
  for (int k = 0; k < 2; k++) {
    size_t n = sizes[k];
    tubedem_body_state *s0 = malloc(n * sizeof *s0), *s1 = malloc(n * sizeof *s1);
    tubedem_body_force *f0 = malloc(n * sizeof *f0);
    td_body_inv *m = malloc(n * sizeof *m);
    double *t = malloc((size_t)rounds * nv * sizeof *t), *r = malloc((size_t)rounds * sizeof *r);
    if (!s0 || !s1 || !f0 || !m || !t || !r) {
      fprintf(stderr, "kernel_speed: out of memory\n");
      return 1;
    }
    make(n, s0, f0, m, 0.5 * dt);
    size_t reps = 2000000 / n;
    for (int q = 0; q < rounds; q++)
      for (size_t v = 0; v < nv; v++) {
        if (!fns[v])
          continue;
        double t0 = now();
        for (size_t j = 0; j < reps; j++)
          fns[v](s0, f0, m, dt, s1, n);
        t[(size_t)q * nv + v] = (now() - t0) / (double)(reps * n);
      }
    for (size_t v = 0; v < nv; v++) {
      if (!fns[v])
        continue;
      for (int q = 0; q < rounds; q++)
        r[q] = t[(size_t)q * nv + v] / t[(size_t)q * nv];
      double ratio = median(r, rounds);
      for (int q = 0; q < rounds; q++)
        r[q] = t[(size_t)q * nv + v];
      printf("kick_drift,%s,%zu,%.2f,%.3f\n", names[v], n, 1e9 * median(r, rounds), ratio);
    }
    free(s0);
    free(s1);
    free(f0);
    free(m);
    free(t);
    free(r);
  }
  return 0;
}
