/*
 * The rigid-body kernels, inline: the integrator's kick and drift, a
 * segment's axis and end points, a joint's input from its two segments, one
 * body's share of a contact force, the finiteness check. world/body.c and
 * world/tube.c wrap them as the public kernels of host.h
 * (tubedem_body_kick(), tubedem_body_drift(), tubedem_body_segment_ends(),
 * tubedem_tube_joint_input()), the scalar variant of simd/ loops over them,
 * the batched variants fall back on them, and the world's step inlines the
 * very same functions, so that a body's kick and
 * drift run on a copy in registers instead of through memory (the public
 * calls work in place on a struct the caller just wrote, and reading it
 * back stalls on store forwarding). One source, so the host's loop and the
 * world's give the same bits (tests/test_world.c checks it).
 *
 * Segments are axisymmetric (inertia I1 about a diameter, I3 about the axis),
 * so the free rotation between kicks has a closed form (the symmetric top):
 * with L the world angular momentum and n the body axis,
 *   omega = L / I1 + (1/I3 - 1/I1) (L . n) n,
 *   R(t) = exp(t [L]x / I1) R(0) exp(t (L . n)(1/I3 - 1/I1) [e_z]x).
 * Using it as the drift of a kick-drift-kick splitting gives a symplectic,
 * time-reversible scheme (Dullweber, Leimkuhler and McLachlan 1997) whose
 * orientation stays a unit quaternion up to round-off.
 */
#ifndef TUBEDEM_KERNELS_BODY_H
#define TUBEDEM_KERNELS_BODY_H

#include "core/mathx.h"
#include "tubedem/host.h"
#include "tubedem/joint_law.h"

static inline void td_axis_of(const double *q, double *n)
{
  /* third column of R(q) */
  double w = q[0], x = q[1], y = q[2], z = q[3];
  n[0] = 2 * (x * z + w * y);
  n[1] = 2 * (y * z - w * x);
  n[2] = 1 - 2 * (x * x + y * y);
}

/* End points of a segment's axis, centre -/+ half along body z (host.h's
 * tubedem_body_segment_ends). */
static inline void td_body_segment_ends(const tubedem_body_state *s, double half, double *p0, double *p1)
{
  double n[3];
  td_axis_of(s->rot, n);
  for (int i = 0; i < 3; i++) {
    p0[i] = s->pos[i] - half * n[i];
    p1[i] = s->pos[i] + half * n[i];
  }
}

/* One body's share of a contact force f at point p: sign +1 for body b
 * (the force acts on it), -1 for body a. tubedem_contact_scatter() is this
 * for b then a; the world's step calls it per segment, for its contacts in
 * pair order, so that threads own disjoint segments and the sums come out
 * in the same order (and bits) as the public kernel's serial loop. */
static inline void td_contact_scatter_one(const double *p, const double *force, double sign,
                                          const tubedem_body_state *s, tubedem_body_force *f)
{
  double r[3], t[3];
  v3_axpy(f->force, sign, force);
  v3_sub(r, p, s->pos);
  v3_cross(t, r, force);
  v3_axpy(f->torque, sign, t);
}

/* Field by field, not as a struct assignment: GCC copies a struct with
 * 16-byte moves, and a 16-byte load of two doubles just stored one at a time
 * cannot be forwarded from the store buffer (a stall of a dozen cycles per
 * load, the largest single cost of the drift before this). */
static inline void td_body_copy(tubedem_body_state *restrict d, const tubedem_body_state *restrict s)
{
  for (int i = 0; i < 3; i++) {
    d->pos[i] = s->pos[i];
    d->vel[i] = s->vel[i];
    d->omega[i] = s->omega[i];
  }
  for (int i = 0; i < 4; i++)
    d->rot[i] = s->rot[i];
}

/* A body's mass properties as the kernels use them for a half step h: the
 * divisions done once. The world keeps one per segment for its current dt;
 * the public kick and drift prepare theirs per call with this same function
 * (the same divisions as the kick used to do inline), so both give the same
 * bits. */
