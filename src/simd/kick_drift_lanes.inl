/*
 * Lane template (batches.inl): td_body_kick + td_body_drift
 * (kernels/body.h), the step's first half, for TD_W bodies at once. Not
 * rendered (the lane goes back to the scalar kernel): a kinematic body, a
 * rotation above 0.01 rad in one step (sin and cos), an orientation far
 * from unit (the exact normalisation), NaN. tests/test_batch.c compares the
 * two bit for bit, those cases included.
 */
#include "kernels/body.h"

_Static_assert(sizeof(tubedem_body_state) == 13 * sizeof(double), "kick_drift: body state of 13 doubles");
_Static_assert(sizeof(tubedem_body_force) == 6 * sizeof(double), "kick_drift: body force of 6 doubles");

#define TD_BS(field, i) (offsetof(tubedem_body_state, field) / sizeof(double) + (i))
#define TD_BF(field, i) (offsetof(tubedem_body_force, field) / sizeof(double) + (i))

enum { TD_SS = sizeof(tubedem_body_state) / sizeof(double), TD_FS = sizeof(tubedem_body_force) / sizeof(double) };

/* What the kick and the drift read of TD_W consecutive bodies (ps: states,
 * pf: forces, as doubles): the states by rows (written a pass or a step
 * before, vld_row), the forces, just summed, field by field. */
static inline void vload_body(const double *ps, const double *pf, td_vd *pos, td_vd *rot, td_vd *vel,
                              td_vd *om, td_vd *fo, td_vd *tq)
{
  _Static_assert(TD_BS(pos, 0) == 0 && TD_BS(rot, 0) == 3 && TD_BS(vel, 0) == 7 && TD_BS(omega, 0) == 10,
                 "body state: pos, rot, vel, omega in this order");
  td_vd row[13];
  vld_row(ps, TD_SS, row, 13);
  for (int i = 0; i < 3; i++) {
    pos[i] = row[i];
    vel[i] = row[7 + i];
    om[i] = row[10 + i];
    fo[i] = vld(pf + TD_BF(force, i), TD_FS);
    tq[i] = vld(pf + TD_BF(torque, i), TD_FS);
  }
  for (int i = 0; i < 4; i++)
    rot[i] = row[3 + i];
}

/* td_body_kick's arithmetic (kinematic bodies left to the caller) */
static inline void vkick(td_vd *vel, td_vd *om, const td_vd *rot, const td_vd *fo, const td_vd *tq, td_vd hm,
                         td_vd ht, td_vd ha)
{
  for (int i = 0; i < 3; i++)
    vel[i] = vel[i] + hm * fo[i];
  td_vd n[3];
  vaxis(rot, n);
  const td_vd k = (ha - ht) * (tq[0] * n[0] + tq[1] * n[1] + tq[2] * n[2]);
  for (int i = 0; i < 3; i++)
    om[i] = om[i] + (ht * tq[i] + k * n[i]);
}

/* q_exp_coeffs (mathx.h) for the lanes with a2 < 1e-4; *ok clears the
 * others (the scalar kernel's sin/cos branch, and NaN). */
static inline void vexp_coeffs(td_vd a2, td_vd *s, td_vd *c, td_vm *ok)
{
  const td_vd h2 = 0.25 * a2;
  const td_vd s1 = 0.5 * (1.0 - h2 * (1.0 / 6.0));
  const td_vd c1 = 1.0 - 0.5 * h2;
  const td_vd s2 = 0.5 * (1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0))));
  const td_vd c2 =
      1.0 - 0.5 * h2 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0) * (1.0 - h2 * (1.0 / 56.0))));
  const td_vm tiny = a2 < 1e-8;
  *s = vsel(tiny, s1, s2);
  *c = vsel(tiny, c1, c2);
  *ok &= a2 < 1e-4;
}


/* The mass properties of bodies 0..TD_W-1, and in *ok the lanes that are
 * not kinematic (a kinematic body's drift goes back to the scalar kernel). */
static inline void vload_inv(const td_body_inv *restrict m, td_vd *hm, td_vd *ht, td_vd *ha, td_vd *rho,
                             td_vm *ok)
{
  _Static_assert(offsetof(td_body_inv, hm) == 0 && offsetof(td_body_inv, ht) == 8 &&
                     offsetof(td_body_inv, ha) == 16 && offsetof(td_body_inv, rho) == 24 &&
                     sizeof(td_body_inv) % sizeof(double) == 0,
                 "td_body_inv: hm, ht, ha, rho first");
  td_vd row[4];
  vld_row((const double *)m, sizeof(td_body_inv) / sizeof(double), row, 4);
  *hm = row[0];
  *ht = row[1];
  *ha = row[2];
  *rho = row[3];
#define TD_M(l) (*ok)[l] = m[TD_ROW(l)].kinematic ? 0 : -1;
  TD_EACH(TD_M)
#undef TD_M
}

/* td_body_kick then td_body_drift of bodies in registers (pos, rot, vel,
 * om; forces fo, tq), stored to po. Returns the lanes the scalar kernel
 * must redo (ok clear, or a rare branch), as bits. */
