/*
 * Candidate extensions of the model (see tubedem/extensions.h): their
 * identifiers and parameters, the "extended" joint law and the
 * "plastic_dent" contact law. Both laws are written against the public
 * plug-in interfaces only: they call the built-in laws' own vtables, so the
 * baseline physics has one copy.
 */
#include <math.h>
#include <string.h>

#include "tubedem/extensions.h"

typedef struct ext_row {
  const char *name;
  const char *summary;
  int n;
  tubedem_extension_param_info p[TUBEDEM_EXT_MAX_PARAMS];
} ext_row;

/* Bounds: wide enough for copper and PVC tubes of Table 1 on a common
 * universal testing machine, narrow enough that a fit stays physical. */
static const ext_row rows[TUBEDEM_EXT_COUNT] = {
    {"rig_compliance",
     "the load train (crosshead, load cell, plunger) deforms in series with the tube, so the "
     "recorded displacement runs ahead of the plunger by a compliance times the force",
     1,
     {{"compliance_mm_per_kN", 1e-6, 0.0, 1e-5, 0.0, 0}}},
    {"seating",
     "the tube settles on its supports before it carries load, a toe region that shifts the "
     "whole curve to larger displacement by a gap taken up at low force",
     2,
     {{"gap_mm", 1e-3, 0.0, 3e-3, 0.0, 0}, {"force_N", 1.0, 0.3, 100.0, 5.0, 1}}},
    {"plastic_hinge",
     "the buckled hinges deform plastically, so on unloading the force reaches zero at a "
     "permanent set instead of near the start",
     1,
     {{"hinge", 1.0, 0.0, 0.9, 0.0, 0}}},
    {"viscoelastic",
     "the bending moments grow with the loading rate as (rate / 1 mm/s)^n, as a viscoelastic "
     "material does; only tests at different rates show it",
     1,
     {{"rate_exponent", 1.0, 0.0, 0.3, 0.0, 0}}},
    {"pre_peak_yield",
     "the material yields before the tube buckles, rounding the rise and lowering the peak "
     "below what elastic bending up to the buckle gives",
     1,
     {{"yield_moment_Nm", 1.0, 1e-3, 500.0, 500.0, 1}}},
    {"support_friction",
     "the supports hold the tube with another friction coefficient than the header's, which "
     "changes the support reactions' horizontal part",
     1,
     {{"mu", 1.0, 0.0, 1.5, 0.4, 0}}},
    {"plastic_denting",
     "the cross-section under the plunger dents plastically beyond a yield force, adding "
     "displacement at high force that elastic denting does not give",
     2,
     {{"yield_force_N", 1.0, 2.0, 3000.0, 3000.0, 1}, {"ratio", 1.0, 0.05, 1.0, 1.0, 0}}},
    {"contact_stiffness",
     "the cross-section dents under the plunger and the supports more or less easily than Eq. 17 "
     "says, which changes the initial stiffness of short spans more than of long ones",
     1,
     {{"factor", 1.0, 0.02, 100.0, 1.0, 1}}},
    {"fracture",
     "the specimen breaks: a joint that reaches a bending angle cracks and keeps only part of "
     "its strength, so the force drops suddenly where the model would go on",
     2,
     {{"angle_deg", 3.14159265358979323846 / 180.0, 0.5 * 3.14159265358979323846 / 180.0,
       0.5 * 3.14159265358979323846, 0.5 * 3.14159265358979323846, 1},
      {"residual", 1.0, 0.0, 1.0, 1.0, 0}}},
    {"specimen_variability",
     "the specimens of one family differ: each test has its own kb and buckling thresholds, "
     "spread about the family's median by more than the noise can explain",
     2,
     {{"kb_cv", 1.0, 0.0, 2.0, 0.0, 0}, {"threshold_cv", 1.0, 0.0, 2.0, 0.0, 0}}},
};

const char *tubedem_extension_name(int ext)
{
  return ext >= 0 && ext < TUBEDEM_EXT_COUNT ? rows[ext].name : NULL;
}

int tubedem_extension_find(const char *name)
{
  if (!name)
    return -1;
  for (int i = 0; i < TUBEDEM_EXT_COUNT; i++)
    if (!strcmp(rows[i].name, name))
      return i;
  return -1;
}

const char *tubedem_extension_summary(int ext)
{
  return ext >= 0 && ext < TUBEDEM_EXT_COUNT ? rows[ext].summary : NULL;
}

int tubedem_extension_param_count(int ext)
{
  return ext >= 0 && ext < TUBEDEM_EXT_COUNT ? rows[ext].n : 0;
}

