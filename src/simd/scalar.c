/*
 * The scalar variant: each operation of simd.h as a loop over its scalar
 * kernel (kernels/), the reference every batched variant is tested against
 * and the fallback where none runs.
 */
#include <string.h>

#include "kernels/body.h"
#include "kernels/capsule.h"
#include "kernels/contact_law.h"
#include "kernels/joint_kin.h"
#include "kernels/reach.h"
#include "kernels/section_kernel.h"
#include "simd/simd.h"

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

static void joint_kinematics_scalar(const tubedem_joint_input *in, size_t n, tubedem_joint_kinematics *kin)
{
  for (size_t i = 0; i < n; i++)
    td_joint_kinematics(&in[i], &kin[i]);
}

static void capsule_pairs_scalar(const double *ends, const double *r, const uint32_t *ab, size_t n,
                                 tubedem_contact_geometry *g)
{
  for (size_t i = 0; i < n; i++) {
    uint32_t a = ab[2 * i], b = ab[2 * i + 1];
    td_capsule_capsule(&ends[6 * a], &ends[6 * a + 3], r[a], &ends[6 * b], &ends[6 * b + 3], r[b], 0.0,
                       &g[i]);
  }
}

static void section_scalar(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                           size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                           void *state_out, tubedem_joint_output *out)
{
  td_section_evaluate(p, NULL, def, features, count, kin, state_in, state_out, out);
}

static int joint_finish_scalar(const tubedem_joint_def *def, size_t n, const tubedem_joint_kinematics *kin,
                               tubedem_joint_output *out)
{
  int finite = 1;
  for (size_t i = 0; i < n; i++)
    finite &= td_joint_finish_one(def, &kin[i], &out[i]);
  return finite;
}

static void contact_linear_scalar(const tubedem_contact_params *p, size_t n, const tubedem_contact_input *in,
                                  tubedem_contact_output *out)
{
  for (size_t i = 0; i < n; i++)
    td_contact_law_one(p, TD_LAW_LINEAR, &in[i], &out[i]);
}

static void element_reach_scalar(const double *ec, size_t ne, const tubedem_body_state *seg, size_t n,
                                 double sreach, uint64_t *mask)
{
  for (size_t i = 0; i < n; i++) {
    uint64_t m = 0;
    for (size_t e = 0; e < ne; e++)
      m |= (uint64_t)td_element_in_reach(&ec[TD_ER_SIZE * e], seg[i].pos, sreach) << e;
    mask[i] = m;
  }
}

static size_t kick_check_scalar(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m,
                                size_t n)
{
  size_t bad = n;
  for (size_t i = 0; i < n; i++) {
    td_body_kick(&s[i], &f[i], &m[i]);
    if (bad == n && !td_body_sane(&s[i], &f[i]))
      bad = i;
  }
  return bad;
}

static void joint_inputs_scalar(const tubedem_body_state *seg, size_t n, double S, tubedem_joint_input *in)
{
  for (size_t j = 0; j + 1 < n; j++)
    td_joint_input(&seg[j], &seg[j + 1], S, &in[j]);
}

static void segment_setup_scalar(const tubedem_body_state *seg, size_t n, double half, const double *gmass,
                                 const double *g, tubedem_body_force *f, double *ends)
{
  for (size_t i = 0; i < n; i++) {
    v3_scale(f[i].force, g, gmass[i]);
    v3_set(f[i].torque, 0, 0, 0);
    td_body_segment_ends(&seg[i], half, &ends[6 * i], &ends[6 * i + 3]);
  }
}

static size_t kick_check_drift_scalar(tubedem_body_state *s, const tubedem_body_force *f,
                                      const td_body_inv *m, double dt, tubedem_body_state *s_next,
                                      size_t n)
{
  size_t bad = kick_check_scalar(s, f, m, n);
  kick_drift_scalar(s, f, m, dt, s_next, n);
  return bad;
}

static int section_finish_scalar(const tubedem_bending_params *p, const double *cs2, const tubedem_joint_def *def,
                                 int features, size_t count, const tubedem_joint_kinematics *kin,
                                 const void *state_in, void *state_out, tubedem_joint_output *out)
{
  if (count > 0)
    memset(out, 0, count * sizeof *out);
  td_section_evaluate(p, cs2, def, features, count, kin, state_in, state_out, out);
  return joint_finish_scalar(def, count, kin, out);
}

const td_simd_ops tubedem_i_simd_scalar = {
    .name = "scalar",
    .kick_drift = kick_drift_scalar,
    .joint_kinematics = joint_kinematics_scalar,
    .capsule_pairs = capsule_pairs_scalar,
    .section = section_scalar,
    .joint_finish = joint_finish_scalar,
    .contact_linear = contact_linear_scalar,
    .element_reach = element_reach_scalar,
    .kick_check = kick_check_scalar,
    .joint_inputs = joint_inputs_scalar,
    .segment_setup = segment_setup_scalar,
    .kick_check_drift = kick_check_drift_scalar,
    .section_finish = section_finish_scalar,
};
