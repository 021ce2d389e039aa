/*
 * A force evaluation's start for TD_W segments of a tube at once: gravity
 * as the force, no torque, and the axis end points (host.h's
 * tubedem_body_segment_ends); included by the variants' source files after
 * simd/kick_drift.h. No branch; the outputs overwrite, so the last batch is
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
  for (int i = 0; i < 3; i++) {
    vst(pf + TD_BF(force, i), TD_FS, g[i] * gm);
    vst(pf + TD_BF(torque, i), TD_FS, zero);
    const td_vd p = vld(ps + TD_BS(pos, i), TD_SS);
    vst(ends + i, 6, p - half * n[i]);
    vst(ends + 3 + i, 6, p + half * n[i]);
  }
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
