/* ctest-link: static */
/*
 * The batched kick and drift (src/world/batch_impl.h) against the per-body
 * kernels of body_kernels.h (what host.h's tubedem_body_kick/_drift run):
 * every variant this CPU can run gives the same bits, for counts that fill
 * no batch, some batches and a tail, and for the lanes the batch hands back
 * to the scalar kernel (kinematic bodies, fast spin, an orientation far from
 * unit, NaN).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "test_helpers.h"
#include "world/batch.h"

enum { NB = 37 };

/* deterministic uniform in [-1, 1) */
static double rnd(uint64_t *x)
{
  *x = *x * 6364136223846793005ull + 1442695040888963407ull;
  return (double)(*x >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

static void make(tubedem_body_state *s, tubedem_body_force *f, td_body_inv *m, double h)
{
  uint64_t x = 12345;
  for (int i = 0; i < NB; i++) {
    double q[4], n = 0;
    for (int c = 0; c < 4; c++) {
      q[c] = rnd(&x);
      n += q[c] * q[c];
    }
    n = sqrt(n);
    for (int c = 0; c < 4; c++)
      s[i].rot[c] = q[c] / n;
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
  td_body_prepare(&kin, h, &m[4]);
  s[4].omega[0] = s[4].omega[1] = s[4].omega[2] = 0.0;
  for (int c = 0; c < 3; c++)
    s[7].omega[c] = 5e4; /* 0.09 rad per step: sin and cos */
  s[11].rot[0] *= 1.001;   /* far from unit: the exact normalisation */
  s[13].vel[1] = NAN;
  s[17].omega[2] = NAN;
  for (int c = 0; c < 3; c++)
    s[19].omega[c] = 1e-3; /* a2 below 1e-8: the first-order series */
  s[23].rot[0] = 1.0;
  s[23].rot[1] = s[23].rot[2] = s[23].rot[3] = 0.0;
}

static void test_variants_match_scalar(void **st)
{
  (void)st;
  const double dt = 1e-6;
  tubedem_body_state s0[NB], ref[NB], out[NB];
  tubedem_body_force f0[NB];
  td_body_inv m[NB];
  make(s0, f0, m, 0.5 * dt);
  const char *names[TD_KICK_DRIFT_VARIANTS];
  td_kick_drift_fn fns[TD_KICK_DRIFT_VARIANTS];
  size_t nv = tubedem_i_kick_drift_variants(names, fns);
  assert_int_equal(nv, TD_KICK_DRIFT_VARIANTS);
  assert_string_equal(names[0], "scalar");
  for (int i = 0; i < NB; i++) {
    td_body_copy(&ref[i], &s0[i]);
    td_body_kick(&ref[i], &f0[i], &m[i]);
    td_body_drift(&ref[i], &m[i], dt);
  }
  int ran = 0;
  for (size_t v = 0; v < nv; v++) {
    if (!fns[v])
      continue;
    ran++;
    for (size_t n = 0; n <= NB; n++) {
      memset(out, 0xA5, sizeof out);
      fns[v](s0, f0, m, dt, out, n);
      for (size_t i = 0; i < n; i++)
        if (memcmp(&out[i], &ref[i], sizeof out[i]) != 0)
          fail_msg("variant %s, n = %zu: body %zu differs from the scalar kernel", names[v], n, i);
      /* nothing written past n */
      unsigned char fill[sizeof out[0]];
      memset(fill, 0xA5, sizeof fill);
      for (size_t i = n; i < NB; i++)
        if (memcmp(&out[i], fill, sizeof fill) != 0)
          fail_msg("variant %s, n = %zu: body %zu written", names[v], n, i);
    }
  }
  /* the scalar and the two-lane variants run on any CPU */
  assert_true(ran >= 2);
  /* the cases above really took the scalar branches they stand for */
  assert_true(isnan(ref[13].pos[1]) && isnan(ref[17].omega[2]));
  assert_true(ref[4].rot[0] == s0[4].rot[0] && ref[4].rot[3] == s0[4].rot[3]);
}

static void test_chosen_is_a_variant(void **st)
{
  (void)st;
  const char *names[TD_KICK_DRIFT_VARIANTS];
  td_kick_drift_fn fns[TD_KICK_DRIFT_VARIANTS];
  size_t nv = tubedem_i_kick_drift_variants(names, fns);
  td_kick_drift_fn f = tubedem_i_kick_drift_batch();
  int found = 0;
  for (size_t v = 0; v < nv; v++)
    found |= fns[v] == f;
  assert_true(found);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_variants_match_scalar),
      cmocka_unit_test(test_chosen_is_a_variant),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
