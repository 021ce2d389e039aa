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

static void axis_of(const double *q, double *n)
{
  /* third column of R(q) */
  double w = q[0], x = q[1], y = q[2], z = q[3];
  n[0] = 2 * (x * z + w * y);
  n[1] = 2 * (y * z - w * x);
  n[2] = 1 - 2 * (x * x + y * y);
}

static void angular_momentum(const tubedem_body_state *s, const tubedem_body_mass *m, double *L)
{
  double n[3];
  axis_of(s->rot, n);
  double wn = v3_dot(s->omega, n);
  for (int i = 0; i < 3; i++)
    L[i] = m->inertia_transverse * s->omega[i] + (m->inertia_axial - m->inertia_transverse) * wn * n[i];
}

/* omega from L given the inverse inertias (the step's hot path multiplies
 * rather than divides). */
static void omega_from_l(const double *L, const double *n, double inv_t, double inv_a, double *w)
{
  double l3 = v3_dot(L, n);
  double k = (inv_a - inv_t) * l3;
  for (int i = 0; i < 3; i++)
    w[i] = L[i] * inv_t + k * n[i];
}

void tubedem_body_kick(tubedem_body_state *s, const tubedem_body_force *f, const tubedem_body_mass *m,
                       double h)
{
  if (!isfinite(m->mass))
    return; /* kinematic: moved by prescription only */
  double hm = h / m->mass;
  for (int i = 0; i < 3; i++)
    s->vel[i] += hm * f->force[i];
  double L[3], n[3];
  angular_momentum(s, m, L);
  v3_axpy(L, h, f->torque);
  axis_of(s->rot, n);
  omega_from_l(L, n, 1.0 / m->inertia_transverse, 1.0 / m->inertia_axial, s->omega);
}

void tubedem_body_drift(tubedem_body_state *s, const tubedem_body_mass *m, double dt)
{
  v3_axpy(s->pos, dt, s->vel);
  double L[3], n[3];
  if (!isfinite(m->mass)) {
    /* kinematic: rotate rigidly with the prescribed omega */
    double phi[3], dq[4];
    v3_scale(phi, s->omega, dt);
    q_exp(dq, phi);
    q_mul(s->rot, dq, s->rot);
    q_normalize(s->rot);
    return;
  }
  const double inv_t = 1.0 / m->inertia_transverse, inv_a = 1.0 / m->inertia_axial;
  angular_momentum(s, m, L);
  axis_of(s->rot, n);
  double l3 = v3_dot(L, n);
  double spin = l3 * (inv_a - inv_t);
  double phi[3], qa[4], qb[4], t[4];
  v3_scale(phi, L, dt * inv_t);
  q_exp(qa, phi);
  double ez[3] = {0, 0, dt * spin};
  q_exp(qb, ez);
  q_mul(t, qa, s->rot);
  q_mul(s->rot, t, qb);
  q_normalize(s->rot);
  axis_of(s->rot, n);
  omega_from_l(L, n, inv_t, inv_a, s->omega);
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