typedef struct td_body_inv {
  double hm, ht, ha; /* h / m, h / I1, h / I3 */
  double rho;        /* I3 / I1 */
  int kinematic;     /* infinite mass: moved by prescription only */
} td_body_inv;

/* What the kick reads (the public kick prepares only this)... */
static inline void td_body_prepare_kick(const tubedem_body_mass *m, double h, td_body_inv *p)
{
  p->kinematic = !isfinite(m->mass);
  p->hm = h / m->mass;
  p->ht = h / m->inertia_transverse;
  p->ha = h / m->inertia_axial;
}

/* ... what the drift reads (and the public drift only this) ... */
static inline void td_body_prepare_drift(const tubedem_body_mass *m, td_body_inv *p)
{
  p->kinematic = !isfinite(m->mass);
  p->rho = m->inertia_axial / m->inertia_transverse;
}

/* ... and both, for the world's per-segment copy. */
static inline void td_body_prepare(const tubedem_body_mass *m, double h, td_body_inv *p)
{
  td_body_prepare_kick(m, h, p);
  td_body_prepare_drift(m, p);
}

/*
 * The kick leaves the axis n alone, so omega(L + h tau) = omega + h I^-1 tau
 * with I^-1 tau = tau / I1 + (1/I3 - 1/I1) (tau . n) n: the same map as
 * L = L(omega) + h tau; omega = omega(L), without the round trip through L.
 */
static inline void td_body_kick(tubedem_body_state *s, const tubedem_body_force *f,
                                const td_body_inv *m)
{
  if (m->kinematic)
    return;
  const double hm = m->hm, ht = m->ht;
  for (int i = 0; i < 3; i++)
    s->vel[i] += hm * f->force[i];
  double n[3];
  td_axis_of(s->rot, n);
  const double k = (m->ha - ht) * v3_dot(f->torque, n);
  for (int i = 0; i < 3; i++)
    s->omega[i] += ht * f->torque[i] + k * n[i];
}

/* Unit quaternion of a rotation by angle a about body z: q_exp of (0, 0, a)
 * (the same coefficients, so the same bits), without the zero components. */
static inline void q_exp_z(double *q, double a)
{
  double s, c;
  q_exp_coeffs(a * a, &s, &c);
  q[0] = c; q[1] = 0.0; q[2] = 0.0; q[3] = s * a;
}

/*
 * Free symmetric top over dt. With n the axis and wn = omega . n:
 *   L / I1 = omega + (I3/I1 - 1) wn n,
 *   L . n = I3 wn, conserved by the motion (n turns about L), so the body
 *   spin rate is (L . n)(1/I3 - 1/I1) = wn (1 - I3/I1), and afterwards
 *   omega' = L / I1 + wn (1 - I3/I1) n'.
 * rho = I3/I1 comes prepared (td_body_prepare).
 */
static inline void td_body_drift(tubedem_body_state *s, const td_body_inv *m, double dt)
{
  v3_axpy(s->pos, dt, s->vel);
  if (m->kinematic) {
    /* kinematic: rotate rigidly with the prescribed omega. Not turning
     * (supports, a plunger), the rotation is the identity: nothing to do. */
    if (s->omega[0] == 0.0 && s->omega[1] == 0.0 && s->omega[2] == 0.0)
      return;
    double phi[3], dq[4];
    v3_scale(phi, s->omega, dt);
    q_exp(dq, phi);
    q_mul(s->rot, dq, s->rot);
    q_normalize(s->rot);
    return;
  }
  const double rho = m->rho;
  double n[3], lt[3];
  td_axis_of(s->rot, n);
  const double wn = v3_dot(s->omega, n);
  const double kl = (rho - 1.0) * wn;  /* L / I1 = omega + kl n */
  const double spin = (1.0 - rho) * wn; /* body spin rate about z */
  for (int i = 0; i < 3; i++)
    lt[i] = s->omega[i] + kl * n[i];
  double phi[3], qa[4], qb[4], t[4];
  v3_scale(phi, lt, dt);
  q_exp(qa, phi);
  q_exp_z(qb, dt * spin);
  /* t = rot qb with qb = (c, 0, 0, z) */
  const double *r = s->rot;
  t[0] = r[0] * qb[0] - r[3] * qb[3];
  t[1] = r[1] * qb[0] + r[2] * qb[3];
  t[2] = r[2] * qb[0] - r[1] * qb[3];
  t[3] = r[0] * qb[3] + r[3] * qb[0];
  q_mul(s->rot, qa, t);
  q_normalize_near_unit(s->rot);
  td_axis_of(s->rot, n);
  for (int i = 0; i < 3; i++)
    s->omega[i] = lt[i] + spin * n[i];
}

