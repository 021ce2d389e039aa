/*
 * A joint's kinematics (tubedem_joint_kinematics_compute), inline: joint.c's
 * public kernel and the batched variants' fallback (simd/) use this one
 * definition, and simd/joint_kin.h renders the same arithmetic lane by lane.
 *
 * Why a rotation-vector formulation: see joint.c.
 */
#ifndef TUBEDEM_CORE_JOINT_KIN_H
#define TUBEDEM_CORE_JOINT_KIN_H

#include "core/mathx.h"
#include "tubedem/joint_law.h"

static inline void td_joint_kinematics(const tubedem_joint_input *restrict in,
                                       tubedem_joint_kinematics *restrict kin)
{
  double qa_c[4], qrel[4], ra[9];
  kin->input = in;
  q_conj(qa_c, in->rot_a);
  q_mul(qrel, qa_c, in->rot_b);
  q_log(kin->rotvec, qrel);
  q_to_mat(ra, in->rot_a);
  const double *p = kin->rotvec;

  /* c of J_l^-1 = I - K/2 + c K^2, c = (1 - (a/2) cot(a/2)) / a^2. Below
   * a = 0.1 (most joints, most of the time) its series in the Bernoulli
   * numbers, to a^8, is exact to round-off (the next term is below 1e-20)
   * and avoids both tan() and the cancellation of the closed form. */
  double a2 = v3_dot(p, p);
  double c;
  if (a2 < 1e-2) {
    /* Estrin's scheme (depth 2, not Horner's 4), every coefficient a
     * constant reciprocal: no division on the joint's critical path */
    const double x2 = a2 * a2;
    c = (1.0 / 12.0 + a2 * (1.0 / 720.0)) + x2 * ((1.0 / 30240.0 + a2 * (1.0 / 1209600.0)) +
                                                x2 * (1.0 / 47900160.0));
  } else {
    double a = sqrt(a2);
    c = (1.0 - 0.5 * a / tan(0.5 * a)) / a2;
  }
  /* With K = [phi]x, K^2 = phi phi^T - a^2 I, so no matrix product is
   * needed: J_l^-1 v = (1 - c a^2) v - phi x v / 2 + c (phi . v) phi. */
  const double d = 1.0 - c * a2;

  double wrel[3], wrel_a[3], pxw[3];
  v3_sub(wrel, in->omega_b, in->omega_a);
  m3t_mul_v(wrel_a, ra, wrel);
  /* d(phi)/dt = J_l^-1 R_a^T (omega_b - omega_a) */
  v3_cross(pxw, p, wrel_a);
  const double cpw = c * v3_dot(p, wrel_a);
  for (int i = 0; i < 3; i++)
    kin->rotvec_rate[i] = d * wrel_a[i] - 0.5 * pxw[i] + cpw * p[i];

  /* torque_map = R_a J_l^-T = R_a (d I + K/2 + c phi phi^T). Row i of R_a K
   * is (row i of R_a) x phi, and row i of R_a phi phi^T is (R_a phi)_i phi^T. */
  for (int i = 0; i < 3; i++) {
    const double *r = &ra[3 * i];
    double *t = &kin->torque_map[3 * i];
    const double crp = c * v3_dot(r, p);
    t[0] = d * r[0] + 0.5 * (r[1] * p[2] - r[2] * p[1]) + crp * p[0];
    t[1] = d * r[1] + 0.5 * (r[2] * p[0] - r[0] * p[2]) + crp * p[1];
    t[2] = d * r[2] + 0.5 * (r[0] * p[1] - r[1] * p[0]) + crp * p[2];
  }

  kin->bend[0] = p[0];
  kin->bend[1] = p[1];
  kin->bend_rate[0] = kin->rotvec_rate[0];
  kin->bend_rate[1] = kin->rotvec_rate[1];
  const double b2 = p[0] * p[0] + p[1] * p[1];
  kin->alpha = sqrt(b2);
  if (kin->alpha > 0) {
    /* beta_hat x z = (beta_y, -beta_x) / alpha: where the springs close up.
     * 1/alpha = alpha / alpha^2, so that the division runs beside the sqrt
     * (1/b2 is finite unless b2 is subnormal, and then 1/alpha is taken). */
    const double ia = b2 > 1e-300 ? kin->alpha * (1.0 / b2) : 1.0 / kin->alpha;
    kin->compress_dir[0] = p[1] * ia;
    kin->compress_dir[1] = -p[0] * ia;
  } else {
    kin->compress_dir[0] = 1.0;
    kin->compress_dir[1] = 0.0;
  }
}

#endif
