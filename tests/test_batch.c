/* ctest-link: static */
/*
 * The batched kernels (src/simd/) against the per-item kernels they batch
 * (what host.h's public functions run): every variant this CPU can run gives
 * the same bits, for counts that fill no batch, some batches and a tail, and
 * for the lanes a batch hands back to the scalar kernel (kinematic bodies,
 * fast spin, large joint rotations, parallel or point segments, NaN).
 *
 * Long (about 1200 lines) because its one concern is wide: twelve batched
 * operations (simd/simd.h's table), each with its own samples of the
 * special lanes, against the scalar variant; split by operation, the
 * shared harness (every variant, every start and count up to 8, nothing
 * written past a call's rows) would be repeated in each file.
 */
#define _POSIX_C_SOURCE 200809L
#include <unistd.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mini_pile.h"
#include "test_helpers.h"
#include "kernels/section_kernel.h"
#include "tubedem/bend.h"
#include "tubedem/host.h"
#include "simd/simd.h"
#include "random_vectors.h"

enum { NB = 37, NJ = 29, NS = 40, NP = 61 };

static void make(tubedem_body_state *s, tubedem_body_force *f, td_body_inv *m, double h)
{
  uint64_t x = 12345;
  for (int i = 0; i < NB; i++) {
    rnd_unit(&x, s[i].rot, 4);
    for (int c = 0; c < 3; c++) {
      s[i].pos[c] = 0.1 * rnd(&x);
      s[i].vel[c] = 0.01 * rnd(&x);
      s[i].omega[c] = 20.0 * rnd(&x); /* one step turns by ~2e-5 rad */
      f[i].force[c] = 1e-3 * rnd(&x);
      f[i].torque[c] = 1e-6 * rnd(&x);
    }
    double mass = 1e-3 * (1.5 + rnd(&x));
    tubedem_body_mass bm = {mass, 1e-9 * mass, 1e-7 * mass};
    td_body_prepare(&bm, h, &m[i]);
  }
  /* the branches the batch does not render, and the tiny-angle series */
  static const tubedem_body_mass kin = {INFINITY, INFINITY, INFINITY};
  td_body_prepare(&kin, h, &m[3]);
  s[3].omega[0] = 1.0;
  /* a kick would change a kinematic body's -0 (-0 + 0 * f is +0): the
   * batches must leave its lane alone, not only add nothing to it */
  s[3].vel[1] = -0.0;
  f[3].force[1] = 1.0;
  td_body_prepare(&kin, h, &m[4]);
  s[4].omega[0] = s[4].omega[1] = s[4].omega[2] = 0.0;
  s[4].vel[1] = -0.0; /* and the last row of a call of five (avx512's tail) */
  f[4].force[1] = 1.0;
  for (int c = 0; c < 3; c++)
    s[7].omega[c] = 5e4; /* 0.09 rad per step: sin and cos */
  s[11].rot[0] *= 1.001;   /* far from unit: the exact normalisation */
  s[13].vel[1] = NAN;
  s[17].omega[2] = NAN;
  for (int c = 0; c < 3; c++)
    s[19].omega[c] = 1e-3; /* a2 below 1e-8: the first-order series */
  s[23].rot[0] = 1.0;
  s[23].rot[1] = s[23].rot[2] = s[23].rot[3] = 0.0;
  /* one step's rotation of 1e-3 to 5e-3 rad (a^2 between 1e-8 and 1e-4:
   * the longer series, the usual case of a fast body), about the axis too */
  for (int i = 25; i < 33; i++)
    for (int c = 0; c < 3; c++)
      s[i].omega[c] = (1000.0 + 400.0 * (i - 25)) * (c == 2 ? 1.0 : 0.5) * (1.0 + 0.1 * rnd(&x));
}

/* The same bits, except that any NaN equals any NaN: which NaN an
 * operation on NaNs returns depends on the order of its operands in the
 * instruction, which compilers choose freely (a NaN fails the step either
 * way, so only "NaN or not" is the kernels' contract). Compares nbytes of
 * doubles at a and b; skip bytes at the start (a pointer) are compared as
 * bytes. */
static int same_bits(const void *a, const void *b, size_t nbytes, size_t skip)
{
  if (memcmp(a, b, skip) != 0)
    return 0;
  const unsigned char *pa = (const unsigned char *)a + skip, *pb = (const unsigned char *)b + skip;
  for (size_t k = 0; k + sizeof(double) <= nbytes - skip; k += sizeof(double)) {
    double x, y;
    memcpy(&x, pa + k, sizeof x);
    memcpy(&y, pb + k, sizeof y);
    if (memcmp(&x, &y, sizeof x) != 0 && !(isnan(x) && isnan(y)))
      return 0;
  }
  return 1;
}

/* whether n bytes at p all hold the byte c */
static int all_bytes(const void *p, size_t n, unsigned char c)
{
  const unsigned char *q = p;
  for (size_t i = 0; i < n; i++)
    if (q[i] != c)
      return 0;
  return 1;
}

/* contact outputs: seven doubles and the sliding flag */
static int same_contacts(const tubedem_contact_output *a, const tubedem_contact_output *b, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!same_bits(&a[i], &b[i], offsetof(tubedem_contact_output, sliding), 0) || a[i].sliding != b[i].sliding)
      return 0;
  return 1;
}

/*
 * The kernels called on heap copies of exactly the rows they may touch, so
 * that a read or write past the count (a tail's repeated lanes, simd/tail_lanes.inl)
 * is an overflow the sanitizer build reports: the tests below check writes
 * past the count with fill bytes, but a read there lands in the test's own
 * larger arrays. Outputs are copied back.
 */
static void *dup_rows(const void *p, size_t bytes)
{
  void *q = malloc(bytes ? bytes : 1);
  assert_non_null(q);
  if (bytes)
    memcpy(q, p, bytes);
  return q;
}

static void kick_drift_exact(const td_simd_ops *o, const tubedem_body_state *s0, const tubedem_body_force *f0,
                             const td_body_inv *m, double dt, tubedem_body_state *s1, size_t n)
{
  tubedem_body_state *a = dup_rows(s0, n * sizeof *a), *b = dup_rows(s1, n * sizeof *b);
  tubedem_body_force *f = dup_rows(f0, n * sizeof *f);
  td_body_inv *mm = dup_rows(m, n * sizeof *mm);
  o->kick_drift(a, f, mm, dt, b, n);
  memcpy(s1, b, n * sizeof *b);
  free(a), free(b), free(f), free(mm);
}

static size_t kick_check_drift_exact(const td_simd_ops *o, tubedem_body_state *s, const tubedem_body_force *f0,
                                     const td_body_inv *m, double dt, tubedem_body_state *s_next, size_t n)
{
  tubedem_body_state *a = dup_rows(s, n * sizeof *a), *b = dup_rows(s_next, n * sizeof *b);
  tubedem_body_force *f = dup_rows(f0, n * sizeof *f);
  td_body_inv *mm = dup_rows(m, n * sizeof *mm);
  size_t r = o->kick_check_drift(a, f, mm, dt, b, n);
  memcpy(s, a, n * sizeof *a);
  memcpy(s_next, b, n * sizeof *b);
  free(a), free(b), free(f), free(mm);
  return r;
}

