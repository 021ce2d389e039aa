/*
 * Lane template (batches.inl, after section_lanes.inl): td_joint_finish_one
 * (kernels/joint_kin.h) for TD_W joints at once, and fused with the section
 * before it (section_finish). It has no branch but the def's (the same for every lane), so every lane is
 * rendered; it adds onto the outputs, so a tail shorter than TD_W goes to
 * the next narrower variant. tests/test_batch.c compares bit for bit.
 */
#include <string.h>

#include "kernels/joint_kin.h"

/* td_joint_finish_one's springs of joints 0..TD_W-1 in registers, added
 * onto the forces fa, fb, the torques ta, tb, the twist moment *m2 and the
 * energy. */
static inline __attribute__((always_inline)) void finish_core(const tubedem_joint_def *def,
                                                              const tubedem_joint_kinematics *kin, td_vd *fa,
                                                              td_vd *fb, td_vd *ta, td_vd *tb, td_vd *m2,
                                                              td_vd *energy)
{
  const double *pk = (const double *)(const void *)kin;
  if (def->k_trans > 0 || def->c_trans > 0) {
    const double *pi[TD_W];
#define TD_IN(l) pi[l] = (const double *)kin[TD_ROW(l)].input;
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
    *energy = *energy + 0.5 * def->k_trans * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  }
  if (def->k_twist > 0 || def->c_twist > 0) {
    const td_vd r2 = vld(pk + TD_JK(rotvec, 2), TD_JKS);
    const td_vd mz = def->k_twist * r2 + def->c_twist * vld(pk + TD_JK(rotvec_rate, 2), TD_JKS);
    for (int i = 0; i < 3; i++) {
      const td_vd t = vld(pk + TD_JK(torque_map, 3 * i + 2), TD_JKS) * mz;
      tb[i] = tb[i] + -1.0 * t;
      ta[i] = ta[i] + 1.0 * t;
    }
    *m2 = *m2 + mz;
    *energy = *energy + 0.5 * def->k_twist * r2 * r2;
  }
}

