/*
 * The spring section of a joint, shared by the four built-in laws.
 *
 * N springs sit at radius r and body angles 2 pi i / N. Bent by beta, spring
 * i at reconfigured position q_i (relative to the pivot) deforms by
 * d_i = beta . (z x q_i) (compression positive) and pushes back with
 * kb d_i + cb d_i'. The generalised moment is m = kb A beta + cb A beta',
 * A = sum (z x q_i)(z x q_i)^T, the springs' second-moment tensor.
 *
 * Reconfiguration (Sec. 2.1-2.2): ovalisation (Eq. 6) moves spring (x, y),
 * with y along the current most-compressed direction, to (x (1 + xi),
 * y (1 - xi)); it is recomputed from the circle every call, so it is
 * elastic. Buckling then moves every spring whose coordinate along the
 * stored flattening direction exceeds r - delta down to the chord r - delta;
 * delta is the largest flattening reached (plastic memory, never decreases).
 *
 * Without flattening the reconfigured section is symmetric about both axes
 * and A has the closed form (N r^2 / 2) diag((1 - xi)^2, (1 + xi)^2) in the
 * (bending axis, compressed direction) frame for any N >= 3; that path is
 * exact, isotropic and cheaper than the sum. A flattened section is that
 * closed form less what the chord takes off the springs it cuts
 * (td_flat_moments in kernels/section_kernel.h); only the reported spring positions
 * are moved one by one.
 */
#include <math.h>
#include <string.h>

#include "core/mathx.h"
#include "laws/section.h"
#include "simd/simd.h"

void tubedem_i_section_evaluate(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                         size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                         void *state_out, tubedem_joint_output *out)
{
  tubedem_i_simd()->section(p, def, features, count, kin, state_in, state_out, out);
}

int tubedem_i_section_prepare(const td_joint_law_impl *self, const void *params, double *cache)
{
  const td_section_law *law = (const td_section_law *)self;
  if (!(law->features & TD_SEC_BUCKLE))
    return 0;
  /* Eq. 11's constants, taken once per law object rather than at every step */
  td_buckling_phase2_cs(params, cache);
  return 1;
}

int tubedem_i_section_evaluate_finish(const td_joint_law_impl *self, const td_simd_ops *simd,
                                      const void *params, const double *cache, const tubedem_joint_def *def,
                                      size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                                      void *state_out, tubedem_joint_output *out)
{
  const td_section_law *law = (const td_section_law *)self;
  return simd->section_finish(params, cache, def, law->features, count, kin, state_in, state_out, out);
}

void tubedem_i_section_springs(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                        const void *state, const double beta[2], double *xy)
{
  tubedem_joint_kinematics k;
  memset(&k, 0, sizeof k);
  k.bend[0] = beta[0];
  k.bend[1] = beta[1];
  k.alpha = hypot(beta[0], beta[1]);
  if (k.alpha > 0) {
    k.compress_dir[0] = beta[1] / k.alpha;
    k.compress_dir[1] = -beta[0] / k.alpha;
  } else {
    k.compress_dir[0] = 1.0;
  }
  const tubedem_buckling_state none = {0.0, {1.0, 0.0}};
  tubedem_buckling_state so = none;
  const tubedem_buckling_state *si = (features & TD_SEC_BUCKLE) ? state : &none;
  double xi, d_max, sa, ca;
  /* positions as the joint would see them with the state given, not updated */
  section_state(p, def, features & ~TD_SEC_BUCKLE, xi_coefficient(p->p_ov, def), NULL, &k, si, &so, &xi,
                &d_max, &sa, &ca);
  if (features & TD_SEC_BUCKLE)
    so = *si;
  sec s;
  td_pitch pt = td_pitch_start(NULL);
  section_build(p, def, features, k.compress_dir, k.alpha, so.delta, so.dir, xi, &pt, &s, xy);
}

void tubedem_i_section_stiffness_bound(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                int features, double *k_rot, double *c_rot)
{
  double r = def->outer_radius;
  double half = 0.5 * def->n_springs * r * r;
  double xi_max = 0.0;
  if (features & TD_SEC_OVAL)
    xi_max = tubedem_ovalisation_xi(p->p_ov, def, 2.0 * r);
  double f = (1.0 + xi_max) * (1.0 + xi_max);
  /* flattening only moves springs inwards, so the trace of A (2 * half * f)
   * bounds its largest eigenvalue; without it the eigenvalues are half * f */
  if (features & TD_SEC_BUCKLE)
    f *= 2.0;
  *k_rot = p->kb * half * f;
  *c_rot = p->cb * half * f;
}

void tubedem_i_buckling_init_state(const void *params, const tubedem_joint_def *def, void *state)
{
  (void)params;
  (void)def;
  tubedem_buckling_state s = {0.0, {1.0, 0.0}};
  memcpy(state, &s, sizeof s);
}
