/*
 * Lane template (batches.inl, after kick_drift_lanes.inl): a force
 * evaluation's start for TD_W segments of a tube at once: gravity as the
 * force, no torque, and the axis end points (kernels/body.h's
 * td_body_segment_ends). No branch; the outputs overwrite, so the last batch is
 * moved back over segments already done. tests/test_batch.c compares bit
 * for bit.
 */

static void segment_setup_lanes(const tubedem_body_state *seg, double half, const double *gmass,
                                const double *g, tubedem_body_force *f, double *ends)
{
  const double *ps = (const double *)seg;
  double *pf = (double *)f;
  const td_vd q[4] = {vld(ps + TD_BS(rot, 0), TD_SS), vld(ps + TD_BS(rot, 1), TD_SS),
                      vld(ps + TD_BS(rot, 2), TD_SS), vld(ps + TD_BS(rot, 3), TD_SS)};
  td_vd n[3];
  vaxis(q, n);
  const td_vd gm = vld(gmass, 1), zero = vsplat(0.0);
  /* by rows (vst_row), as section_finish_any stores */
  td_vd fr[TD_FS], er[6];
  for (int i = 0; i < 3; i++) {
    fr[TD_BF(force, i)] = g[i] * gm;
    fr[TD_BF(torque, i)] = zero;
    const td_vd p = vld(ps + TD_BS(pos, i), TD_SS);
    er[i] = p - half * n[i];
    er[3 + i] = p + half * n[i];
  }
  vst_row(pf, TD_FS, fr, TD_FS);
  vst_row(ends, 6, er, 6);
}

static void segment_setup_batch(const tubedem_body_state *seg, size_t n, double half, const double *gmass,
                                const double *g, tubedem_body_force *f, double *ends)
{
  if (n < TD_W) {
    TD_TAIL_OR_NARROWER(n)->segment_setup(seg, n, half, gmass, g, f, ends);
    return;
  }
  for (size_t i = 0;; i += TD_W) {
    if (i + TD_W > n)
      i = n - TD_W;
    segment_setup_lanes(&seg[i], half, &gmass[i], g, &f[i], &ends[6 * i]);
    if (i + TD_W == n)
      break;
  }
  vleave();
}
