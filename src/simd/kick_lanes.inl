/*
 * Lane template (batches.inl, after kick_drift_lanes.inl): the second half
 * kick, td_body_kick (kernels/body.h), in place, and the finiteness check of
 * what it leaves, for TD_W bodies at once. A kinematic body's lane goes back
 * to the scalar kernel; the kick works in place, so kick_check's tail
 * shorter than TD_W goes to the variant's tail or the next narrower one
 * (kick_check_drift's is one batch moved back, see there). Then the two
 * fused: the kick and check, and the next step's kick and drift from the
 * values the kick leaves (kick_check_drift: the world's drift done ahead).
 * tests/test_batch.c compares bit for bit.
 */

/* The lanes beyond world.h's speed, spin or coordinate limits (or NaN), as
 * bits: td_body_sane's comparisons. */
static inline unsigned vout_of_limits(const td_vd *pos, const td_vd *vel, const td_vd *om)
{
  const td_vd v2 = vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2];
  const td_vd w2 = om[0] * om[0] + om[1] * om[1] + om[2] * om[2];
  const td_vd x2 = pos[0] * pos[0] + pos[1] * pos[1] + pos[2] * pos[2];
  return vmask_clear(v2 <= TUBEDEM_MAX_SPEED * TUBEDEM_MAX_SPEED) |
         vmask_clear(w2 <= TUBEDEM_MAX_SPIN * TUBEDEM_MAX_SPIN) |
         vmask_clear(x2 <= TUBEDEM_MAX_COORD * TUBEDEM_MAX_COORD);
}

/* Bodies 0..TD_W-1; returns the lanes with a non-finite value in the state
 * after the kick or in the force, or beyond the limits, as bits. */
static unsigned kick_check_lanes(tubedem_body_state *restrict s, const tubedem_body_force *restrict f,
                                 const td_body_inv *restrict m)
{
  double *ps = (double *)s;
  const double *pf = (const double *)f;
  td_vd pos[3], rot[4], vel[3], om[3], fo[3], tq[3];
  vload_body(ps, pf, pos, rot, vel, om, fo, tq);
  td_vd hm, ht, ha;
  unsigned kin = 0;
#define TD_M(l)                                                                                    \
  hm[l] = m[TD_ROW(l)].hm;                                                                         \
  ht[l] = m[TD_ROW(l)].ht;                                                                         \
  ha[l] = m[TD_ROW(l)].ha;                                                                         \
  kin |= (unsigned)(m[TD_ROW(l)].kinematic != 0) << (l);
  TD_EACH(TD_M)
#undef TD_M
  vkick(vel, om, rot, fo, tq, hm, ht, ha);
  if (kin) {
    /* kinematic bodies are not kicked: store their values unchanged */
    td_vm keep;
#define TD_K(l) keep[l] = (kin >> (l)) & 1u ? -1 : 0;
    TD_EACH(TD_K)
#undef TD_K
    for (int i = 0; i < 3; i++) {
      vel[i] = vsel(keep, vld(ps + TD_BS(vel, i), TD_SS), vel[i]);
      om[i] = vsel(keep, vld(ps + TD_BS(omega, i), TD_SS), om[i]);
    }
  }
  td_vd z = vsplat(0.0);
  for (int i = 0; i < 3; i++) {
    vst(ps + TD_BS(vel, i), TD_SS, vel[i]);
    vst(ps + TD_BS(omega, i), TD_SS, om[i]);
    z += (pos[i] - pos[i]) + (vel[i] - vel[i]) + (om[i] - om[i]) + (fo[i] - fo[i]) + (tq[i] - tq[i]);
  }
  for (int i = 0; i < 4; i++)
    z += rot[i] - rot[i];
  return vmask_clear(z == 0.0) | vout_of_limits(pos, vel, om);
}

/* Returns the first body with a non-finite value, or n. */
static size_t kick_check_batch(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m,
                               size_t n)
{
  size_t bad = n, i = 0;
  for (; i + TD_W <= n; i += TD_W) {
    unsigned b = kick_check_lanes(&s[i], &f[i], &m[i]);
    if (b && bad == n)
      bad = i + (size_t)__builtin_ctz(b); /* this file is GCC/Clang only */
  }
  vleave();
  if (i < n) {
    size_t t = TD_TAIL_OR_NARROWER(n - i)->kick_check(&s[i], &f[i], &m[i], n - i);
    if (bad == n && t < n - i)
      bad = i + t;
  }
  return bad;
}

