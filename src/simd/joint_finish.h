/*
 * td_joint_finish_one (core/joint_kin.h) for TD_W joints at once; included
 * by the variants' source files after simd/lanes.h and simd/section.h. It
 * has no branch but the def's (the same for every lane), so every lane is
 * rendered; it adds onto the outputs, so a tail shorter than TD_W goes to
 * the next narrower variant. tests/test_batch.c compares bit for bit.
 */
#include "core/joint_kin.h"

/* joints 0..TD_W-1; returns 0 if any output is not finite */
static int joint_finish_lanes(const tubedem_joint_def *def, const tubedem_joint_kinematics *kin,
                              tubedem_joint_output *out)
{
  const double *pk = (const double *)(const void *)kin;
  double *po = (double *)out;
  td_vd fa[3], fb[3], ta[3], tb[3];
  for (int i = 0; i < 3; i++) {
    fa[i] = vld(po + TD_JO(force_a, i), TD_JOS);
    fb[i] = vld(po + TD_JO(force_b, i), TD_JOS);
    ta[i] = vld(po + TD_JO(torque_a, i), TD_JOS);
    tb[i] = vld(po + TD_JO(torque_b, i), TD_JOS);
  }
  td_vd energy = vld(po + TD_JO(energy, 0), TD_JOS);
  if (def->k_trans > 0 || def->c_trans > 0) {
    const double *pi[TD_W];
#define TD_IN(l) pi[l] = (const double *)kin[l].input;
    TD_EACH(TD_IN)
#undef TD_IN
    td_vd pa[3], pb[3], u[3], ra[3], rb[3], va[3], vb[3], w[3], f[3], t[3];
    for (int i = 0; i < 3; i++) {
      pa[i] = vldp(pi, TD_JI(pos_a, i));
      pb[i] = vldp(pi, TD_JI(pos_b, i));
      u[i] = pb[i] - pa[i];
      const td_vd mid = (pa[i] + pb[i]) * 0.5;
      ra[i] = mid - pa[i];
      rb[i] = mid - pb[i];
    }
    td_vd oa[3], ob[3];
    for (int i = 0; i < 3; i++) {
      oa[i] = vldp(pi, TD_JI(omega_a, i));
      ob[i] = vldp(pi, TD_JI(omega_b, i));
    }
    vcross_kin(va, oa, ra);
    vcross_kin(vb, ob, rb);
    for (int i = 0; i < 3; i++) {
      va[i] = va[i] + vldp(pi, TD_JI(vel_a, i));
      vb[i] = vb[i] + vldp(pi, TD_JI(vel_b, i));
      w[i] = vb[i] - va[i];
      f[i] = -def->k_trans * u[i] - def->c_trans * w[i];
      fb[i] = fb[i] + 1.0 * f[i];
      fa[i] = fa[i] + -1.0 * f[i];
    }
    vcross_kin(t, rb, f);
    for (int i = 0; i < 3; i++)
      tb[i] = tb[i] + 1.0 * t[i];
    vcross_kin(t, ra, f);
    for (int i = 0; i < 3; i++)
      ta[i] = ta[i] + -1.0 * t[i];
    energy = energy + 0.5 * def->k_trans * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  }
  if (def->k_twist > 0 || def->c_twist > 0) {
    const td_vd r2 = vld(pk + TD_JK(rotvec, 2), TD_JKS);
    const td_vd mz = def->k_twist * r2 + def->c_twist * vld(pk + TD_JK(rotvec_rate, 2), TD_JKS);
    for (int i = 0; i < 3; i++) {
      const td_vd t = vld(pk + TD_JK(torque_map, 3 * i + 2), TD_JKS) * mz;
      tb[i] = tb[i] + -1.0 * t;
      ta[i] = ta[i] + 1.0 * t;
    }
    vst(po + TD_JO(moment, 2), TD_JOS, vld(po + TD_JO(moment, 2), TD_JOS) + mz);
    energy = energy + 0.5 * def->k_twist * r2 * r2;
  }
  for (int i = 0; i < 3; i++) {
    vst(po + TD_JO(force_a, i), TD_JOS, fa[i]);
    vst(po + TD_JO(force_b, i), TD_JOS, fb[i]);
    vst(po + TD_JO(torque_a, i), TD_JOS, ta[i]);
    vst(po + TD_JO(torque_b, i), TD_JOS, tb[i]);
  }
  vst(po + TD_JO(energy, 0), TD_JOS, energy);
  const td_vd m0 = vld(po + TD_JO(moment, 0), TD_JOS), m1 = vld(po + TD_JO(moment, 1), TD_JOS);
  vst(po + TD_JO(bend_moment, 0), TD_JOS, vsqrt(m0 * m0 + m1 * m1));
  /* td_joint_output_finite */
  const td_vd delta = vld(po + TD_JO(delta, 0), TD_JOS);
  td_vd za = (energy - energy) + (delta - delta), zb = vsplat(0.0), zc = vsplat(0.0), zd = vsplat(0.0);
  for (int i = 0; i < 3; i++) {
    za += fa[i] - fa[i];
    zb += fb[i] - fb[i];
    zc += ta[i] - ta[i];
    zd += tb[i] - tb[i];
  }
  const td_vm fin = (za + zb) + (zc + zd) == 0.0;
  return vmask_clear(fin) == 0;
}

static int joint_finish_batch(const tubedem_joint_def *def, size_t n, const tubedem_joint_kinematics *kin,
                              tubedem_joint_output *out)
{
  if (n < TD_W)
    return TD_NARROWER.joint_finish(def, n, kin, out);
  int finite = 1;
  size_t i = 0;
  for (; i + TD_W <= n; i += TD_W)
    finite &= joint_finish_lanes(def, &kin[i], &out[i]);
  vleave();
  if (i < n)
    finite &= TD_NARROWER.joint_finish(def, n - i, &kin[i], &out[i]);
  return finite;
}
