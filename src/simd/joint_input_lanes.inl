/*
 * Lane template (batches.inl, after kick_drift_lanes.inl and
 * joint_kin_lanes.inl): td_joint_input (kernels/body.h) for the TD_W joints
 * between segments j .. j + TD_W of a tube. No branch; the output
 * overwrites, so the last batch is moved back over joints already done.
 * tests/test_batch.c compares bit for bit.
 */

static void joint_input_lanes(const tubedem_body_state *seg, double S, tubedem_joint_input *in)
{
  _Static_assert(TD_JI(pos_a, 0) == 0 && TD_JI(rot_a, 0) == 3 && TD_JI(vel_a, 0) == 7 && TD_JI(omega_a, 0) == 10 &&
                     TD_JI(pos_b, 0) == 13 && TD_JI(rot_b, 0) == 16 && TD_JI(vel_b, 0) == 20 &&
                     TD_JI(omega_b, 0) == 23 && TD_JIS == 26,
                 "joint input: two rows laid out as body states");
  /* the segments by rows (the last step's states, long stored); the
   * joints' inputs, two body-state-shaped rows each, by rows */
  td_vd a[13], b[13], o[26];
  vld_row((const double *)seg, TD_SS, a, 13);
  vld_row((const double *)(seg + 1), TD_SS, b, 13);
  td_vd ra[3], rb[3];
  {
    td_vd na[3], nb[3];
    vaxis(&a[3], na);
    vaxis(&b[3], nb);
    for (int i = 0; i < 3; i++) {
      ra[i] = na[i] * (0.5 * S);
      rb[i] = nb[i] * (-0.5 * S);
    }
  }
  td_vd w[3];
  vcross_kin(w, &a[10], ra);
  for (int i = 0; i < 3; i++) {
    o[i] = a[i] + ra[i];
    o[7 + i] = a[7 + i] + w[i];
    o[10 + i] = a[10 + i];
  }
  vcross_kin(w, &b[10], rb);
  for (int i = 0; i < 3; i++) {
    o[13 + i] = b[i] + rb[i];
    o[20 + i] = b[7 + i] + w[i];
    o[23 + i] = b[10 + i];
  }
  for (int i = 0; i < 4; i++) {
    o[3 + i] = a[3 + i];
    o[16 + i] = b[3 + i];
  }
  vst_row((double *)in, TD_JIS, o, 26);
}

/* Joints 0 .. n-2 of a tube of n segments. */
static void joint_inputs_batch(const tubedem_body_state *seg, size_t n, double S, tubedem_joint_input *in)
{
  const size_t nj = n > 0 ? n - 1 : 0;
  if (nj < TD_W) {
    TD_TAIL_OR_NARROWER(nj)->joint_inputs(seg, n, S, in);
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
