/* Rigid-body kernels: the integrator's kick and drift (kernels/body.h), and
 * point velocities. */
#include "kernels/body.h"

static inline void angular_momentum(const tubedem_body_state *s, const tubedem_body_mass *m, double *L)
{
  double n[3];
  td_axis_of(s->rot, n);
  double wn = v3_dot(s->omega, n);
  for (int i = 0; i < 3; i++)
    L[i] = m->inertia_transverse * s->omega[i] + (m->inertia_axial - m->inertia_transverse) * wn * n[i];
}

void tubedem_body_kick(tubedem_body_state *s, const tubedem_body_force *f, const tubedem_body_mass *m,
                       double h)
{
  td_body_inv p;
  td_body_prepare_kick(m, h, &p);
  td_body_kick(s, f, &p);
}

void tubedem_body_drift(tubedem_body_state *s, const tubedem_body_mass *m, double dt)
{
  td_body_inv p;
  td_body_prepare_drift(m, &p);
  td_body_drift(s, &p, dt);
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
