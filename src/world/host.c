/*
 * host.h's kernels, the pieces the world's step is made of and a host's
 * own stepping calls in the same order: a body's kick, drift, kinetic
 * energy, point velocity and segment ends (wrapping kernels/body.h), a
 * joint's input and scatter and a tube's joint forces, a contact's input
 * and scatter.
 */
#include <string.h>

#include "core/mathx.h"
#include "joint/joint_internal.h"
#include "kernels/body.h"
#include "simd/simd.h"
#include "world/world_private.h"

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

void tubedem_body_segment_ends(const tubedem_body_state *s, double half, double p0[3], double p1[3])
{
  td_body_segment_ends(s, half, p0, p1);
}

/* Static versions for tubedem_tube_joint_forces: calls to the interposable
 * public symbols could not be inlined. */
void tubedem_tube_joint_input(const tubedem_body_state *a, const tubedem_body_state *b, double S,
                              tubedem_joint_input *in)
{
  td_joint_input(a, b, S, in);
}

static inline void joint_scatter(const tubedem_joint_input *in, const tubedem_body_state *a,
                                 const tubedem_body_state *b, const tubedem_joint_output *o,
                                 tubedem_body_force *fa, tubedem_body_force *fb)
{
  double r[3], t[3];
  v3_axpy(fa->force, 1.0, o->force_a);
  v3_sub(r, in->pos_a, a->pos);
  v3_cross(t, r, o->force_a);
  v3_add(t, t, o->torque_a);
  v3_axpy(fa->torque, 1.0, t);
  v3_axpy(fb->force, 1.0, o->force_b);
  v3_sub(r, in->pos_b, b->pos);
  v3_cross(t, r, o->force_b);
  v3_add(t, t, o->torque_b);
  v3_axpy(fb->torque, 1.0, t);
}

void tubedem_tube_joint_scatter(const tubedem_joint_input *in, const tubedem_body_state *a,
                                const tubedem_body_state *b, const tubedem_joint_output *o,
                                tubedem_body_force *fa, tubedem_body_force *fb)
{
  joint_scatter(in, a, b, o, fa, fb);
}

tubedem_status tubedem_tube_joint_forces(const tubedem_tube_info *info, size_t n,
                                         const tubedem_body_state *seg, const void *state_in,
                                         void *state_out, tubedem_joint_input *work_in,
                                         tubedem_joint_output *work_out, tubedem_body_force *forces)
{
  if (!info || !seg || !forces || (n > 1 && (!work_in || !work_out)))
    return TUBEDEM_E_INVALID;
  if (n < 2)
    return TUBEDEM_OK;
  size_t nj = n - 1;
  /* td_joint_input of each adjacent pair, batched (simd/joint_input_lanes.inl) */
  tubedem_i_simd()->joint_inputs(seg, n, info->segment_length, work_in);
  tubedem_status s =
      tubedem_joint_evaluate(info->law, &info->joint, nj, work_in, state_in, state_out, work_out);
  if (s != TUBEDEM_OK && s != TUBEDEM_E_NUMERIC)
    return s;
  for (size_t j = 0; j < nj; j++)
    joint_scatter(&work_in[j], &seg[j], &seg[j + 1], &work_out[j], &forces[j], &forces[j + 1]);
  return s;
}

tubedem_status tubedem_i_tube_joint_forces_kin(const tubedem_tube_info *info, size_t n,
                                               const tubedem_body_state *seg, const void *state_in,
                                               void *state_out, const tubedem_joint_input *work_in,
                                               const tubedem_joint_kinematics *kin,
                                               tubedem_joint_output *work_out, tubedem_body_force *forces)
{
  if (n < 2)
    return TUBEDEM_OK;
  size_t nj = n - 1;
  tubedem_status s = tubedem_i_joint_evaluate_kin(info->law, &info->joint, nj, kin, state_in, state_out, work_out);
  for (size_t j = 0; j < nj; j++)
    joint_scatter(&work_in[j], &seg[j], &seg[j + 1], &work_out[j], &forces[j], &forces[j + 1]);
  return s;
}

void tubedem_contact_input_make(const tubedem_contact_geometry *g, const tubedem_body_state *a,
                                double radius_a, double mass_a, double k_dent_a, double c_dent_a,
                                const tubedem_body_state *b, double radius_b, double mass_b,
                                double k_dent_b, double c_dent_b, tubedem_contact_input *in)
{
  double va[3], vb[3];
  v3_copy(in->point, g->point);
  v3_copy(in->normal, g->normal);
  in->overlap = g->overlap;
  tubedem_body_point_velocity(a, g->point, va);
  tubedem_body_point_velocity(b, g->point, vb);
  v3_sub(in->rel_vel, vb, va);
  in->radius_a = radius_a;
  in->radius_b = radius_b;
  in->k_dent_a = k_dent_a;
  in->k_dent_b = k_dent_b;
  in->c_dent_a = c_dent_a;
  in->c_dent_b = c_dent_b;
  in->mass_a = mass_a;
  in->mass_b = mass_b;
}

void tubedem_contact_scatter(const tubedem_contact_input *in, const tubedem_contact_output *o,
                             const tubedem_body_state *a, const tubedem_body_state *b,
                             tubedem_body_force *fa, tubedem_body_force *fb)
{
  td_contact_scatter_one(in->point, o->force, 1.0, b, fb);
  if (fa && a)
    td_contact_scatter_one(in->point, o->force, -1.0, a, fa);
}