/* x - x is 0 for every finite x and NaN for NaN and infinities, so one sum
 * tells whether all of them are finite, without a branch per value. Summed
 * as a tree (depth 5), not a chain of 19 dependent additions: this runs for
 * every body every step. */
static inline double td_nf(double x) { return x - x; }
static inline int td_body_finite(const tubedem_body_state *s, const tubedem_body_force *f)
{
  double a = (td_nf(s->pos[0]) + td_nf(s->pos[1])) + (td_nf(s->pos[2]) + td_nf(s->vel[0]));
  double b = (td_nf(s->vel[1]) + td_nf(s->vel[2])) + (td_nf(s->omega[0]) + td_nf(s->omega[1]));
  double c = (td_nf(s->omega[2]) + td_nf(s->rot[0])) + (td_nf(s->rot[1]) + td_nf(s->rot[2]));
  double d = (td_nf(s->rot[3]) + td_nf(f->force[0])) + (td_nf(f->force[1]) + td_nf(f->force[2]));
  double e = (td_nf(f->torque[0]) + td_nf(f->torque[1])) + td_nf(f->torque[2]);
  return ((a + b) + (c + d)) + e == 0.0;
}

/* Finite (td_body_finite) and within world.h's limits of speed, spin and
 * coordinates: the comparisons are false for NaN too. */
static inline int td_body_sane(const tubedem_body_state *s, const tubedem_body_force *f)
{
  const double v2 = v3_dot(s->vel, s->vel), w2 = v3_dot(s->omega, s->omega);
  const double x2 = v3_dot(s->pos, s->pos);
  return td_body_finite(s, f) && v2 <= TUBEDEM_MAX_SPEED * TUBEDEM_MAX_SPEED &&
         w2 <= TUBEDEM_MAX_SPIN * TUBEDEM_MAX_SPIN && x2 <= TUBEDEM_MAX_COORD * TUBEDEM_MAX_COORD;
}

/* The joint input between segments a and b of length S (host.h's
 * tubedem_tube_joint_input): disk centres S/2 along the axes, the disks'
 * velocities. */
static inline void td_joint_input(const tubedem_body_state *restrict a, const tubedem_body_state *restrict b,
                               double S, tubedem_joint_input *restrict in)
{
  double na[3], nb[3], ra[3], rb[3], w[3];
  td_axis_of(a->rot, na);
  td_axis_of(b->rot, nb);
  v3_scale(ra, na, 0.5 * S);
  v3_scale(rb, nb, -0.5 * S);
  v3_add(in->pos_a, a->pos, ra);
  v3_add(in->pos_b, b->pos, rb);
  for (int i = 0; i < 4; i++) {
    in->rot_a[i] = a->rot[i];
    in->rot_b[i] = b->rot[i];
  }
  v3_cross(w, a->omega, ra);
  v3_add(in->vel_a, a->vel, w);
  v3_cross(w, b->omega, rb);
  v3_add(in->vel_b, b->vel, w);
  v3_copy(in->omega_a, a->omega);
  v3_copy(in->omega_b, b->omega);
}

#endif