static inline __attribute__((always_inline)) unsigned vkick_drift_store(td_vd *pos, const td_vd *rot, td_vd *vel, td_vd *om, const td_vd *fo,
                                         const td_vd *tq, td_vd hm, td_vd ht, td_vd ha, td_vd rho, td_vm ok,
                                         double dt, double *po)
{
  vkick(vel, om, rot, fo, tq, hm, ht, ha);
  td_vd n[3];
  vaxis(rot, n);
  td_vd n0 = n[0], n1 = n[1], n2 = n[2];

  /* td_body_drift, free-body branch */
  for (int i = 0; i < 3; i++)
    pos[i] = pos[i] + dt * vel[i];
  const td_vd wn = om[0] * n0 + om[1] * n1 + om[2] * n2;
  const td_vd kl = (rho - 1.0) * wn;
  const td_vd spin = (1.0 - rho) * wn;
  td_vd lt[3], phi[3];
  lt[0] = om[0] + kl * n0;
  lt[1] = om[1] + kl * n1;
  lt[2] = om[2] + kl * n2;
  for (int i = 0; i < 3; i++)
    phi[i] = lt[i] * dt;
  td_vd sa, ca, sb, cb;
  vexp_coeffs(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2], &sa, &ca, &ok);
  const td_vd az = dt * spin;
  vexp_coeffs(az * az, &sb, &cb, &ok);
  const td_vd qa0 = ca, qa1 = sa * phi[0], qa2 = sa * phi[1], qa3 = sa * phi[2];
  const td_vd qb0 = cb, qb3 = sb * az;
  const td_vd t0 = rot[0] * qb0 - rot[3] * qb3;
  const td_vd t1 = rot[1] * qb0 + rot[2] * qb3;
  const td_vd t2 = rot[2] * qb0 - rot[1] * qb3;
  const td_vd t3 = rot[0] * qb3 + rot[3] * qb0;
  /* q_mul(rot, qa, t) */
  td_vd w = qa0 * t0 - qa1 * t1 - qa2 * t2 - qa3 * t3;
  td_vd x = qa0 * t1 + qa1 * t0 + qa2 * t3 - qa3 * t2;
  td_vd y = qa0 * t2 - qa1 * t3 + qa2 * t0 + qa3 * t1;
  td_vd z = qa0 * t3 + qa1 * t2 - qa2 * t1 + qa3 * t0;
  /* q_normalize_near_unit, series branch */
  const td_vd e = (w * w + x * x + y * y + z * z) - 1.0;
  ok &= (e < 1e-6) & (e > -1e-6);
  const td_vd inv = 1.0 - e * (0.5 - 0.375 * e);
  w *= inv;
  x *= inv;
  y *= inv;
  z *= inv;
  {
    const td_vd q[4] = {w, x, y, z};
    vaxis(q, n);
    n0 = n[0], n1 = n[1], n2 = n[2];
  }
  om[0] = lt[0] + spin * n0;
  om[1] = lt[1] + spin * n1;
  om[2] = lt[2] + spin * n2;

  const td_vd row[13] = {pos[0], pos[1], pos[2], w, x, y, z, vel[0], vel[1], vel[2], om[0], om[1], om[2]};
  vst_row(po, TD_SS, row, 13);
  return vmask_clear(ok);
}

/* Bodies 0..TD_W-1 of s0, f0, m to s1. Returns the lanes the scalar kernel
 * must redo, as bits. */
static unsigned kick_drift_lanes(const tubedem_body_state *restrict s0, const tubedem_body_force *restrict f0,
                                 const td_body_inv *restrict m, double dt, tubedem_body_state *restrict s1)
{
  const double *ps = (const double *)s0, *pf = (const double *)f0;
  td_vd pos[3], rot[4], vel[3], om[3], fo[3], tq[3];
  vload_body(ps, pf, pos, rot, vel, om, fo, tq);
  td_vd hm, ht, ha, rho;
  td_vm ok;
  vload_inv(m, &hm, &ht, &ha, &rho, &ok);
  return vkick_drift_store(pos, rot, vel, om, fo, tq, hm, ht, ha, rho, ok, dt, (double *)s1);
}

static void kick_drift_one(const tubedem_body_state *s0, const tubedem_body_force *f0, const td_body_inv *m,
                           double dt, tubedem_body_state *s1)
{
  tubedem_body_state s;
  td_body_copy(&s, s0);
  td_body_kick(&s, f0, m);
  td_body_drift(&s, m, dt);
  td_body_copy(s1, &s);
}

/* Batches of TD_W, the last one moved back to end at n (its first lanes
 * recompute bodies already done, to the same bits); fewer than TD_W bodies
 * go to the variant's tail or the next narrower one (TD_TAIL_OR_NARROWER,
 * lanes.h). */
static void kick_drift_batch(const tubedem_body_state *s0, const tubedem_body_force *f0,
                             const td_body_inv *m, double dt, tubedem_body_state *s1, size_t n)
{
  if (n < TD_W) {
    TD_TAIL_OR_NARROWER(n)->kick_drift(s0, f0, m, dt, s1, n);
    return;
  }
  for (size_t i = 0;; i += TD_W) {
    if (i + TD_W > n)
      i = n - TD_W;
    unsigned redo = kick_drift_lanes(&s0[i], &f0[i], &m[i], dt, &s1[i]);
    for (int l = 0; redo; l++, redo >>= 1)
      if (redo & 1u)
        kick_drift_one(&s0[i + TD_ROW(l)], &f0[i + TD_ROW(l)], &m[i + TD_ROW(l)], dt, &s1[i + TD_ROW(l)]);
    if (i + TD_W == n)
      break;
  }
  vleave();
}
