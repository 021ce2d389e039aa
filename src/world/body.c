/*
 * Rigid-body kernels: the integrator's kick and drift, and point velocities.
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
#include "core/mathx.h"
#include "tubedem/host.h"

static inline void axis_of(const double *q, double *n)
{
  /* third column of R(q) */
  double w = q[0], x = q[1], y = q[2], z = q[3];
  n[0] = 2 * (x * z + w * y);
  n[1] = 2 * (y * z - w * x);
  n[2] = 1 - 2 * (x * x + y * y);
}

static inline void angular_momentum(const tubedem_body_state *s, const tubedem_body_mass *m, double *L)
{
  double n[3];
  axis_of(s->rot, n);
  double wn = v3_dot(s->omega, n);
  for (int i = 0; i < 3; i++)
    L[i] = m->inertia_transverse * s->omega[i] + (m->inertia_axial - m->inertia_transverse) * wn * n[i];
}

/*
 * The kick leaves the axis n alone, so omega(L + h tau) = omega + h I^-1 tau
 * with I^-1 tau = tau / I1 + (1/I3 - 1/I1) (tau . n) n: the same map as
 * L = L(omega) + h tau; omega = omega(L), without the round trip through L.
 */
void tubedem_body_kick(tubedem_body_state *s, const tubedem_body_force *f, const tubedem_body_mass *m,
                       double h)
{
  if (!isfinite(m->mass))
    return; /* kinematic: moved by prescription only */
  /* three independent divisions: they overlap in the pipeline */
  const double hm = h / m->mass, ht = h / m->inertia_transverse, ha = h / m->inertia_axial;
  for (int i = 0; i < 3; i++)
    s->vel[i] += hm * f->force[i];
  double n[3];
  axis_of(s->rot, n);
  const double k = (ha - ht) * v3_dot(f->torque, n);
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
 * One division (I3/I1) instead of L's round trip through both inverses.
 */
void tubedem_body_drift(tubedem_body_state *s, const tubedem_body_mass *m, double dt)
{
  v3_axpy(s->pos, dt, s->vel);
  if (!isfinite(m->mass)) {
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
  const double rho = m->inertia_axial / m->inertia_transverse;
  double n[3], lt[3];
  axis_of(s->rot, n);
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
  axis_of(s->rot, n);
  for (int i = 0; i < 3; i++)
    s->omega[i] = lt[i] + spin * n[i];
}

double tubedem_body_kinetic_energy(const tubedem_body_state *s, const tubedem_body_mass *m)
{
  if (!isfinite(m->mass))
    return 0.0;
  double L[3];
  angular_momentum(s, m, L);
  return 0.5 * m->mass * v3_dot(s->vel, s->vel) + 0.5 * v3_dot(s->omega, L);
}

void tubedem_body_point_velocity(const tubedem_body_state *s, const double point[3], double v[3])
{
  double r[3], w[3];
  v3_sub(r, point, s->pos);
  v3_cross(w, s->omega, r);
  v3_add(v, s->vel, w);
}