/* each kinematics' input pointer made to point into in again */
static void joint_kinematics_exact(const td_simd_ops *o, const tubedem_joint_input *in, size_t n,
                                   tubedem_joint_kinematics *kin)
{
  tubedem_joint_input *a = dup_rows(in, n * sizeof *a);
  tubedem_joint_kinematics *k = dup_rows(kin, n * sizeof *k);
  o->joint_kinematics(a, n, k);
  for (size_t i = 0; i < n; i++)
    if (k[i].input == &a[i])
      k[i].input = &in[i];
  memcpy(kin, k, n * sizeof *k);
  free(a), free(k);
}

static void capsule_pairs_exact(const td_simd_ops *o, const double *ends, const double *r, const uint32_t *ab,
                                size_t n, tubedem_contact_geometry *g)
{
  uint32_t *a = dup_rows(ab, 2 * n * sizeof *a);
  tubedem_contact_geometry *q = dup_rows(g, n * sizeof *q);
  o->capsule_pairs(ends, r, a, n, q);
  memcpy(g, q, n * sizeof *q);
  free(a), free(q);
}

/* state_out == state_in when in_place */
static int section_finish_exact(const td_simd_ops *o, const tubedem_bending_params *p,
                                const tubedem_joint_def *def, int f, size_t n,
                                const tubedem_joint_kinematics *kin, const tubedem_buckling_state *si,
                                tubedem_buckling_state *so, int in_place, tubedem_joint_output *out)
{
  tubedem_joint_kinematics *k = dup_rows(kin, n * sizeof *k);
  tubedem_buckling_state *a = dup_rows(si, n * sizeof *a), *b = in_place ? a : dup_rows(so, n * sizeof *b);
  tubedem_joint_output *q = dup_rows(out, n * sizeof *q);
  int r = o->section_finish(p, NULL, def, f, n, k, a, b, q);
  memcpy(so, b, n * sizeof *b);
  memcpy(out, q, n * sizeof *q);
  free(k), free(a), free(q);
  if (!in_place)
    free(b);
  return r;
}

static void contact_linear_exact(const td_simd_ops *o, const tubedem_contact_params *p, size_t n,
                                 const tubedem_contact_input *in, tubedem_contact_output *out)
{
  tubedem_contact_input *a = dup_rows(in, n * sizeof *a);
  tubedem_contact_output *q = dup_rows(out, n * sizeof *q);
  o->contact_linear(p, n, a, q);
  memcpy(out, q, n * sizeof *q);
  free(a), free(q);
}

/* the variants this CPU runs, scalar first; at least scalar and w2 */
static int variants(const td_simd_ops **v)
{
  int n = 0;
  for (int l = 0; l < TD_ISA_COUNT; l++) {
    const td_simd_ops *o = tubedem_i_simd_variant(l);
    if (o)
      v[n++] = o;
  }
  assert_true(n >= 2);
  assert_string_equal(v[0]->name, "scalar");
  return n;
}

static void test_kick_drift(void **st)
{
  (void)st;
  const double dt = 1e-6;
  tubedem_body_state s0[NB], ref[NB], out[NB];
  tubedem_body_force f0[NB];
  td_body_inv m[NB];
  make(s0, f0, m, 0.5 * dt);
  for (int i = 0; i < NB; i++) {
    td_body_copy(&ref[i], &s0[i]);
    td_body_kick(&ref[i], &f0[i], &m[i]);
    td_body_drift(&ref[i], &m[i], dt);
  }
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  unsigned char fill[sizeof out[0]];
  memset(fill, 0xA5, sizeof fill);
  for (int k = 0; k < nv; k++)
    for (size_t n = 0; n <= NB; n++) {
      memset(out, 0xA5, sizeof out);
      kick_drift_exact(v[k], s0, f0, m, dt, out, n);
      for (size_t i = 0; i < n; i++)
        if (!same_bits(&out[i], &ref[i], sizeof out[i], 0))
          fail_msg("kick_drift %s, n = %zu: body %zu differs from the scalar kernel", v[k]->name, n, i);
      for (size_t i = n; i < NB; i++)
        if (memcmp(&out[i], fill, sizeof fill) != 0)
          fail_msg("kick_drift %s, n = %zu: body %zu written", v[k]->name, n, i);
    }
  /* the cases above really took the scalar branches they stand for */
  assert_true(isnan(ref[13].pos[1]) && isnan(ref[17].omega[2]));
  assert_true(ref[4].rot[0] == s0[4].rot[0] && ref[4].rot[3] == s0[4].rot[3]);
  /* the sample reaches both series of the step's rotation in the lanes */
  int longer = 0, first = 0;
  for (int i = 0; i < NB; i++) {
    double a2 = 0;
    for (int c = 0; c < 3; c++)
      a2 += s0[i].omega[c] * dt * s0[i].omega[c] * dt;
    longer += a2 > 1e-8 && a2 < 1e-4;
    first += a2 < 1e-8;
  }
  assert_true(longer >= 6 && first >= 6);
}

/* rotation by angle about a random axis, as a quaternion */
static void rand_rot(uint64_t *x, double angle, double *q)
{
  double u[3];
  rnd_unit(x, u, 3);
  q[0] = cos(0.5 * angle);
  for (int c = 0; c < 3; c++)
    q[c + 1] = sin(0.5 * angle) * u[c];
}