tubedem_status tubedem_extension_param(int ext, int k, tubedem_extension_param_info *info)
{
  if (!info || ext < 0 || ext >= TUBEDEM_EXT_COUNT || k < 0 || k >= rows[ext].n)
    return TUBEDEM_E_INVALID;
  *info = rows[ext].p[k];
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* The extended joint law                                                   */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_extended_law_params_init(tubedem_extended_law_params *p,
                                                size_t struct_size)
{
  if (!p || struct_size < sizeof *p)
    return TUBEDEM_E_INVALID;
  memset(p, 0, sizeof *p);
  p->struct_size = sizeof *p;
  tubedem_bending_params_init(&p->bending, sizeof p->bending);
  p->hinge = 0;
  p->rate_factor = 1;
  p->yield_moment = INFINITY;
  p->fracture_angle = INFINITY;
  p->fracture_residual = 0;
  return TUBEDEM_OK;
}

static tubedem_status ext_check(const void *params, const tubedem_joint_def *def,
                                tubedem_error *err)
{
  const tubedem_extended_law_params *p = params;
  if (!p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "extended law: params is NULL");
  if (p->struct_size < sizeof *p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "extended law: params struct_size = %zu: expected >= %zu",
                             p->struct_size, sizeof *p);
  if (!(p->hinge >= 0 && p->hinge < 1))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "extended law: hinge = %g: expected 0 <= hinge < 1", p->hinge);
  if (!(isfinite(p->rate_factor) && p->rate_factor > 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "extended law: rate_factor = %g: expected a finite value > 0",
                             p->rate_factor);
  if (!(p->yield_moment > 0)) /* INFINITY allowed, NaN refused */
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "extended law: yield_moment = %g N m: expected > 0 or INFINITY",
                             p->yield_moment);
  if (!(p->fracture_angle > 0)) /* INFINITY allowed, NaN refused */
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "extended law: fracture_angle = %g rad: expected > 0 or INFINITY",
                             p->fracture_angle);
  if (!(p->fracture_residual >= 0 && p->fracture_residual <= 1))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "extended law: fracture_residual = %g: expected 0 <= value <= 1",
                             p->fracture_residual);
  return tubedem_joint_law_type_combined()->check(&p->bending, def, err);
}

static void ext_init_state(const void *params, const tubedem_joint_def *def, void *state)
{
  const tubedem_extended_law_params *p = params;
  tubedem_extended_state *s = state;
  memset(s, 0, sizeof *s);
  const tubedem_joint_law_type *c = tubedem_joint_law_type_combined();
  if (c->init_state)
    c->init_state(&p->bending, def, &s->buckling);
}

static void scale_output(tubedem_joint_output *o, double g)
{
  for (int k = 0; k < 3; k++) {
    o->force_a[k] *= g;
    o->force_b[k] *= g;
    o->torque_a[k] *= g;
    o->torque_b[k] *= g;
    o->moment[k] *= g;
  }
  o->bend_moment *= g;
  o->energy *= g;
}

static void ext_evaluate(const void *params, const tubedem_joint_def *def, size_t count,
                         const tubedem_joint_kinematics *kin, const void *state_in,
                         void *state_out, tubedem_joint_output *out)
{
  const tubedem_extended_law_params *p = params;
  const tubedem_joint_law_type *comb = tubedem_joint_law_type_combined();
  const tubedem_extended_state *sin_ = state_in;
  tubedem_extended_state *sout = state_out;
  const double onset = 2.0 * p->bending.theta_b; /* relative angle at theta_b */
  for (size_t i = 0; i < count; i++) {
    tubedem_extended_state s = sin_[i];
    const tubedem_joint_kinematics *k = &kin[i];
    /* Hinge: plastic rotation grows with the largest angle past the onset. */
    if (p->hinge > 0 && k->alpha > s.alpha_max) {
      double grow = p->hinge * (fmax(k->alpha - onset, 0.0) - fmax(s.alpha_max - onset, 0.0));
      if (grow > 0 && k->alpha > 0) {
        s.beta_p[0] += grow * k->bend[0] / k->alpha;
        s.beta_p[1] += grow * k->bend[1] / k->alpha;
      }
    }
    if (k->alpha > s.alpha_max)
      s.alpha_max = k->alpha;
    tubedem_joint_kinematics ke = *k;
    if (p->hinge > 0) {
      ke.bend[0] = k->bend[0] - s.beta_p[0];
      ke.bend[1] = k->bend[1] - s.beta_p[1];
      ke.rotvec[0] = ke.bend[0];
      ke.rotvec[1] = ke.bend[1];
      ke.alpha = hypot(ke.bend[0], ke.bend[1]);
      if (ke.alpha > 0) {
        ke.compress_dir[0] = ke.bend[1] / ke.alpha;
        ke.compress_dir[1] = -ke.bend[0] / ke.alpha;
      } else {
        ke.compress_dir[0] = 1.0;
        ke.compress_dir[1] = 0.0;
      }
    }
    tubedem_joint_output o;
    memset(&o, 0, sizeof o);
    comb->evaluate(&p->bending, def, 1, &ke, &sin_[i].buckling, &s.buckling, &o);
    double g = p->rate_factor;
    if (isfinite(p->yield_moment)) {
      /* the kernel fills bend_moment after the law: take it from the moment */
      double m = g * hypot(o.moment[0], o.moment[1]) / p->yield_moment;
      const double q = TUBEDEM_YIELD_SHARPNESS;
      g /= pow(1.0 + pow(m, q), 1.0 / q);
    }
    if (k->alpha >= p->fracture_angle)
      s.broken = 1;
    if (s.broken)
      g *= p->fracture_residual;
    scale_output(&o, g);
    tubedem_joint_output *r = &out[i];
    for (int j = 0; j < 3; j++) {
      r->force_a[j] += o.force_a[j];
      r->force_b[j] += o.force_b[j];
      r->torque_a[j] += o.torque_a[j];
      r->torque_b[j] += o.torque_b[j];
      r->moment[j] += o.moment[j];
    }
    r->bend_moment += o.bend_moment;
    r->energy += o.energy;
    /* observables of the real joint, not of its elastic part */
    r->alpha = k->alpha;
    r->theta = 0.5 * k->alpha;
    r->d_max = 2.0 * def->outer_radius * sin(0.5 * k->alpha);
    r->xi = o.xi;
    r->delta = o.delta;
    sout[i] = s;
  }
}

