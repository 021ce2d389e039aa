/*
 * Lane template (batches.inl): td_joint_kinematics (kernels/joint_kin.h)
 * for TD_W joints at once. Every joint is
 * rendered: the scalar's longer series (to about 0.6 rad) in the lanes when
 * a lane needs them, and a lane bent beyond them takes its atan2 and tan
 * one lane at a time. (After the buckle of a bending test the central
 * joint is bent by up to 0.5 rad for most of the curve.)
 * tests/test_batch.c compares bit for bit.
 */
#include "kernels/joint_kin.h"

_Static_assert(offsetof(tubedem_joint_kinematics, rotvec) % sizeof(double) == 0,
               "joint kinematics: doubles on 8-byte offsets");

#define TD_JI(field, i) (offsetof(tubedem_joint_input, field) / sizeof(double) + (i))
#define TD_JK(field, i) (offsetof(tubedem_joint_kinematics, field) / sizeof(double) + (i))

enum { TD_JIS = sizeof(tubedem_joint_input) / sizeof(double), TD_JKS = sizeof(tubedem_joint_kinematics) / sizeof(double) };
_Static_assert(sizeof(tubedem_joint_input) % sizeof(double) == 0, "joint input: doubles only");
_Static_assert(sizeof(tubedem_joint_kinematics) % sizeof(double) == 0, "joint kinematics: 8-byte rows");

/* v3_cross lane by lane */
static inline void vcross_kin(td_vd *r, const td_vd *a, const td_vd *b)
{
  r[0] = a[1] * b[2] - a[2] * b[1];
  r[1] = a[2] * b[0] - a[0] * b[2];
  r[2] = a[0] * b[1] - a[1] * b[0];
}

/* td_atan_ratio_mid (core/mathx.h) lane by lane */
static inline td_vd vatan_ratio_mid(td_vd u2)
{
  const td_vd u4 = u2 * u2, u8 = u4 * u4, u16 = u8 * u8;
  const td_vd p0 = 1.0 - u2 * (1.0 / 3.0), p1 = 1.0 / 5.0 - u2 * (1.0 / 7.0);
  const td_vd p2 = 1.0 / 9.0 - u2 * (1.0 / 11.0), p3 = 1.0 / 13.0 - u2 * (1.0 / 15.0);
  const td_vd p4 = 1.0 / 17.0 - u2 * (1.0 / 19.0), p5 = 1.0 / 21.0 - u2 * (1.0 / 23.0);
  const td_vd p6 = 1.0 / 25.0 - u2 * (1.0 / 27.0), p7 = 1.0 / 29.0 - u2 * (1.0 / 31.0);
  return ((p0 + u4 * p1) + u8 * (p2 + u4 * p3)) + u16 * ((p4 + u4 * p5) + u8 * (p6 + u4 * p7));
}

/* td_jl_inv_c_mid (kernels/joint_kin.h) lane by lane */
static inline td_vd vjl_inv_c_mid(td_vd x)
{
  const td_vd x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
  const td_vd p0 = 1.0 / 12.0 + x * (1.0 / 720.0), p1 = 1.0 / 30240.0 + x * (1.0 / 1209600.0);
  const td_vd p2 = 1.0 / 47900160.0 + x * 5.2841901386874932e-10;
  const td_vd p3 = 1.0 / 74724249600.0 + x * 3.3896802963225827e-13;
  const td_vd p4 = 8.5860620562778452e-15 + x * 2.1748686985580619e-16;
  return ((p0 + x2 * p1) + x4 * (p2 + x2 * p3)) + x8 * p4;
}