/*
 * kick_check_lanes, then the next step's kick_drift_lanes from the values
 * it leaves, still in registers: the body is loaded once for the two
 * (the world's drift done ahead). *bad as kick_check_lanes returns; returns
 * the lanes whose drift the scalar kernel must redo from s (kinematic ones
 * among them: they are left unkicked, as kick_check_lanes leaves them).
 * The lanes set in `done` were kicked by an earlier call: they are left as
 * they are and only drifted again (from the same values, so to the same
 * bits), which lets a tail be one batch moved back.
 */
static unsigned kick_check_drift_lanes(tubedem_body_state *restrict s, const tubedem_body_force *restrict f,
                                       const td_body_inv *restrict m, double dt,
                                       tubedem_body_state *restrict s_next, unsigned done, unsigned *bad)
{
  double *ps = (double *)s;
  const double *pf = (const double *)f;
  td_vd pos[3], rot[4], vel[3], om[3], fo[3], tq[3];
  vload_body(ps, pf, pos, rot, vel, om, fo, tq);
  td_vd hm, ht, ha, rho;
  td_vm ok;
  vload_inv(m, &hm, &ht, &ha, &rho, &ok);
  td_vd vel0[3], om0[3];
  for (int i = 0; i < 3; i++) {
    vel0[i] = vel[i];
    om0[i] = om[i];
  }
  vkick(vel, om, rot, fo, tq, hm, ht, ha);
  /* kinematic bodies (ok clear) and those already kicked are not kicked */
  td_vm kick = ok;
  if (done) {
#define TD_D(l) kick[l] = (done >> (l)) & 1u ? 0 : kick[l];
    TD_EACH(TD_D)
#undef TD_D
  }
  td_vd z = vsplat(0.0);
  for (int i = 0; i < 3; i++) {
    vel[i] = vsel(kick, vel[i], vel0[i]);
    om[i] = vsel(kick, om[i], om0[i]);
    z += (pos[i] - pos[i]) + (vel[i] - vel[i]) + (om[i] - om[i]) + (fo[i] - fo[i]) + (tq[i] - tq[i]);
  }
  {
    const td_vd row[6] = {vel[0], vel[1], vel[2], om[0], om[1], om[2]};
    vst_row(ps + TD_BS(vel, 0), TD_SS, row, 6);
  }
  for (int i = 0; i < 4; i++)
    z += rot[i] - rot[i];
  *bad = (vmask_clear(z == 0.0) | vout_of_limits(pos, vel, om)) & ~done;
  return vkick_drift_store(pos, rot, vel, om, fo, tq, hm, ht, ha, rho, ok, dt, (double *)s_next);
}

/* Batches of TD_W; fewer than TD_W bodies go to the variant's tail or the
 * next narrower one.
 * A tail is one batch moved back to end at n: its first lanes, kicked
 * already, are not kicked again, only drifted again to the same bits (one
 * batch instead of a narrower kick and a moved-back drift: for the bending
 * test's 7 segments in batches of 4, 13% fewer of the kick's instructions,
 * callgrind). Lanes a batch
 * cannot render are redone by the scalar kernels, from s as the kick left
 * it. */
static size_t kick_check_drift_batch(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m,
                                     double dt, tubedem_body_state *s_next, size_t n)
{
  if (n < TD_W)
    return TD_TAIL_OR_NARROWER(n)->kick_check_drift(s, f, m, dt, s_next, n);
  size_t bad = n;
  for (size_t i = 0; i < n; i += TD_W) {
    /* the tail: moved back, its first lanes done */
    const size_t j = i + TD_W <= n ? i : n - TD_W;
    unsigned b;
    unsigned redo = kick_check_drift_lanes(&s[j], &f[j], &m[j], dt, &s_next[j], (1u << (i - j)) - 1u, &b);
    if (b && bad == n)
      bad = j + (size_t)__builtin_ctz(b);
    for (int l = 0; redo; l++, redo >>= 1)
      if (redo & 1u)
        kick_drift_one(&s[j + TD_ROW(l)], &f[j + TD_ROW(l)], &m[j + TD_ROW(l)], dt, &s_next[j + TD_ROW(l)]);
  }
  vleave();
  return bad;
}