static void ext_bound(const void *params, const tubedem_joint_def *def, double *k_rot,
                      double *c_rot)
{
  const tubedem_extended_law_params *p = params;
  const tubedem_joint_law_type *comb = tubedem_joint_law_type_combined();
  comb->stiffness_bound(&p->bending, def, k_rot, c_rot);
  /* the yield saturation only lowers the tangent; the rate factor scales it */
  double g = fmax(p->rate_factor, 1.0);
  *k_rot *= g;
  *c_rot *= g;
}

static const tubedem_joint_law_type extended_type = {
    .struct_size = sizeof(tubedem_joint_law_type),
    .abi_version = TUBEDEM_JOINT_LAW_ABI,
    .name = "extended",
    .params_size = sizeof(tubedem_extended_law_params),
    .state_size = sizeof(tubedem_extended_state),
    .check = ext_check,
    .init_state = ext_init_state,
    .evaluate = ext_evaluate,
    .destroy = NULL,
    .stiffness_bound = ext_bound,
    .springs = NULL,
};

const tubedem_joint_law_type *tubedem_joint_law_type_extended(void) { return &extended_type; }

/* ------------------------------------------------------------------------ */
/* The plastic-dent contact law                                             */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_plastic_dent_params_init(tubedem_plastic_dent_params *p,
                                                size_t struct_size)
{
  if (!p || struct_size < sizeof *p)
    return TUBEDEM_E_INVALID;
  memset(p, 0, sizeof *p);
  p->struct_size = sizeof *p;
  tubedem_contact_params_init(&p->base, sizeof p->base);
  p->yield_force = 100.0;
  p->ratio = 1.0;
  return TUBEDEM_OK;
}

static tubedem_status dent_check(const void *params, tubedem_error *err)
{
  const tubedem_plastic_dent_params *p = params;
  if (!p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "plastic_dent: params is NULL");
  if (p->struct_size < sizeof *p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "plastic_dent: params struct_size = %zu: expected >= %zu",
                             p->struct_size, sizeof *p);
  if (!(isfinite(p->yield_force) && p->yield_force > 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "plastic_dent: yield_force = %g N: expected a finite value > 0",
                             p->yield_force);
  if (!(p->ratio > 0 && p->ratio <= 1))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "plastic_dent: ratio = %g: expected 0 < ratio <= 1", p->ratio);
  return tubedem_contact_law_type_linear()->check(&p->base, err);
}

static void dent_evaluate(const void *params, size_t count, const tubedem_contact_input *in,
                          tubedem_contact_output *out)
{
  const tubedem_plastic_dent_params *p = params;
  tubedem_contact_law_type_linear()->evaluate(&p->base, count, in, out);
  for (size_t i = 0; i < count; i++) {
    double fn = out[i].normal_force;
    if (!(fn > p->yield_force))
      continue;
    double g = (p->yield_force + p->ratio * (fn - p->yield_force)) / fn;
    for (int k = 0; k < 3; k++)
      out[i].force[k] *= g;
    out[i].normal_force *= g;
    out[i].tangential_force *= g;
    out[i].energy *= g;
  }
}

static void dent_bound(const void *params, const tubedem_contact_input *in, double *k, double *c)
{
  const tubedem_plastic_dent_params *p = params;
  /* softening only: the linear law's bound holds */
  tubedem_contact_law_type_linear()->stiffness_bound(&p->base, in, k, c);
}

static const tubedem_contact_law_type dent_type = {
    .struct_size = sizeof(tubedem_contact_law_type),
    .abi_version = TUBEDEM_CONTACT_LAW_ABI,
    .name = "plastic_dent",
    .params_size = sizeof(tubedem_plastic_dent_params),
    .check = dent_check,
    .evaluate = dent_evaluate,
    .stiffness_bound = dent_bound,
    .destroy = NULL,
};

const tubedem_contact_law_type *tubedem_contact_law_type_plastic_dent(void) { return &dent_type; }