/* Joints 0..TD_W-1 of in to kin (the caller sets the input pointers). */
static void joint_kin_lanes(const tubedem_joint_input *restrict in, tubedem_joint_kinematics *restrict kin)
{
  const double *pi = (const double *)in;
  double *pk = (double *)(void *)kin;
  td_vd A[4], B[4], oa[3], ob[3];
  for (int i = 0; i < 4; i++) {
    A[i] = vld(pi + TD_JI(rot_a, i), TD_JIS);
    B[i] = vld(pi + TD_JI(rot_b, i), TD_JIS);
  }
  for (int i = 0; i < 3; i++) {
    oa[i] = vld(pi + TD_JI(omega_a, i), TD_JIS);
    ob[i] = vld(pi + TD_JI(omega_b, i), TD_JIS);
  }
  /* q_conj, q_mul */
  const td_vd a0 = A[0], a1 = -A[1], a2_ = -A[2], a3 = -A[3];
  td_vd w = a0 * B[0] - a1 * B[1] - a2_ * B[2] - a3 * B[3];
  td_vd x = a0 * B[1] + a1 * B[0] + a2_ * B[3] - a3 * B[2];
  td_vd y = a0 * B[2] - a1 * B[3] + a2_ * B[0] + a3 * B[1];
  td_vd z = a0 * B[3] + a1 * B[2] - a2_ * B[1] + a3 * B[0];
  /* q_log, series branch */
  const td_vm neg = w < 0.0;
  w = vsel(neg, -w, w);
  x = vsel(neg, -x, x);
  y = vsel(neg, -y, y);
  z = vsel(neg, -z, z);
  const td_vd s2 = x * x + y * y + z * z;
  const td_vd iw = 1.0 / w, u2 = s2 * iw * iw;
  const td_vd u4 = u2 * u2, u8 = u4 * u4;
  const td_vd p01 = 1.0 - u2 * (1.0 / 3.0), p23 = 1.0 / 5.0 - u2 * (1.0 / 7.0);
  const td_vd p45 = 1.0 / 9.0 - u2 * (1.0 / 11.0), p67 = 1.0 / 13.0 - u2 * (1.0 / 15.0);
  td_vd kq = 2.0 * iw * ((p01 + u4 * p23) + u8 * (p45 + u4 * p67));
  const td_vm series = s2 < 2.5e-3 * w * w;
  if (vmask_clear(series)) {
    /* q_log's longer series, then its atan2 lane by lane (NaN too) */
    const td_vm mid = s2 < 0.09 * w * w;
    kq = vsel(series, kq, 2.0 * iw * vatan_ratio_mid(u2));
    const unsigned far = vmask_clear(mid);
    if (far) {
      double k_[TD_W], s2_[TD_W], w_[TD_W];
      vget(k_, kq);
      vget(s2_, s2);
      vget(w_, w);
      for (int l = 0; l < TD_W; l++)
        if ((far & td_first_lanes()) >> l & 1u) {
          const double sl = sqrt(s2_[l]);
          k_[l] = 2.0 * atan2(sl, w_[l]) / sl;
        }
      vrepeat(k_);
      kq = vput(k_);
    }
  }
  const td_vd p[3] = {kq * x, kq * y, kq * z};
  /* q_to_mat(ra, rot_a) */
  td_vd ra[9];
  {
    const td_vd qw = A[0], qx = A[1], qy = A[2], qz = A[3];
    ra[0] = 1 - 2 * (qy * qy + qz * qz); ra[1] = 2 * (qx * qy - qw * qz);     ra[2] = 2 * (qx * qz + qw * qy);
    ra[3] = 2 * (qx * qy + qw * qz);     ra[4] = 1 - 2 * (qx * qx + qz * qz); ra[5] = 2 * (qy * qz - qw * qx);
    ra[6] = 2 * (qx * qz - qw * qy);     ra[7] = 2 * (qy * qz + qw * qx);     ra[8] = 1 - 2 * (qx * qx + qy * qy);
  }
  /* c of J_l^-1, series branch */
  const td_vd a2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
  const td_vd x2 = a2 * a2;
  td_vd c = (1.0 / 12.0 + a2 * (1.0 / 720.0)) +
            x2 * ((1.0 / 30240.0 + a2 * (1.0 / 1209600.0)) + x2 * (1.0 / 47900160.0));
  const td_vm cnear = a2 < 1e-2;
  if (vmask_clear(cnear)) {
    /* the longer series, then tan lane by lane (NaN too) */
    c = vsel(cnear, c, vjl_inv_c_mid(a2));
    const unsigned cfar = vmask_clear(a2 < 0.36);
    if (cfar) {
      double c_[TD_W], aa[TD_W];
      vget(c_, c);
      vget(aa, a2);
      for (int l = 0; l < TD_W; l++)
        if ((cfar & td_first_lanes()) >> l & 1u) {
          const double a = sqrt(aa[l]);
          c_[l] = (1.0 - 0.5 * a / tan(0.5 * a)) / aa[l];
        }
      vrepeat(c_);
      c = vput(c_);
    }
  }
  const td_vd d = 1.0 - c * a2;

  td_vd wrel[3], wa[3], pxw[3];
  for (int i = 0; i < 3; i++)
    wrel[i] = ob[i] - oa[i];
  wa[0] = ra[0] * wrel[0] + ra[3] * wrel[1] + ra[6] * wrel[2];
  wa[1] = ra[1] * wrel[0] + ra[4] * wrel[1] + ra[7] * wrel[2];
  wa[2] = ra[2] * wrel[0] + ra[5] * wrel[1] + ra[8] * wrel[2];
  pxw[0] = p[1] * wa[2] - p[2] * wa[1];
  pxw[1] = p[2] * wa[0] - p[0] * wa[2];
  pxw[2] = p[0] * wa[1] - p[1] * wa[0];
  const td_vd cpw = c * (p[0] * wa[0] + p[1] * wa[1] + p[2] * wa[2]);
  td_vd rate[3];
  for (int i = 0; i < 3; i++)
    rate[i] = d * wa[i] - 0.5 * pxw[i] + cpw * p[i];

  /* the 22 doubles after the input pointer, stored by rows (vst_row), as
   * section_finish_any stores its outputs */
  enum { K0 = TD_JK(rotvec, 0), KN = TD_JKS - TD_JK(rotvec, 0) };
  _Static_assert(TD_JK(rotvec, 0) == 1 && KN == 22, "joint kinematics: the input pointer, then 22 doubles");
  td_vd row[KN];
  for (int i = 0; i < 3; i++) {
    const td_vd *r = &ra[3 * i];
    const td_vd crp = c * (r[0] * p[0] + r[1] * p[1] + r[2] * p[2]);
    row[TD_JK(torque_map, 3 * i + 0) - K0] = d * r[0] + 0.5 * (r[1] * p[2] - r[2] * p[1]) + crp * p[0];
    row[TD_JK(torque_map, 3 * i + 1) - K0] = d * r[1] + 0.5 * (r[2] * p[0] - r[0] * p[2]) + crp * p[1];
    row[TD_JK(torque_map, 3 * i + 2) - K0] = d * r[2] + 0.5 * (r[0] * p[1] - r[1] * p[0]) + crp * p[2];
  }
  for (int i = 0; i < 3; i++) {
    row[TD_JK(rotvec, i) - K0] = p[i];
    row[TD_JK(rotvec_rate, i) - K0] = rate[i];
  }
  row[TD_JK(bend, 0) - K0] = p[0];
  row[TD_JK(bend, 1) - K0] = p[1];
  row[TD_JK(bend_rate, 0) - K0] = rate[0];
  row[TD_JK(bend_rate, 1) - K0] = rate[1];
  const td_vd b2 = p[0] * p[0] + p[1] * p[1];
  const td_vd alpha = vsqrt(b2);
  row[TD_JK(alpha, 0) - K0] = alpha;
  const td_vm pos = alpha > 0.0;
  const td_vd ia = vsel(b2 > 1e-300, alpha * (1.0 / b2), 1.0 / alpha);
  row[TD_JK(compress_dir, 0) - K0] = vsel(pos, p[1] * ia, vsplat(1.0));
  row[TD_JK(compress_dir, 1) - K0] = vsel(pos, -p[0] * ia, vsplat(0.0));
  vst_row(pk + K0, TD_JKS, row, KN);
}

/* Batches as kick_drift_batch's. */
static void joint_kin_batch(const tubedem_joint_input *in, size_t n, tubedem_joint_kinematics *kin)
{
  if (n < TD_W) {
    TD_TAIL_OR_NARROWER(n)->joint_kinematics(in, n, kin);
    return;
  }
  for (size_t i = 0;; i += TD_W) {
    if (i + TD_W > n)
      i = n - TD_W;
    joint_kin_lanes(&in[i], &kin[i]);
    for (size_t l = 0; l < TD_W; l++)
      kin[i + TD_ROW(l)].input = &in[i + TD_ROW(l)];
    if (i + TD_W == n)
      break;
  }
  vleave();
}
