/*
 * td_joint_input (world/body_kernels.h) for the TD_W joints between
 * segments j .. j + TD_W of a tube; included by the variants' source files
 * after simd/kick_drift.h and simd/joint_kin.h. No branch; the output
 * overwrites, so the last batch is moved back over joints already done.
 * tests/test_batch.c compares bit for bit.
 */

static void joint_input_lanes(const tubedem_body_state *seg, double S, tubedem_joint_input *in)
{
  const double *pa = (const double *)seg, *pb = (const double *)(seg + 1);
  double *po = (double *)in;
  td_vd ra[3], rb[3];
  {
    td_vd qa[4], qb[4];
    for (int i = 0; i < 4; i++) {
      qa[i] = vld(pa + TD_BS(rot, i), TD_SS);
      qb[i] = vld(pb + TD_BS(rot, i), TD_SS);
      vst(po + TD_JI(rot_a, i), TD_JIS, qa[i]);
      vst(po + TD_JI(rot_b, i), TD_JIS, qb[i]);
    }
    td_vd na[3], nb[3];
    vaxis(qa, na);
    vaxis(qb, nb);
    for (int i = 0; i < 3; i++) {
      ra[i] = na[i] * (0.5 * S);
      rb[i] = nb[i] * (-0.5 * S);
    }
  }
  td_vd oa[3], ob[3];
  for (int i = 0; i < 3; i++) {
    vst(po + TD_JI(pos_a, i), TD_JIS, vld(pa + TD_BS(pos, i), TD_SS) + ra[i]);
    vst(po + TD_JI(pos_b, i), TD_JIS, vld(pb + TD_BS(pos, i), TD_SS) + rb[i]);
    oa[i] = vld(pa + TD_BS(omega, i), TD_SS);
    ob[i] = vld(pb + TD_BS(omega, i), TD_SS);
    vst(po + TD_JI(omega_a, i), TD_JIS, oa[i]);
    vst(po + TD_JI(omega_b, i), TD_JIS, ob[i]);
  }
  td_vd w[3];
  vcross_kin(w, oa, ra);
  for (int i = 0; i < 3; i++)
    vst(po + TD_JI(vel_a, i), TD_JIS, vld(pa + TD_BS(vel, i), TD_SS) + w[i]);
  vcross_kin(w, ob, rb);
  for (int i = 0; i < 3; i++)
    vst(po + TD_JI(vel_b, i), TD_JIS, vld(pb + TD_BS(vel, i), TD_SS) + w[i]);
}

/* Joints 0 .. n-2 of a tube of n segments. */
static void joint_inputs_batch(const tubedem_body_state *seg, size_t n, double S, tubedem_joint_input *in)
{
  const size_t nj = n > 0 ? n - 1 : 0;
  if (nj < TD_W) {
    TD_NARROWER.joint_inputs(seg, n, S, in);
    return;
  }
  for (size_t j = 0;; j += TD_W) {
    if (j + TD_W > nj)
      j = nj - TD_W;
    joint_input_lanes(&seg[j], S, &in[j]);
    if (j + TD_W == nj)
      break;
  }
  vleave();
}