/* td_joint_output_finite of the finished values */
static inline int finish_finite(const td_vd *fa, const td_vd *fb, const td_vd *ta, const td_vd *tb,
                                td_vd energy, td_vd delta)
{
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

/* joints 0..TD_W-1; returns 0 if any output is not finite */
static int joint_finish_lanes(const tubedem_joint_def *def, const tubedem_joint_kinematics *kin,
                              tubedem_joint_output *out)
{
  double *po = (double *)out;
  td_vd fa[3], fb[3], ta[3], tb[3];
  for (int i = 0; i < 3; i++) {
    fa[i] = vld(po + TD_JO(force_a, i), TD_JOS);
    fb[i] = vld(po + TD_JO(force_b, i), TD_JOS);
    ta[i] = vld(po + TD_JO(torque_a, i), TD_JOS);
    tb[i] = vld(po + TD_JO(torque_b, i), TD_JOS);
  }
  td_vd energy = vld(po + TD_JO(energy, 0), TD_JOS);
  const int twist = def->k_twist > 0 || def->c_twist > 0;
  td_vd m2 = twist ? vld(po + TD_JO(moment, 2), TD_JOS) : vsplat(0.0);
  finish_core(def, kin, fa, fb, ta, tb, &m2, &energy);
  if (twist)
    vst(po + TD_JO(moment, 2), TD_JOS, m2);
  for (int i = 0; i < 3; i++) {
    vst(po + TD_JO(force_a, i), TD_JOS, fa[i]);
    vst(po + TD_JO(force_b, i), TD_JOS, fb[i]);
    vst(po + TD_JO(torque_a, i), TD_JOS, ta[i]);
    vst(po + TD_JO(torque_b, i), TD_JOS, tb[i]);
  }
  vst(po + TD_JO(energy, 0), TD_JOS, energy);
  const td_vd m0 = vld(po + TD_JO(moment, 0), TD_JOS), m1 = vld(po + TD_JO(moment, 1), TD_JOS);
  vst(po + TD_JO(bend_moment, 0), TD_JOS, vsqrt(m0 * m0 + m1 * m1));
  return finish_finite(fa, fb, ta, tb, energy, vld(po + TD_JO(delta, 0), TD_JOS));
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

/*
 * The built-in laws' section and the kernel's own springs of joints
 * 0..TD_W-1 fused (gen as section_core's: the caller checked): what
 * section_lanes and joint_finish_lanes make of a zeroed output, with the
 * outputs held in registers from the zero to the one store of each field.
 * Returns 0 if any output is not finite.
 */
static inline __attribute__((always_inline)) int section_finish_any(const tubedem_bending_params *p,
                                                                     const tubedem_joint_def *def, int features,
                                                                     int gen, const td_section_consts *sc,
                                                                     td_pitch *pt, const tubedem_joint_kinematics *kin,
                                                                     const double *si, double *so,
                                                                     tubedem_joint_output *out)
{
  double *po = (double *)out;
  const td_vd z = vsplat(0.0);
  td_vd fa[3] = {z, z, z}, fb[3] = {z, z, z}, ta[3] = {z, z, z}, tb[3] = {z, z, z};
  td_vd m[3] = {z, z, z}, energy = z, set[5];
  section_core(p, def, features, gen, sc, pt, kin, si, so, ta, tb, m, &energy, set);
  finish_core(def, kin, fa, fb, ta, tb, &m[2], &energy);
  /* stored by rows (vst_row: 4 x 4 transposes), where a field at a time
   * took a third of this function's time (perf: the lanes taken apart for
   * 176 scalar stores) */
  td_vd row[22];
  for (int i = 0; i < 3; i++) {
    row[TD_JO(force_a, i)] = fa[i];
    row[TD_JO(torque_a, i)] = ta[i];
    row[TD_JO(force_b, i)] = fb[i];
    row[TD_JO(torque_b, i)] = tb[i];
    row[TD_JO(moment, i)] = m[i];
  }
  row[TD_JO(bend_moment, 0)] = vsqrt(m[0] * m[0] + m[1] * m[1]);
  row[TD_JO(alpha, 0)] = set[0];
  row[TD_JO(theta, 0)] = set[1];
  row[TD_JO(d_max, 0)] = set[2];
  row[TD_JO(xi, 0)] = set[3];
  row[TD_JO(delta, 0)] = set[4];
  row[TD_JO(energy, 0)] = energy;
  _Static_assert(sizeof(tubedem_joint_output) == 22 * sizeof(double),
                 "section_finish_lanes: every field of tubedem_joint_output stored");
  vst_row(po, TD_JOS, row, 22);
  return finish_finite(fa, fb, ta, tb, energy, set[4]);
}

static int section_finish_lanes(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                                const td_section_consts *sc, const tubedem_joint_kinematics *kin,
                                const double *si, double *so, tubedem_joint_output *out)
{
  return section_finish_any(p, def, features, 0, sc, NULL, kin, si, so, out);
}

static int section_finish_lanes_gen(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                                    const td_section_consts *sc, td_pitch *pt,
                                    const tubedem_joint_kinematics *kin, const double *si, double *so,
                                    tubedem_joint_output *out)
{
  return section_finish_any(p, def, features, 1, sc, pt, kin, si, so, out);
}

/* As the scalar kernel: the outputs zeroed, the section
 * (td_section_evaluate), then joint_finish. Batches the
 * section renders go through section_finish_lanes; the others get the
 * section joint by joint and then joint_finish_lanes; a tail shorter than
 * TD_W goes to the variant's tail or the next narrower one (the state may
 * be updated in place, so no batch is moved back over joints done). */
static int section_finish_batch(const tubedem_bending_params *p, const double *cs2, const tubedem_joint_def *def,
                                int features, size_t count, const tubedem_joint_kinematics *kin,
                                const void *state_in, void *state_out, tubedem_joint_output *out)
{
  if (count < TD_W)
    return TD_TAIL_OR_NARROWER(count)->section_finish(p, cs2, def, features, count, kin, state_in, state_out,
                                                      out);
  td_section_consts sc;
  td_section_prepare(p, def, &sc);
  if ((features & TD_SEC_OVAL) && sc.P > 1.0) {
    /* the energy by quadrature: not rendered */
    memset(out, 0, count * sizeof *out);
    td_section_evaluate(p, cs2, def, features, count, kin, state_in, state_out, out);
    return joint_finish_batch(def, count, kin, out);
  }
  const int buckle = (features & TD_SEC_BUCKLE) != 0;
  const size_t ss = buckle ? sizeof(tubedem_buckling_state) : 0;
  td_pitch pt = td_pitch_start(cs2);
  int finite = 1;
  size_t i = 0;
  for (; i + TD_W <= count; i += TD_W) {
    const double *si = buckle ? (const double *)state_in + i * TD_BKS : NULL;
    double *so = buckle ? (double *)state_out + i * TD_BKS : NULL;
    if (section_renders(p, buckle, &kin[i], si))
      finite &= section_finish_lanes(p, def, features, &sc, &kin[i], si, so, &out[i]);
    else
      finite &= section_finish_lanes_gen(p, def, features, &sc, &pt, &kin[i], si, so, &out[i]);
  }
  vleave();
  if (i < count)
    finite &= TD_TAIL_OR_NARROWER(count - i)->section_finish(p, pt.ready2 ? pt.cs2 : NULL, def, features, count - i, &kin[i],
                                         buckle ? (const char *)state_in + i * ss : NULL,
                                         buckle ? (char *)state_out + i * ss : NULL, &out[i]);
  return finite;
}
