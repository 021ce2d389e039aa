/* bench-link: static */
/*
 * kernel_speed: the step's batched kernels against their per-body form, on
 * the same inputs. Each round times every variant back to back (so a VM's
 * drifting clock hits them alike) and takes its ratio to "scalar"; the
 * figures are medians over the rounds.
 *
 *   build/release/bench/kernel_speed [--rounds N]
 *
 * Prints CSV: kernel, variant, items, ns per item, ratio to scalar. Items:
 * bodies (kick_drift), joints (joint_kinematics), segment pairs
 * (capsule_pairs); 7 is a bending test's tube, 7000 a 1000-tube pile.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "simd/simd.h"
#include "../tests/random_vectors.h"

/* bodies as a pile's: unit orientations, slow turning, small forces */
static void make(size_t n, tubedem_body_state *s, tubedem_body_force *f, td_body_inv *m, double h)
{
  uint64_t x = 777;
  for (size_t i = 0; i < n; i++) {
    rnd_unit(&x, s[i].rot, 4);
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

/* joints between chained bodies: small relative rotations, as in a pile */
static void make_joints(size_t n, tubedem_joint_input *in)
{
  uint64_t x = 31337;
  memset(in, 0, n * sizeof *in);
  for (size_t i = 0; i < n; i++) {
    rnd_unit(&x, in[i].rot_a, 4);
    double d[3] = {0.02 * rnd(&x), 0.02 * rnd(&x), 0.002 * rnd(&x)};
    const double *a = in[i].rot_a;
    /* rot_b = rot_a * (1, d/2), normalised */
    double b[4] = {a[0] - 0.5 * (a[1] * d[0] + a[2] * d[1] + a[3] * d[2]),
                   a[1] + 0.5 * (a[0] * d[0] + a[2] * d[2] - a[3] * d[1]),
                   a[2] + 0.5 * (a[0] * d[1] - a[1] * d[2] + a[3] * d[0]),
                   a[3] + 0.5 * (a[0] * d[2] + a[1] * d[1] - a[2] * d[0])};
    double nn = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3]);
    for (int c = 0; c < 4; c++)
      in[i].rot_b[c] = b[c] / nn;
    for (int c = 0; c < 3; c++) {
      in[i].omega_a[c] = 5.0 * rnd(&x);
      in[i].omega_b[c] = 5.0 * rnd(&x);
    }
  }
}

/* segments of a loose pile and pairs of neighbours in index order */
static void make_capsules(size_t n, double *ends, double *rad, uint32_t *ab)
{
  uint64_t x = 2718;
  for (size_t i = 0; i < n; i++) {
    double u[3];
    rnd_unit(&x, u, 3);
    for (int k = 0; k < 3; k++) {
      double c = (k == 0 ? 0.01 * (double)i : 0.0) + 0.01 * rnd(&x);
      ends[6 * i + k] = c - 0.02 * u[k];
      ends[6 * i + 3 + k] = c + 0.02 * u[k];
    }
    rad[i] = 0.005;
  }
  for (size_t p = 0; p < n; p++) {
    ab[2 * p] = (uint32_t)p;
    ab[2 * p + 1] = (uint32_t)((p + 1 + p % 3) % n);
  }
}

enum { K_KICK, K_JOINT, K_CAPS, K_COUNT };
static const char *const kname[K_COUNT] = {"kick_drift", "joint_kinematics", "capsule_pairs"};

typedef struct inputs {
  size_t n;
  tubedem_body_state *s0, *s1;
  tubedem_body_force *f0;
  td_body_inv *m;
  tubedem_joint_input *jin;
  tubedem_joint_kinematics *kin;
  double *ends, *rad;
  uint32_t *ab;
  tubedem_contact_geometry *geo;
} inputs;

static void run(const td_simd_ops *o, int k, const inputs *in)
{
  switch (k) {
  case K_KICK:
    o->kick_drift(in->s0, in->f0, in->m, 1e-6, in->s1, in->n);
    break;
  case K_JOINT:
    /* in blocks of 32, as tubedem_joint_evaluate calls it */
    for (size_t i = 0; i < in->n; i += 32)
      o->joint_kinematics(&in->jin[i], in->n - i < 32 ? in->n - i : 32, &in->kin[i]);
    break;
  default:
    for (size_t i = 0; i < in->n; i += 64)
      o->capsule_pairs(in->ends, in->rad, &in->ab[2 * i], in->n - i < 64 ? in->n - i : 64, &in->geo[i]);
    break;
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
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = 0;
  for (int l = 0; l < TD_ISA_COUNT; l++)
    if (tubedem_i_simd_variant(l))
      v[nv++] = tubedem_i_simd_variant(l);
  printf("# kernel_speed: variants this CPU runs:");
  for (int k = 0; k < nv; k++)
    printf(" %s", v[k]->name);
  printf("; in use: %s; median of %d rounds\n", tubedem_i_simd()->name, rounds);
  printf("kernel,variant,items,ns_per_item,ratio_to_scalar\n");
  static const size_t sizes[2] = {7, 7000};
  for (int z = 0; z < 2; z++) {
    inputs in;
    size_t n = in.n = sizes[z];
    in.s0 = malloc(n * sizeof *in.s0);
    in.s1 = malloc(n * sizeof *in.s1);
    in.f0 = malloc(n * sizeof *in.f0);
    in.m = malloc(n * sizeof *in.m);
    in.jin = malloc(n * sizeof *in.jin);
    in.kin = malloc(n * sizeof *in.kin);
    in.ends = malloc(6 * n * sizeof *in.ends);
    in.rad = malloc(n * sizeof *in.rad);
    in.ab = malloc(2 * n * sizeof *in.ab);
    in.geo = malloc(n * sizeof *in.geo);
    double *t = malloc((size_t)rounds * (size_t)nv * sizeof *t), *r = malloc((size_t)rounds * sizeof *r);
    if (!in.s0 || !in.s1 || !in.f0 || !in.m || !in.jin || !in.kin || !in.ends || !in.rad || !in.ab ||
        !in.geo || !t || !r) {
      fprintf(stderr, "kernel_speed: out of memory\n");
      return 1;
    }
    make(n, in.s0, in.f0, in.m, 0.5e-6);
    make_joints(n, in.jin);
    make_capsules(n, in.ends, in.rad, in.ab);
    size_t reps = 2000000 / n;
    for (int k = 0; k < K_COUNT; k++) {
      for (int q = 0; q < rounds; q++)
        for (int j = 0; j < nv; j++) {
          double t0 = now();
          for (size_t rep = 0; rep < reps; rep++)
            run(v[j], k, &in);
          t[q * nv + j] = (now() - t0) / (double)(reps * n);
        }
      for (int j = 0; j < nv; j++) {
        for (int q = 0; q < rounds; q++)
          r[q] = t[q * nv + j] / t[q * nv];
        double ratio = median(r, rounds);
        for (int q = 0; q < rounds; q++)
          r[q] = t[q * nv + j];
        printf("%s,%s,%zu,%.2f,%.3f\n", kname[k], v[j]->name, n, 1e9 * median(r, rounds), ratio);
      }
    }
    free(in.s0), free(in.s1), free(in.f0), free(in.m), free(in.jin), free(in.kin);
    free(in.ends), free(in.rad), free(in.ab), free(in.geo), free(t), free(r);
  }
  return 0;
}
