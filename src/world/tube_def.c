/*
 * A tube's def and what it derives (host.h, world.h): defaults and checks
 * of tubedem_tube_def, the masses, inertias, joint def and denting springs
 * (tubedem_tube_derive), and the straight initial states.
 *
 * Which length enters Eqs. 15 and 17 (model.md Sec. 5, "decide"): the
 * segment's. The axial springs of the n - 1 joints act in series, so each
 * gets the stiffness of one segment length of tube, E A / S (the paper's
 * "divide the tube's total by the number of springs" would make a tube
 * softer the finer it is cut). The denting springs of the segments act in
 * parallel along the tube, so each segment carries Eq. 17 with L = S, which
 * is the tube's total divided by the number of segments.
 */
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "tubedem/host.h"
#include "joint/joint_internal.h"
#include "kernels/body.h"

tubedem_status tubedem_tube_def_init(tubedem_tube_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->outer_diameter = 0.00824;
  def->wall = 0.00064;
  def->length = 0.2;
  def->n_segments = 7;
  def->n_springs = 20;
  def->youngs_modulus = 120e9;
  def->poisson = 0.34;
  def->density = 8960.0;
  def->inertia_scale = 1.0;
  def->axis[0] = 1.0;
  return TUBEDEM_OK;
}

static tubedem_status check_tube_def(const tubedem_tube_def *d, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "tube def", d));
  if (d->struct_size < sizeof *d)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "tube def struct_size = %zu: expected >= %zu (call tubedem_tube_def_init)",
                             d->struct_size, sizeof *d);
  TD_TRY(td_check_pos(err, "outer_diameter", d->outer_diameter, "m"));
  TD_TRY(td_check_pos(err, "wall", d->wall, "m"));
  if (!(d->wall <= 0.5 * d->outer_diameter))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "wall = %g m: expected at most the radius %g m (equal: a solid rod)",
                             d->wall, 0.5 * d->outer_diameter);
  TD_TRY(td_check_pos(err, "length", d->length, "m"));
  if (d->n_segments < 1 || d->n_segments > 1000000)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "n_segments = %d: expected 1 to 1000000",
                             d->n_segments);
  TD_TRY(td_check_pos(err, "youngs_modulus", d->youngs_modulus, "Pa"));
  if (!isfinite(d->poisson) || d->poisson <= -1.0 || d->poisson >= 0.5)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "poisson = %g: expected -1 < nu < 0.5",
                             d->poisson);
  TD_TRY(td_check_nonneg(err, "mass_per_length", d->mass_per_length, "kg/m"));
  if (d->mass_per_length == 0)
    TD_TRY(td_check_pos(err, "density", d->density, "kg/m^3"));
  if (!isfinite(d->inertia_scale) || d->inertia_scale < 1.0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "inertia_scale = %g: expected a finite value >= 1",
                             d->inertia_scale);
  TD_TRY(td_check_null(err, "law", d->law));
  if (d->flags & ~(unsigned)(TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "flags = 0x%x: unknown bits", d->flags);
  if (d->flags && !tubedem_i_joint_law_bending(d->law))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "flags = 0x%x: deriving kb or cb needs a built-in law, not '%s'",
                             d->flags, tubedem_joint_law_get_name(d->law));
  TD_TRY(td_check_nonneg(err, "damping_ratio", d->damping_ratio, ""));
  TD_TRY(td_check_nonneg(err, "k_trans", d->k_trans, "N/m"));
  TD_TRY(td_check_nonneg(err, "k_twist", d->k_twist, "N m/rad"));
  if (isnan(d->k_radial) || d->k_radial < 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "k_radial = %g N/m: expected >= 0 (0: Eq. 17; INFINITY: rigid)", d->k_radial);
  for (int i = 0; i < 3; i++)
    if (!isfinite(d->origin[i]) || !isfinite(d->axis[i]) || !isfinite(d->velocity[i]))
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "origin, axis and velocity must be finite");
  if (!(v3_norm(d->origin) + 0.5 * d->length <= TUBEDEM_MAX_COORD))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "origin = (%g, %g, %g) m, length %g m: the tube must lie within "
                             "TUBEDEM_MAX_COORD = %g m of the world's origin",
                             d->origin[0], d->origin[1], d->origin[2], d->length, TUBEDEM_MAX_COORD);
  if (!(v3_norm(d->velocity) <= TUBEDEM_MAX_SPEED))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "velocity = (%g, %g, %g) m/s: expected a speed <= TUBEDEM_MAX_SPEED = %g m/s",
                             d->velocity[0], d->velocity[1], d->velocity[2], TUBEDEM_MAX_SPEED);
  if (!(v3_norm(d->axis) > 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "axis = (%g, %g, %g): expected a non-zero vector",
                             d->axis[0], d->axis[1], d->axis[2]);
  if (!isfinite(d->roll))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "roll = %g rad: expected finite", d->roll);
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_derive(const tubedem_tube_def *d, tubedem_tube_info *info, tubedem_error *err)
{
  TD_TRY(check_tube_def(d, err));
  TD_TRY(td_check_null(err, "info", info));
  tubedem_tube_info t;
  memset(&t, 0, sizeof t);
  t.struct_size = sizeof t;
  const double r = 0.5 * d->outer_diameter, ri = r - d->wall;
  const double area = TD_PI * (r * r - ri * ri);
  const double S = d->length / d->n_segments;
  const double mpl = d->mass_per_length > 0 ? d->mass_per_length : d->density * area;
  const double m = mpl * S;
  t.n_segments = d->n_segments;
  t.n_joints = d->n_segments - 1;
  t.segment_length = S;
  t.gravity_mass = m;
  t.segment_mass = m * d->inertia_scale;
  /* thin-walled hollow cylinder */
  t.inertia_axial = t.segment_mass * 0.5 * (r * r + ri * ri);
  t.inertia_transverse = t.segment_mass * (3.0 * (r * r + ri * ri) + S * S) / 12.0;
  t.outer_radius = r;

  const double E = d->youngs_modulus, G = E / (2.0 * (1.0 + d->poisson));
  const double I = 0.25 * TD_PI * (r * r * r * r - ri * ri * ri * ri);
  const double zeta = d->damping_ratio;

  tubedem_joint_def_init(&t.joint, sizeof t.joint);
  t.joint.outer_radius = r;
  t.joint.wall = d->wall;
  t.joint.segment_length = S;
  t.joint.n_springs = d->n_springs;
  t.joint.k_trans = d->k_trans > 0 ? d->k_trans : E * area / S;              /* Eq. 15, L = S */
  t.joint.k_twist = d->k_twist > 0 ? d->k_twist : G * 2.0 * I / S;           /* G J / S, J = 2 I */
  t.joint.c_trans = 2.0 * zeta * sqrt(t.joint.k_trans * 0.5 * t.segment_mass);
  t.joint.c_twist = 2.0 * zeta * sqrt(t.joint.k_twist * 0.5 * t.inertia_axial);
  /* Eq. 17 with L = S; pi/4 - 2/pi from the ring's bending under two line loads */
  double kr = S * E * pow(d->wall / r, 3) / (12.0 * (0.25 * TD_PI - 2.0 / TD_PI));
  t.k_radial = d->k_radial > 0 ? d->k_radial : kr;
  t.c_radial = isfinite(t.k_radial) ? 2.0 * zeta * sqrt(t.k_radial * t.segment_mass) : 0.0;

  t.kb = NAN;
  t.cb = NAN;
  t.law = d->law;
  const tubedem_bending_params *p = tubedem_i_joint_law_bending(d->law);
  if (p) {
    double half = 0.5 * d->n_springs * r * r;
    t.kb = (d->flags & TUBEDEM_TUBE_KB_FROM_EI) ? E * I / (half * S) : p->kb; /* kb = 2EI/(N r^2 S) */
    /* reduced inertia of the two segments turning about their joint */
    double i_joint = t.inertia_transverse + t.segment_mass * 0.25 * S * S;
    t.cb = (d->flags & TUBEDEM_TUBE_CB_FROM_RATIO) ? 2.0 * zeta * sqrt(t.kb * 0.5 * i_joint / half) : p->cb;
  }
  TD_TRY(tubedem_joint_def_check(&t.joint, err));
  *info = t;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* Orientation whose body z is `axis` and whose body x is turned by roll. */
static void frame_quat(const double *axis_in, double roll, double *q)
{
  double a[3];
  v3_scale(a, axis_in, 1.0 / v3_norm(axis_in));
  /* shortest rotation from e_z to a */
  double ez[3] = {0, 0, 1}, c[3];
  v3_cross(c, ez, a);
  double d = a[2];
  double q0[4];
  if (d < -1.0 + 1e-12) {
    q0[0] = 0; q0[1] = 1; q0[2] = 0; q0[3] = 0;
  } else {
    q0[0] = 1.0 + d; q0[1] = c[0]; q0[2] = c[1]; q0[3] = c[2];
    q_normalize(q0);
  }
  double rz[3] = {0, 0, roll}, qr[4];
  q_exp(qr, rz);
  q_mul(q, q0, qr);
  q_normalize(q);
}

tubedem_status tubedem_tube_initial_states(const tubedem_tube_def *d, tubedem_body_state *st, size_t n)
{
  TD_TRY(check_tube_def(d, NULL));
  if (!st || n != (size_t)d->n_segments)
    return TUBEDEM_E_INVALID;
  double a[3], q[4];
  v3_scale(a, d->axis, 1.0 / v3_norm(d->axis));
  frame_quat(a, d->roll, q);
  double S = d->length / d->n_segments;
  for (size_t i = 0; i < n; i++) {
    memset(&st[i], 0, sizeof st[i]);
    for (int k = 0; k < 3; k++) {
      st[i].pos[k] = d->origin[k] + ((double)i + 0.5) * S * a[k];
      st[i].vel[k] = d->velocity[k];
    }
    memcpy(st[i].rot, q, sizeof q);
  }
  return TUBEDEM_OK;
}