static void qmul(double *r, const double *a, const double *b)
{
  r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

static void test_joint_kinematics(void **st)
{
  (void)st;
  tubedem_joint_input in[NJ];
  memset(in, 0, sizeof in);
  uint64_t x = 99;
  for (int i = 0; i < NJ; i++) {
    double qa[4], dq[4];
    rand_rot(&x, 3.0 * rnd(&x), qa);
    /* relative rotations from 1e-9 to 0.09 rad (the series), some larger */
    double ang = (i % 7 == 6) ? 0.5 + rnd(&x) : 0.09 * pow(10.0, -4.0 * (0.5 + 0.5 * rnd(&x)));
    rand_rot(&x, ang, dq);
    memcpy(in[i].rot_a, qa, sizeof qa);
    qmul(in[i].rot_b, qa, dq);
    for (int c = 0; c < 3; c++) {
      in[i].pos_a[c] = rnd(&x);
      in[i].pos_b[c] = in[i].pos_a[c] + 1e-3 * rnd(&x);
      in[i].vel_a[c] = rnd(&x);
      in[i].vel_b[c] = rnd(&x);
      in[i].omega_a[c] = 10.0 * rnd(&x);
      in[i].omega_b[c] = 10.0 * rnd(&x);
    }
  }
  /* no relative rotation (alpha = 0), the other sign of the quaternion,
   * a pure twist (alpha = 0, phi_z != 0), NaN, nearly half a turn */
  static const double unit[4] = {1.0, 0.0, 0.0, 0.0};
  memcpy(in[2].rot_a, unit, sizeof unit);
  memcpy(in[2].rot_b, unit, sizeof unit);
  for (int c = 0; c < 4; c++)
    in[5].rot_b[c] = -in[5].rot_b[c];
  {
    double tw[4] = {cos(0.01), 0.0, 0.0, sin(0.01)};
    memcpy(in[8].rot_a, unit, sizeof unit);
    memcpy(in[8].rot_b, tw, sizeof tw);
  }
  in[11].omega_b[1] = NAN;
  in[12].rot_b[0] = NAN;
  {
    /* nearly half a turn: w near 0, atan2 far from its series */
    double dq[4];
    rand_rot(&x, 3.1, dq);
    qmul(in[9].rot_b, in[9].rot_a, dq);
  }

  tubedem_joint_kinematics ref[NJ], out[NJ];
  memset(ref, 0xA5, sizeof ref);
  for (int i = 0; i < NJ; i++)
    tubedem_joint_kinematics_compute(&in[i], &ref[i]);
  assert_true(ref[2].alpha == 0.0 && ref[2].compress_dir[0] == 1.0);
  assert_true(ref[8].alpha == 0.0 && ref[8].rotvec[2] != 0.0);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  unsigned char fill[sizeof out[0]];
  memset(fill, 0xA5, sizeof fill);
  /* starts up to 10: the half turn (joint 9) then lies in every row of a
   * short call, its last among them (avx512's tails repeat the last row) */
  for (int k = 0; k < nv; k++)
    for (size_t o = 0; o <= 10; o++)
      for (size_t n = 0; n + o <= NJ; n++) {
        memset(out, 0xA5, sizeof out);
        joint_kinematics_exact(v[k], &in[o], n, out);
        for (size_t i = 0; i < n; i++)
          if (!same_bits(&out[i], &ref[o + i], sizeof out[i], offsetof(tubedem_joint_kinematics, rotvec)))
            fail_msg("joint_kinematics %s, from %zu, n = %zu: joint %zu differs from the scalar kernel",
                     v[k]->name, o, n, o + i);
        for (size_t i = n; i < NJ; i++)
          if (memcmp(&out[i], fill, sizeof fill) != 0)
            fail_msg("joint_kinematics %s, from %zu, n = %zu: joint %zu written", v[k]->name, o, n, i);
      }
}

static void test_capsule_pairs(void **st)
{
  (void)st;
  double ends[6 * NS], rad[NS];
  uint64_t x = 4242;
  for (int i = 0; i < NS; i++) {
    double c[3], u[3];
    for (int k = 0; k < 3; k++)
      c[k] = 0.03 * rnd(&x);
    rnd_unit(&x, u, 3);
    double h = 0.02 * (1.2 + rnd(&x));
    for (int k = 0; k < 3; k++) {
      ends[6 * i + k] = c[k] - h * u[k];
      ends[6 * i + 3 + k] = c[k] + h * u[k];
    }
    rad[i] = 0.004 * (1.5 + rnd(&x));
  }
  /* 1: parallel to 0; 3: a point; 5: its axis through 4's; 7: NaN */
  for (int k = 0; k < 6; k++)
    ends[6 + k] = ends[k] + (k % 3 == 1 ? 0.005 : 0.0);
  for (int k = 0; k < 3; k++)
    ends[18 + 3 + k] = ends[18 + k];
  for (int k = 0; k < 3; k++) {
    double m4 = 0.5 * (ends[24 + k] + ends[24 + 3 + k]);
    ends[30 + k] = m4 - (ends[30 + 3 + k] - m4);
  }
  ends[42] = NAN;
  uint32_t ab[2 * NP];
  for (int p = 0; p < NP; p++) {
    uint32_t a = (uint32_t)(p % NS), b = (uint32_t)((p * 7 + 3) % NS);
    if (a == b)
      b = (b + 1) % NS;
    ab[2 * p] = a;
    ab[2 * p + 1] = b;
  }
  ab[0] = 0, ab[1] = 1;
  ab[2] = 3, ab[3] = 2;
  ab[4] = 4, ab[5] = 5;
  ab[6] = 7, ab[7] = 6;
  tubedem_contact_geometry ref[NP], out[NP];
  memset(ref, 0xA5, sizeof ref);
  int touching = 0, clamped = 0;
  for (int p = 0; p < NP; p++) {
    uint32_t a = ab[2 * p], b = ab[2 * p + 1];
    tubedem_geometry_capsule_capsule(&ends[6 * a], &ends[6 * a + 3], rad[a], &ends[6 * b],
                                     &ends[6 * b + 3], rad[b], 0.0, &ref[p]);
    touching += ref[p].overlap > 0;
    clamped += ref[p].t == 0.0 || ref[p].t == 1.0;
  }
  /* the sample has contacts, misses and clamped ends */
  assert_true(touching > 5 && touching < NP - 5);
  assert_true(clamped > 5);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  /* from every start up to 8: the special pairs 0 to 3 then lie in every
   * row of a short call (the tails repeat the last row) */
  for (int k = 0; k < nv; k++)
    for (size_t o = 0; o <= 8; o++)
      for (size_t n = 0; n + o <= NP; n++) {
        memset(out, 0xA5, sizeof out);
        capsule_pairs_exact(v[k], ends, rad, &ab[2 * o], n, out);
        for (size_t i = 0; i < n; i++)
          if (!same_bits(&out[i], &ref[o + i], sizeof out[i], 0))
            fail_msg("capsule_pairs %s, from %zu, n = %zu: pair %zu differs from the scalar function", v[k]->name,
                     o, n, o + i);
        if (!all_bytes(&out[n], (NP - n) * sizeof out[0], 0xA5))
          fail_msg("capsule_pairs %s, from %zu, n = %zu: wrote past the count", v[k]->name, o, n);
      }
}

/* kinematics of n joints: 0-7 bent by under 0.04 rad (round, below the
 * test's theta_b, so that every variant's lanes render a whole batch), the
 * rest by up to 0.1 rad, a few by 0.3 (the longer series) and joint 13 by
 * 3 (the library's sine and cosine, where the series would be off by far
 * more than rounding; inside a batch of 4 and of 8, not only in a tail) */
static void make_kin(size_t n, tubedem_joint_input *in, tubedem_joint_kinematics *kin)
{
  uint64_t x = 555;
  memset(in, 0, n * sizeof *in);
  for (size_t i = 0; i < n; i++) {
    double qa[4], dq[4];
    rand_rot(&x, 3.0 * rnd(&x), qa);
    double ang = i < 8 ? 0.02 * (1.0 + rnd(&x)) * (i % 3 == 0 ? 1e-3 : 1.0)
                 : (i % 9 == 8) ? 0.3 : i == 13 ? 3.0 : 0.1 * (0.5 + 0.5 * rnd(&x));
    rand_rot(&x, ang, dq);
    memcpy(in[i].rot_a, qa, sizeof qa);
    qmul(in[i].rot_b, qa, dq);
    for (int c = 0; c < 3; c++) {
      in[i].omega_a[c] = 10.0 * rnd(&x);
      in[i].omega_b[c] = 10.0 * rnd(&x);
    }
    tubedem_joint_kinematics_compute(&in[i], &kin[i]);
  }
}

/* a tube's joint and law for the section tests, and n buckling states with
 * a few joints flattened; theta_b low enough that some joints are past it */
static void section_setup(tubedem_joint_def *def, tubedem_bending_params *p, size_t n,
                          tubedem_buckling_state *sin_)
{
  assert_int_equal(tubedem_joint_def_init(def, sizeof *def), TUBEDEM_OK);
  def->outer_radius = 0.0075;
  def->wall = 0.0006;
  def->segment_length = 0.04;
  assert_int_equal(tubedem_bending_params_init(p, sizeof *p), TUBEDEM_OK);
  p->cb = 3.0;
  p->theta_b = 0.035;
  for (size_t i = 0; i < n; i++) {
    sin_[i].delta = (i % 5 == 4 && i > 8) ? 1e-4 : 0.0;
    sin_[i].dir[0] = 0.6;
    sin_[i].dir[1] = -0.8;
  }
}

/* the kernel's own springs: bit 0 the axial ones, bit 1 the twist */
static void set_springs(tubedem_joint_def *def, int which)
{
  def->k_trans = which & 1 ? 3e6 : 0.0;
  def->c_trans = which & 1 ? 20.0 : 0.0;
  def->k_twist = which & 2 ? 40.0 : 0.0;
  def->c_twist = which & 2 ? 1e-3 : 0.0;
}

/* the joint ends' positions and velocities, for the kernel's own springs */
static void make_translations(size_t n, uint64_t seed, tubedem_joint_input *in)
{
  uint64_t x = seed;
  for (size_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) {
      in[i].pos_a[c] = rnd(&x);
      in[i].pos_b[c] = in[i].pos_a[c] + 1e-4 * rnd(&x);
      in[i].vel_a[c] = rnd(&x);
      in[i].vel_b[c] = rnd(&x);
    }
}

/* the sample holds both kinds: a whole batch of round joints below theta_b
 * and small angles (the lanes' path), and joints beyond */
static void assert_both_paths(const tubedem_joint_kinematics *kin, const tubedem_buckling_state *sin_,
                              size_t n, double theta_b)
{
  int beyond = 0;
  for (size_t i = 0; i < n; i++) {
    if (i < 8)
      assert_true(0.5 * kin[i].alpha < theta_b && sin_[i].delta == 0.0);
    beyond += 0.5 * kin[i].alpha > theta_b;
  }
  assert_true(beyond > 2);
}

static void test_section(void **st)
{
  (void)st;
  enum { N = 23 };
  tubedem_joint_input in[N];
  tubedem_joint_kinematics kin[N];
  make_kin(N, in, kin);
  tubedem_joint_def def;
  tubedem_bending_params p;
  tubedem_buckling_state sin_[N];
  section_setup(&def, &p, N, sin_);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  /* Table 2's; none; a larger one (P = 0.016); P = 4 (the energy by
   * quadrature: the scalar kernel for the whole call) */
  static const double p_ov[4] = {0.0029, 0.0, 2e3, 5e5};
  for (int f = 0; f < 4; f++)
    for (int q = 0; q < 4; q++) {
      p.p_ov = p_ov[q];
      for (size_t n = 0; n <= N; n++) {
        tubedem_joint_output ro[N], oo[N];
        tubedem_buckling_state rs[N], os[N];
        memset(ro, 0, sizeof ro);
        memset(rs, 0xA5, sizeof rs);
        td_section_evaluate(&p, NULL, &def, f, n, kin, sin_, rs, ro);
        for (int k = 1; k < nv; k++) {
          memset(oo, 0, sizeof oo);
          memset(os, 0xA5, sizeof os);
          v[k]->section(&p, &def, f, n, kin, sin_, os, oo);
          if (!same_bits(oo, ro, sizeof oo, 0))
            fail_msg("section %s, features %d, p_ov %g, n = %zu: outputs differ", v[k]->name, f, p_ov[q], n);
          if ((f & TD_SEC_BUCKLE) && !same_bits(os, rs, sizeof os, 0))
            fail_msg("section %s, features %d, p_ov %g, n = %zu: states differ", v[k]->name, f, p_ov[q], n);
        }
        /* the state updated in place (state_out == state_in), as the
         * kernel allows */
        if (f & TD_SEC_BUCKLE) {
          tubedem_buckling_state a[N], b[N];
          memcpy(a, sin_, sizeof a);
          memcpy(b, sin_, sizeof b);
          memset(ro, 0, sizeof ro);
          memset(oo, 0, sizeof oo);
          td_section_evaluate(&p, NULL, &def, f, n, kin, a, a, ro);
          v[nv - 1]->section(&p, &def, f, n, kin, b, b, oo);
          assert_memory_equal(a, b, sizeof a);
          assert_memory_equal(ro, oo, sizeof ro);
        }
      }
    }
  assert_both_paths(kin, sin_, N, p.theta_b);
}

/* joint j straight and at rest (every tube's first state), with torque map
 * entries of both signs, so that the section's torques are zeros of both
 * signs: a sum started at -0 instead of +0 shows */
static void make_straight(tubedem_joint_kinematics *k, double sign)
{
  for (int i = 0; i < 3; i++)
    k->rotvec[i] = k->rotvec_rate[i] = 0.0;
  k->bend[0] = k->bend[1] = k->bend_rate[0] = k->bend_rate[1] = 0.0;
  k->alpha = 0.0;
  k->compress_dir[0] = 1.0;
  k->compress_dir[1] = 0.0;
  /* rows of signs (+ +), (- -), (+ -) in the two columns the section
   * reads, all flipped for sign < 0: whatever the sign of the zero moment,
   * some row's torque is -0 */
  static const double tm[9] = {1.0, 1.1, 1.2, -1.3, -1.4, 1.5, 1.6, -1.7, -1.8};
  for (int i = 0; i < 9; i++)
    k->torque_map[i] = sign * tm[i];
}

/* The section_finish tests' sample: n joints (make_kin) with translations,
 * joints 1 and 2 straight and at rest, the tube and law of section_setup. */
static void section_finish_sample(size_t n, tubedem_joint_input *in, tubedem_joint_kinematics *kin,
                                  tubedem_joint_def *def, tubedem_bending_params *p, tubedem_buckling_state *sin_)
{
  make_kin(n, in, kin);
  make_translations(n, 4242, in);
  make_straight(&kin[1], 1.0);
  make_straight(&kin[2], -1.0);
  section_setup(def, p, n, sin_);
}

/* section_finish (a built-in law and the kernel's springs fused) against
 * the scalar steps it stands for: outputs zeroed, the scalar section, the
 * scalar joint_finish; every variant, the laws' features, the energy in
 * closed form and by quadrature, the kernel's springs on and off, joints the
 * lanes render and joints they hand back, a straight joint at rest, a
 * non-finite input in a rendered batch and in one handed back, every count,
 * nothing written past the count, and the state updated in place. */
static void test_section_finish(void **st)
{
  (void)st;
  enum { N = 23 };
  tubedem_joint_input in[N];
  tubedem_joint_kinematics kin[N];
  tubedem_joint_def def;
  tubedem_bending_params p;
  tubedem_buckling_state sin_[N];
  section_finish_sample(N, in, kin, &def, &p, sin_);
  assert_both_paths(kin, sin_, N, p.theta_b);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  static const double p_ov[4] = {0.0029, 0.0, 2e3, 5e5};
  /* Eq. 11's constants handed in (as a law hands its own) on every other
   * variant, taken by the kernel on the rest: the same bits */
  double pcs2[2];
  td_buckling_phase2_cs(&p, pcs2);
  for (int springs = 0; springs < 5; springs++) {
    /* 4: 18 springs, not a multiple of 4 (the flattened section's
     * joint-by-joint path), with the kernel's springs on */
    def.n_springs = springs < 4 ? 20 : 18;
    set_springs(&def, springs < 4 ? springs : 3);
    for (int f = 0; f < 4; f++)
      for (int q = 0; q < 4; q++)
        for (int bad = 0; bad < 3; bad++) {
          p.p_ov = p_ov[q];
          tubedem_joint_kinematics k2[N];
          memcpy(k2, kin, sizeof k2);
          const size_t at = bad == 1 ? 3 : 10; /* a rendered batch; one handed back */
          if (bad)
            k2[at].bend_rate[1] = INFINITY;
          for (size_t n = 0; n <= N; n++) {
            tubedem_joint_output ro[N], oo[N];
            tubedem_buckling_state rs[N], os[N];
            memset(ro, 0, sizeof ro);
            memset(rs, 0xA5, sizeof rs);
            td_section_evaluate(&p, NULL, &def, f, n, k2, sin_, rs, ro);
            int rf = v[0]->joint_finish(&def, n, k2, ro);
            assert_int_equal(rf, !(bad && n > at));
            for (int k = 0; k < nv; k++) {
              memset(oo, 0xA5, sizeof oo); /* section_finish zeroes what it fills */
              memset(os, 0xA5, sizeof os);
              const double *cs2 = (k % 2) ? NULL : pcs2;
              int of = v[k]->section_finish(&p, cs2, &def, f, n, k2, sin_, os, oo);
              if (of != rf || !same_bits(oo, ro, n * sizeof oo[0], 0))
                fail_msg("section_finish %s, springs %d, features %d, p_ov %g, bad %d, n = %zu: outputs differ",
                         v[k]->name, springs, f, p_ov[q], bad, n);
              if ((f & TD_SEC_BUCKLE) && !same_bits(os, rs, n * sizeof os[0], 0))
                fail_msg("section_finish %s, features %d, n = %zu: states differ", v[k]->name, f, n);
              if (!all_bytes(&oo[n], (N - n) * sizeof oo[0], 0xA5) ||
                  !all_bytes(&os[n], (N - n) * sizeof os[0], 0xA5))
                fail_msg("section_finish %s, features %d, n = %zu: wrote past the count", v[k]->name, f, n);
              if (f & TD_SEC_BUCKLE) {
                /* the state updated in place (state_out == state_in) */
                tubedem_buckling_state b2[N];
                memcpy(b2, sin_, sizeof b2);
                int pf = v[k]->section_finish(&p, cs2, &def, f, n, k2, b2, b2, oo);
                if (pf != rf || !same_bits(oo, ro, n * sizeof oo[0], 0) ||
                    !same_bits(b2, rs, n * sizeof b2[0], 0) ||
                    !same_bits(&b2[n], &sin_[n], (N - n) * sizeof b2[0], 0))
                  fail_msg("section_finish %s, features %d, n = %zu: in place differs", v[k]->name, f, n);
              }
            }
          }
        }
  }
}

/* Calls of 1 to 8 joints from every start, so that each kind of joint of
 * the sample (bent far, past theta_b, flattened, straight, and one
 * flattened but hardly bent, whose stored state alone sends its batch to
 * the general path) lies in every row of a short call: avx512 takes 5 to 7
 * in one batch whose last lanes repeat the last row. Out of place and in
 * place, against the scalar kernel. */
static void test_section_finish_short_calls(void **st)
{
  (void)st;
  enum { N = 23 };
  tubedem_joint_input in[N];
  tubedem_joint_kinematics kin[N];
  tubedem_joint_def def;
  tubedem_bending_params p;
  tubedem_buckling_state sin_[N];
  section_finish_sample(N, in, kin, &def, &p, sin_);
  sin_[3].delta = 1e-4;
  assert_true(0.5 * kin[3].alpha < p.theta_b);
  set_springs(&def, 3);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  for (int f = 2; f < 4; f++)
    for (size_t n = 1; n <= 8; n++)
      for (size_t o = 0; o + n <= N; o++) {
        tubedem_joint_output ro[8], oo[8];
        tubedem_buckling_state rs[8], os[8];
        memset(ro, 0, sizeof ro);
        td_section_evaluate(&p, NULL, &def, f, n, &kin[o], &sin_[o], rs, ro);
        const int rf = v[0]->joint_finish(&def, n, &kin[o], ro);
        for (int k = 1; k < nv; k++) {
          memset(oo, 0xA5, sizeof oo);
          int of = section_finish_exact(v[k], &p, &def, f, n, &kin[o], &sin_[o], os, 0, oo);
          if (of != rf || !same_bits(oo, ro, n * sizeof oo[0], 0) || !same_bits(os, rs, n * sizeof os[0], 0))
            fail_msg("section_finish %s, features %d, from %zu, n = %zu: differs", v[k]->name, f, o, n);
          memcpy(os, &sin_[o], n * sizeof os[0]);
          of = section_finish_exact(v[k], &p, &def, f, n, &kin[o], os, os, 1, oo);
          if (of != rf || !same_bits(oo, ro, n * sizeof oo[0], 0) || !same_bits(os, rs, n * sizeof os[0], 0))
            fail_msg("section_finish %s, features %d, from %zu, n = %zu: in place differs", v[k]->name, f, o, n);
        }
      }
}

/* Through the public kernel: each built-in law (the fused path) against a
 * copy of its type table, which the kernel takes for a user's law (the law,
 * then the kernel's springs), bit for bit on every variant. */
static void test_builtin_law_as_user_law(void **st)
{
  (void)st;
  enum { N = 23 };
  tubedem_joint_input in[N];
  tubedem_joint_kinematics kin[N];
  make_kin(N, in, kin);
  make_translations(N, 777, in);
  /* joint 1 straight and at rest: segments of one orientation, one spin */
  memcpy(in[1].rot_b, in[1].rot_a, sizeof in[1].rot_b);
  memcpy(in[1].omega_b, in[1].omega_a, sizeof in[1].omega_b);
  tubedem_joint_def def;
  tubedem_bending_params p;
  tubedem_buckling_state s0[N];
  section_setup(&def, &p, N, s0);
  set_springs(&def, 3);
  const tubedem_joint_law_type *types[4] = {tubedem_joint_law_type_linear(), tubedem_joint_law_type_ovalisation(),
                                            tubedem_joint_law_type_buckling(), tubedem_joint_law_type_combined()};
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  for (int t = 0; t < 4; t++) {
    tubedem_joint_law_type copy = *types[t];
    tubedem_joint_law *builtin = th_law_make(types[t], &p), *user = th_law_make(&copy, &p);
    for (int k = 0; k < nv; k++) {
      tubedem_i_simd_set(v[k]);
      for (size_t n = 0; n <= N; n += 1) {
        tubedem_joint_output oa[N], ob[N];
        tubedem_buckling_state sa[N], sb[N];
        memset(sa, 0, sizeof sa);
        memset(sb, 0, sizeof sb);
        tubedem_status ra = tubedem_joint_evaluate(builtin, &def, n, in, s0, sa, oa);
        tubedem_status rb = tubedem_joint_evaluate(user, &def, n, in, s0, sb, ob);
        if (ra != rb || !same_bits(oa, ob, n * sizeof oa[0], 0) || !same_bits(sa, sb, n * sizeof sa[0], 0))
          fail_msg("law %s as a user's law, %s, n = %zu: differs", types[t]->name, v[k]->name, n);
      }
    }
    tubedem_i_simd_set(NULL);
    tubedem_joint_law_destroy(builtin);
    tubedem_joint_law_destroy(user);
  }
}

static void test_joint_finish(void **st)
{
  (void)st;
  enum { N = 21 };
  tubedem_joint_input in[N];
  tubedem_joint_kinematics kin[N];
  make_kin(N, in, kin);
  make_translations(N, 8080, in);
  uint64_t x = 8080 + 1;
  tubedem_joint_output base[N];
  double *b = (double *)base;
  for (size_t k = 0; k < N * (sizeof base[0] / sizeof(double)); k++)
    b[k] = rnd(&x); /* what the law added */
  tubedem_joint_def def;
  assert_int_equal(tubedem_joint_def_init(&def, sizeof def), TUBEDEM_OK);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  for (int variant = 0; variant < 4; variant++) {
    set_springs(&def, variant);
    for (int bad = 0; bad < 2; bad++) {
      tubedem_joint_output b0[N];
      memcpy(b0, base, sizeof b0);
      if (bad)
        b0[13].torque_a[1] = INFINITY;
      for (size_t n = 0; n <= N; n++) {
        tubedem_joint_output ro[N], oo[N];
        memcpy(ro, b0, sizeof ro);
        int rf = v[0]->joint_finish(&def, n, kin, ro);
        assert_int_equal(rf, !(bad && n > 13));
        for (int k = 1; k < nv; k++) {
          memcpy(oo, b0, sizeof oo);
          int of = v[k]->joint_finish(&def, n, kin, oo);
          if (of != rf || !same_bits(oo, ro, sizeof oo, 0))
            fail_msg("joint_finish %s, def variant %d, bad %d, n = %zu: differs", v[k]->name, variant, bad, n);
        }
      }
    }
  }
}

static void test_contact_linear(void **st)
{
  (void)st;
  enum { N = 45 };
  tubedem_contact_input in[N];
  uint64_t x = 1212;
  for (int i = 0; i < N; i++) {
    rnd_unit(&x, in[i].normal, 3);
    for (int c = 0; c < 3; c++) {
      in[i].point[c] = rnd(&x);
      in[i].rel_vel[c] = 0.05 * rnd(&x);
    }
    in[i].overlap = 1e-5 * (rnd(&x) + 0.6); /* some apart */
    in[i].radius_a = 0.005;
    in[i].radius_b = 0.004;
    in[i].k_dent_a = 2e6 * (1.5 + rnd(&x));
    in[i].k_dent_b = 2e6 * (1.5 + rnd(&x));
    in[i].c_dent_a = 5.0;
    in[i].c_dent_b = 3.0;
    in[i].mass_a = 1e-3 * (1.5 + rnd(&x));
    in[i].mass_b = 1e-3 * (1.5 + rnd(&x));
  }
  /* a rigid body and a kinematic one; a dent stiffness of 0; no slip; both
   * kinematic; touching exactly; NaN */
  in[1].k_dent_a = INFINITY;
  in[1].mass_a = INFINITY;
  in[2].k_dent_b = 0.0;
  in[3].rel_vel[0] = in[3].rel_vel[1] = in[3].rel_vel[2] = 0.0;
  in[4].mass_a = in[4].mass_b = INFINITY;
  in[5].overlap = 0.0;
  in[6].rel_vel[2] = NAN;
  in[7].overlap = 1e-3; /* deep: sliding */
  for (int c = 0; c < 3; c++)
    in[8].rel_vel[c] = 10.0;
  tubedem_contact_params p;
  assert_int_equal(tubedem_contact_params_init(&p, sizeof p), TUBEDEM_OK);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  int sliding = 0;
  for (int dent = 0; dent < 2; dent++) {
    p.denting = dent;
    tubedem_contact_output ref[N], out[N];
    memset(ref, 0, sizeof ref);
    v[0]->contact_linear(&p, N, in, ref);
    for (int i = 0; i < N; i++)
      sliding += ref[i].sliding;
    /* from every start up to 8, so that each case above lies in every row
     * of a short call (the tails repeat the last row); nothing written
     * past the count */
    for (int k = 1; k < nv; k++)
      for (size_t o = 0; o <= 8; o++)
        for (size_t n = 0; n + o <= N; n++) {
          memset(out, 0xA5, sizeof out);
          contact_linear_exact(v[k], &p, n, &in[o], out);
          if (!same_contacts(out, &ref[o], n))
            fail_msg("contact_linear %s, denting %d, from %zu, n = %zu: outputs differ", v[k]->name, dent, o, n);
          if (!all_bytes(&out[n], (N - n) * sizeof out[0], 0xA5))
            fail_msg("contact_linear %s, denting %d, from %zu, n = %zu: wrote past the count", v[k]->name, dent, o,
                     n);
        }
  }
  assert_true(sliding > 0);
}

static void test_element_reach(void **st)
{
  (void)st;
  enum { N = 27, NE = 7 };
  tubedem_body_state seg[N];
  memset(seg, 0, sizeof seg);
  uint64_t x = 4711;
  for (int i = 0; i < N; i++)
    for (int c = 0; c < 3; c++)
      seg[i].pos[c] = 0.1 * rnd(&x);
  double ec[NE * TD_ER_SIZE];
  memset(ec, 0, sizeof ec);
  for (int e = 0; e < NE; e++) {
    double *c = &ec[e * TD_ER_SIZE];
    rnd_unit(&x, &c[TD_ER_AXIS], 3);
    for (int k = 0; k < 3; k++)
      c[TD_ER_POS + k] = 0.05 * rnd(&x);
    c[TD_ER_SPHERE] = 0.03;
    c[TD_ER_HALF_LENGTH] = 0.02;
    c[TD_ER_RADIUS] = 0.01;
    static const double kinds[NE] = {TD_ER_PLANE, TD_ER_CYLINDER, TD_ER_SPHERE_ONLY, TD_ER_DEAD,
                                     TD_ER_PLANE, TD_ER_CYLINDER, TD_ER_CYLINDER};
    c[TD_ER_KIND] = kinds[e];
  }
  seg[5].pos[1] = NAN;
  const double sreach = 0.025;
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  uint64_t ref[N], out[N], any = 0, all = ~(uint64_t)0;
  v[0]->element_reach(ec, NE, seg, N, sreach, ref);
  for (int i = 0; i < N; i++) {
    any |= ref[i];
    all &= ref[i];
  }
  /* every kind both reaches and misses some segment; the dead one none */
  assert_int_equal(any & 0x77u, 0x77u);
  assert_int_equal(all & 0x77u, 0u);
  assert_int_equal(any & 0x8u, 0u);
  for (int k = 1; k < nv; k++)
    for (size_t n = 0; n <= N; n++) {
      memset(out, 0xA5, sizeof out);
      v[k]->element_reach(ec, NE, seg, n, sreach, out);
      if (memcmp(out, ref, n * sizeof out[0]) != 0)
        fail_msg("element_reach %s, n = %zu: masks differ", v[k]->name, n);
    }
}

static void test_kick_check(void **st)
{
  (void)st;
  tubedem_body_state s0[NB], ref[NB], out[NB];
  tubedem_body_force f0[NB];
  td_body_inv m[NB];
  make(s0, f0, m, 0.5e-6);
  f0[29].torque[0] = INFINITY; /* a force, not the state, non-finite */
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  for (int from = 0; from < 2; from++) {
    /* from 1: starting past the NaN bodies, the infinite torque is first */
    const size_t o = from ? 18 : 0;
    for (size_t n = 0; n + o <= NB; n++) {
      memcpy(ref, s0, sizeof ref);
      size_t rb = v[0]->kick_check(&ref[o], &f0[o], &m[o], n);
      size_t want = from ? (n > 29 - o ? 29 - o : n) : (n > 13 ? 13 : n);
      assert_int_equal(rb, want);
      for (int k = 1; k < nv; k++) {
        memcpy(out, s0, sizeof out);
        size_t b = v[k]->kick_check(&out[o], &f0[o], &m[o], n);
        if (b != rb || !same_bits(out, ref, sizeof out, 0))
          fail_msg("kick_check %s, from %zu, n = %zu: differs (first bad %zu, scalar %zu)", v[k]->name, o, n, b, rb);
      }
    }
  }
  /* short calls with the NaN body 13 in each of their rows */
  for (size_t o = 7; o <= 13; o++)
    for (size_t n = 1; n <= 8 && n + o <= NB; n++) {
      memcpy(ref, s0, sizeof ref);
      size_t rb = v[0]->kick_check(&ref[o], &f0[o], &m[o], n);
      assert_int_equal(rb, 13 - o < n ? 13 - o : n);
      for (int k = 1; k < nv; k++) {
        memcpy(out, s0, sizeof out);
        size_t b = v[k]->kick_check(&out[o], &f0[o], &m[o], n);
        if (b != rb || !same_bits(out, ref, sizeof out, 0))
          fail_msg("kick_check %s, from %zu, n = %zu: differs (first bad %zu, scalar %zu)", v[k]->name, o, n, b, rb);
      }
    }
  /* kinematic bodies were left alone */
  memcpy(ref, s0, sizeof ref);
  v[nv - 1]->kick_check(ref, f0, m, NB);
  assert_memory_equal(&ref[3], &s0[3], sizeof ref[3]);
}

/* The fused kick, check and next drift: the same bits as kick_check then
 * kick_drift of what it left (the scalar kernels), for every count and
 * start, with the rare branches and NaN in the sample. */
static void test_kick_check_drift(void **st)
{
  (void)st;
  const double dt = 1e-6;
  tubedem_body_state s0[NB], ref[NB], out[NB], nref[NB], nout[NB];
  tubedem_body_force f0[NB];
  td_body_inv m[NB];
  make(s0, f0, m, 0.5 * dt);
  f0[29].torque[0] = INFINITY;
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  unsigned char fill[sizeof out[0]];
  memset(fill, 0xA5, sizeof fill);
  /* starts up to 14: the NaN body 13 then lies in every row of a short
   * call (avx512's tails of 5 to 7 take the first bad from their lanes) */
  for (size_t o = 0; o < 15; o++)
    for (size_t n = 0; n + o <= NB; n++) {
      memcpy(ref, s0, sizeof ref);
      size_t rb = v[0]->kick_check(&ref[o], &f0[o], &m[o], n);
      v[0]->kick_drift(&ref[o], &f0[o], &m[o], dt, &nref[o], n);
      for (int k = 0; k < nv; k++) {
        memcpy(out, s0, sizeof out);
        memset(nout, 0xA5, sizeof nout);
        size_t b = kick_check_drift_exact(v[k], &out[o], &f0[o], &m[o], dt, &nout[o], n);
        if (b != rb || !same_bits(out, ref, sizeof out, 0))
          fail_msg("kick_check_drift %s, from %zu, n = %zu: the kick differs (first bad %zu, scalar %zu)",
                   v[k]->name, o, n, b, rb);
        for (size_t i = o; i < o + n; i++)
          if (!same_bits(&nout[i], &nref[i], sizeof nout[i], 0))
            fail_msg("kick_check_drift %s, from %zu, n = %zu: body %zu's drift differs", v[k]->name, o, n, i);
        for (size_t i = 0; i < NB; i++)
          if ((i < o || i >= o + n) && memcmp(&nout[i], fill, sizeof fill) != 0)
            fail_msg("kick_check_drift %s, from %zu, n = %zu: body %zu written", v[k]->name, o, n, i);
      }
    }
  /* the sample holds a kinematic body, which the drift turns (a rigid
   * rotation), and the kick left alone */
  memcpy(out, s0, sizeof out);
  v[nv - 1]->kick_check_drift(out, f0, m, dt, nout, NB);
  assert_memory_equal(&out[3], &s0[3], sizeof out[3]);
  assert_true(nout[3].rot[0] != s0[3].rot[0] || nout[3].rot[1] != s0[3].rot[1]);
}

static void test_joint_inputs(void **st)
{
  (void)st;
  tubedem_body_state s0[NB];
  tubedem_body_force f0[NB];
  td_body_inv m[NB];
  make(s0, f0, m, 0.5e-6);
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  tubedem_joint_input ref[NB], out[NB];
  for (size_t n = 0; n <= NB; n++) {
    memset(ref, 0xA5, sizeof ref);
    v[0]->joint_inputs(s0, n, 0.037, ref);
    for (int k = 1; k < nv; k++) {
      memset(out, 0xA5, sizeof out);
      v[k]->joint_inputs(s0, n, 0.037, out);
      if (!same_bits(out, ref, sizeof out, 0))
        fail_msg("joint_inputs %s, n = %zu: differs", v[k]->name, n);
    }
  }
}

static void test_segment_setup(void **st)
{
  (void)st;
  tubedem_body_state s0[NB];
  tubedem_body_force f0[NB];
  td_body_inv m[NB];
  make(s0, f0, m, 0.5e-6);
  double gmass[NB];
  for (int i = 0; i < NB; i++)
    gmass[i] = 1e-3 * (1.0 + 0.01 * i);
  const double g[3] = {0.1, -0.2, -9.81};
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  tubedem_body_force rf[NB], of[NB];
  double re[6 * NB], oe[6 * NB];
  for (size_t n = 0; n <= NB; n++) {
    memset(rf, 0xA5, sizeof rf);
    memset(re, 0xA5, sizeof re);
    v[0]->segment_setup(s0, n, 0.021, gmass, g, rf, re);
    for (int k = 1; k < nv; k++) {
      memset(of, 0xA5, sizeof of);
      memset(oe, 0xA5, sizeof oe);
      v[k]->segment_setup(s0, n, 0.021, gmass, g, of, oe);
      if (!same_bits(of, rf, sizeof of, 0) || !same_bits(oe, re, sizeof oe, 0))
        fail_msg("segment_setup %s, n = %zu: differs", v[k]->name, n);
    }
  }
}

/* tubedem_joint_evaluate on many joints at once (blocks of 32, batches of
 * every width) against one joint per call: grouping changes nothing */
static void test_joint_evaluate_grouping(void **st)
{
  (void)st;
  enum { N = 70 };
  static tubedem_joint_input in[N];
  static tubedem_joint_kinematics kin[N];
  make_kin(N, in, kin);
  tubedem_joint_def def;
  assert_int_equal(tubedem_joint_def_init(&def, sizeof def), TUBEDEM_OK);
  def.k_trans = 1e6;
  def.c_trans = 5.0;
  def.k_twist = 30.0;
  tubedem_bending_params p;
  assert_int_equal(tubedem_bending_params_init(&p, sizeof p), TUBEDEM_OK);
  p.cb = 2.0;
  tubedem_joint_law *law = th_law_make(tubedem_joint_law_type_combined(), &p);
  static tubedem_buckling_state s0[N], sa[N], sb[N];
  assert_int_equal(tubedem_joint_law_init_states(law, &def, N, s0), TUBEDEM_OK);
  static tubedem_joint_output oa[N], ob[N];
  tubedem_status ra = tubedem_joint_evaluate(law, &def, N, in, s0, sa, oa);
  tubedem_status rb = TUBEDEM_OK;
  for (int i = 0; i < N; i++) {
    tubedem_status r = tubedem_joint_evaluate(law, &def, 1, &in[i], &s0[i], &sb[i], &ob[i]);
    if (r != TUBEDEM_OK)
      rb = r;
  }
  assert_int_equal(ra, rb);
  assert_memory_equal(oa, ob, sizeof oa);
  assert_memory_equal(sa, sb, sizeof sa);
  int flattened = 0;
  for (int i = 0; i < N; i++)
    flattened += sa[i].delta > 0;
  assert_true(flattened > 2 && flattened < N - 30); /* both paths of the section */
  tubedem_joint_law_destroy(law);
}

/* Whole runs on each variant (the choice forced in this process): a small
 * pile with tube-tube and wall contacts, buckled joints and pair-list
 * rebuilds, and an accelerated bending test, give the same bits. */
static void test_runs_identical_across_variants(void **st)
{
  (void)st;
  const td_simd_ops *v[TD_ISA_COUNT];
  int nv = variants(v);
  unsigned char *ref = NULL;
  size_t ref_size = 0;
  tubedem_bend_result rref;
  tubedem_bend_sample bref[64];
  size_t nref = 0;
  for (int k = 0; k < nv; k++) {
    tubedem_i_simd_set(v[k]);
    mini_pile p;
    mini_pile_make(&p, 1, 0.0);
    assert_int_equal(tubedem_world_step(p.world, 1500), TUBEDEM_OK);
    size_t size;
    unsigned char *b = mini_pile_state(p.world, &size);
    assert_true(mini_pile_tube_contacts(p.world) > 0);
    mini_pile_free(&p);

    tubedem_bend_def def;
    assert_int_equal(tubedem_bend_def_init(&def, sizeof def), TUBEDEM_OK);
    assert_int_equal(tubedem_bend_def_table2(&def, 0), TUBEDEM_OK);
    def.rate = 1e-2;
    def.max_travel = 0.008;
    def.tube.inertia_scale = 1000.0;
    tubedem_bend_result res;
    res.struct_size = sizeof res;
    tubedem_bend_sample smp[64];
    size_t ns = 0;
    tubedem_error err;
    assert_int_equal(tubedem_bend_run(&def, smp, 64, &ns, &res, &err), TUBEDEM_OK);
    if (k == 0) {
      ref = b;
      ref_size = size;
      rref = res;
      memcpy(bref, smp, sizeof bref);
      nref = ns;
      assert_true(res.delta[res.n_joints / 2] > 0); /* past buckling */
      continue;
    }
    if (size != ref_size || memcmp(b, ref, size) != 0)
      fail_msg("variant %s: the pile's state differs from the scalar kernels'", v[k]->name);
    if (ns != nref || memcmp(smp, bref, ns * sizeof smp[0]) != 0 ||
        memcmp(res.delta, rref.delta, sizeof res.delta) != 0 || res.peak_force != rref.peak_force ||
        res.steps != rref.steps)
      fail_msg("variant %s: the bending test differs from the scalar kernels'", v[k]->name);
    free(b);
  }
  free(ref);
  tubedem_i_simd_set(NULL);
}

static void test_chosen_is_a_variant(void **st)
{
  (void)st;
  const td_simd_ops *o = tubedem_i_simd();
  assert_non_null(o);
  int found = 0;
  for (int l = 0; l < TD_ISA_COUNT; l++)
    found |= tubedem_i_simd_variant(l) == o;
  assert_true(found);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_kick_drift),
      cmocka_unit_test(test_joint_kinematics),
      cmocka_unit_test(test_capsule_pairs),
      cmocka_unit_test(test_section),
      cmocka_unit_test(test_joint_finish),
      cmocka_unit_test(test_section_finish),
    cmocka_unit_test(test_section_finish_short_calls),
      cmocka_unit_test(test_builtin_law_as_user_law),
      cmocka_unit_test(test_contact_linear),
      cmocka_unit_test(test_element_reach),
      cmocka_unit_test(test_kick_check),
      cmocka_unit_test(test_kick_check_drift),
      cmocka_unit_test(test_joint_inputs),
      cmocka_unit_test(test_segment_setup),
      cmocka_unit_test(test_joint_evaluate_grouping),
      cmocka_unit_test(test_runs_identical_across_variants),
      cmocka_unit_test(test_chosen_is_a_variant),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
