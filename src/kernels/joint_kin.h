/*
 * A joint's kinematics (tubedem_joint_kinematics_compute) and what the joint
 * kernel adds after the law (the def's own springs, the finiteness check),
 * inline: the public joint kernel (joint/joint.c), the scalar variant of
 * simd/ and the batched variants' fallback use this one definition, and
 * simd/joint_kin_lanes.inl and simd/joint_finish_lanes.inl render the same
 * arithmetic lane by lane.
 *
 * Why a rotation-vector formulation: see joint/joint.c.
 */
#ifndef TUBEDEM_KERNELS_JOINT_KIN_H
#define TUBEDEM_KERNELS_JOINT_KIN_H

#include "core/mathx.h"
#include "tubedem/joint_law.h"

/* c(a) = (1 - (a/2) cot(a/2)) / a^2 = sum_k |B_2k| a^(2k-2) / (2k)! (the
 * Bernoulli numbers; each term about (a / 2 pi)^2 of the last) for
 * x = a^2 < 0.36: ten terms by Estrin's scheme. */
static inline double td_jl_inv_c_mid(double x)
{
  const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
  const double p0 = 1.0 / 12.0 + x * (1.0 / 720.0), p1 = 1.0 / 30240.0 + x * (1.0 / 1209600.0);
  const double p2 = 1.0 / 47900160.0 + x * 5.2841901386874932e-10; /* 691 / 1307674368000 */
  const double p3 = 1.0 / 74724249600.0 + x * 3.3896802963225827e-13; /* 3617 / 10670622842880000 */
  const double p4 = 8.5860620562778452e-15 + x * 2.1748686985580619e-16; /* 43867 / 5109094217170944000,
                                                                            174611 / 802857662698291200000 */
  return ((p0 + x2 * p1) + x4 * (p2 + x2 * p3)) + x8 * p4;
}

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
  } else if (a2 < 0.36) {
    /* to a = 0.6 (a joint after a buckle): the series to a^18, the first
     * omitted term below 3e-21 relative */
    c = td_jl_inv_c_mid(a2);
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

/* tubedem_joint_apply_moment for m = (0, 0, mz): the third column of the
 * torque map (the zero products it skips add nothing). */
static inline void td_joint_apply_twist(const tubedem_joint_kinematics *kin, double mz, tubedem_joint_output *out)
{
  const double *tm = kin->torque_map;
  double t[3] = {tm[2] * mz, tm[5] * mz, tm[8] * mz};
  v3_axpy(out->torque_b, -1.0, t);
  v3_axpy(out->torque_a, 1.0, t);
  out->moment[2] += mz;
}

/* The def's translational spring-damper acts at the midpoint m of the disk
 * centres on the relative velocity of the two bodies' material points there:
 * that keeps the pair's force central to one point (angular momentum balanced)
 * and makes the damper's power -c|w|^2 exactly. */
static inline void td_joint_common_springs(const tubedem_joint_def *def, const tubedem_joint_kinematics *kin,
                           tubedem_joint_output *out)
{
  const tubedem_joint_input *in = kin->input;
  if (def->k_trans > 0 || def->c_trans > 0) {
    double u[3], mid[3], ra[3], rb[3], va[3], vb[3], w[3], f[3], t[3];
    v3_sub(u, in->pos_b, in->pos_a);
    v3_add(mid, in->pos_a, in->pos_b);
    v3_scale(mid, mid, 0.5);
    v3_sub(ra, mid, in->pos_a);
    v3_sub(rb, mid, in->pos_b);
    v3_cross(va, in->omega_a, ra);
    v3_add(va, va, in->vel_a);
    v3_cross(vb, in->omega_b, rb);
    v3_add(vb, vb, in->vel_b);
    v3_sub(w, vb, va);
    for (int i = 0; i < 3; i++)
      f[i] = -def->k_trans * u[i] - def->c_trans * w[i];
    v3_axpy(out->force_b, 1.0, f);
    v3_axpy(out->force_a, -1.0, f);
    v3_cross(t, rb, f);
    v3_axpy(out->torque_b, 1.0, t);
    v3_cross(t, ra, f);
    v3_axpy(out->torque_a, -1.0, t);
    out->energy += 0.5 * def->k_trans * v3_dot(u, u);
  }
  if (def->k_twist > 0 || def->c_twist > 0) {
    td_joint_apply_twist(kin, def->k_twist * kin->rotvec[2] + def->c_twist * kin->rotvec_rate[2], out);
    out->energy += 0.5 * def->k_twist * kin->rotvec[2] * kin->rotvec[2];
  }
}

/* x - x is 0 for finite x and NaN for an infinity or a NaN, so one sum
 * tests them all without a branch per value. */
static inline int td_joint_output_finite(const tubedem_joint_output *o)
{
  double za = (o->energy - o->energy) + (o->delta - o->delta), zb = 0.0, zc = 0.0, zd = 0.0;
  for (int i = 0; i < 3; i++) { /* four short sums, not one chain of 14 */
    za += o->force_a[i] - o->force_a[i];
    zb += o->force_b[i] - o->force_b[i];
    zc += o->torque_a[i] - o->torque_a[i];
    zd += o->torque_b[i] - o->torque_b[i];
  }
  return (za + zb) + (zc + zd) == 0.0;
}

/* What the kernel adds after the law, joint i of n: the def's own springs,
 * the bending moment's size; returns 0 if any output is not finite. */
static inline int td_joint_finish_one(const tubedem_joint_def *def, const tubedem_joint_kinematics *kin,
                                      tubedem_joint_output *o)
{
  td_joint_common_springs(def, kin, o);
  o->bend_moment = sqrt(o->moment[0] * o->moment[0] + o->moment[1] * o->moment[1]);
  return td_joint_output_finite(o);
}

#endif
