/*
 * The built-in contact laws, "linear" and "hertz". They share one parameter
 * block (tubedem_contact_params) and one kernel; only the elastic normal law
 * differs.
 *
 * Normal direction. The overlap d is taken by three springs in series: the
 * contact spring, and the radial (denting) springs of the two bodies (the
 * paper's radial spring-dampers, Eq. 17), so that a plunger dents a tube
 * before it bends it (Sec. 2.3). In series every spring carries the same
 * force F, and the overlap splits as d = d_c + F/k_dent_a + F/k_dent_b, d_c
 * being the contact spring's own share. A rigid body (k_dent = INFINITY)
 * takes no share; params->denting = 0 treats both bodies as rigid.
 *
 * Damping. A normal dashpot of coefficient c = 2 zeta sqrt(k_eff m_red) acts
 * on the normal relative velocity; k_eff is the tangent stiffness of the
 * whole series chain at the current overlap, so that zeta is the damping
 * ratio of the pair's small oscillation about where it is. The bodies' dent
 * dampers (c_dent, in parallel with k_dent) are folded into the same
 * dashpot, see dent_damping() (kernels/contact_law.h).
 *
 * No attraction. The total normal force (spring plus dashpot) is clamped to
 * >= 0: a dashpot on separating bodies would otherwise pull them together
 * just before they part, which no contact of dry solids does. The clamp only
 * ever removes dashpot force on separating bodies, so the dashpot still
 * never adds energy (its power is -c v_n^2 unclamped, and when clamped the
 * removed force -F_el acts on a separating velocity, power -F_el v_n <= 0).
 *
 * Tangential direction: Werner and Haff's law (Haff and Werner 1986), a
 * force opposing the slip velocity v_t, of magnitude gamma_t |v_t| capped at
 * Coulomb's mu F_n. It keeps no history (no tangential spring), so contacts
 * carry no state and the kernel is a pure function of its input.
 *
 * NaN propagation: every test below is written so that a NaN input reaches
 * the output (a comparison with NaN is false, so "if (x <= 0) return 0" lets
 * it through), and the kernel then reports TUBEDEM_E_NUMERIC instead of
 * silently calling a broken contact "no contact".
 */
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "kernels/contact_law.h"
#include "simd/simd.h"
#include "tubedem/contact_model.h"

/* Below this overlap the stiffness bound of the Hertz law is taken at the
 * floor: Hertz's tangent stiffness vanishes at first touch, and a bound of 0
 * would give an infinite stable time step to a contact that is about to
 * stiffen. 1 nm is far below any overlap that matters for a tube contact. */
#define TD_HERTZ_BOUND_FLOOR 1e-9

static void evaluate_law(const void *params, enum td_normal_law law, size_t count,
                         const tubedem_contact_input *in, tubedem_contact_output *out)
{
  const tubedem_contact_params *p = params;
  for (size_t i = 0; i < count; i++)
    td_contact_law_one(p, law, &in[i], &out[i]);
}

static void bound_law(const void *params, enum td_normal_law law, const tubedem_contact_input *in,
                      double *k, double *c)
{
  const tubedem_contact_params *p = params;
  double d = in->overlap;
  if (law == TD_LAW_HERTZ && d < TD_HERTZ_BOUND_FLOOR)
    d = TD_HERTZ_BOUND_FLOOR;
  if (law == TD_LAW_LINEAR)
    d = 1.0; /* the linear chain's stiffness does not depend on d: any d > 0 will do */
  td_normal el;
  normal_elastic(p, law, in, d, &el);
  *k = el.k_eff;
  /* Werner-Haff's tangential force is a damper too, and an explicit step
   * must resolve it as well as the normal dashpot: report the larger. */
  double cn = dashpot(p, in, el.k_eff);
  *c = (cn > p->gamma_t || isnan(cn)) ? cn : p->gamma_t; /* NaN passes on */
}

static tubedem_status check_common(const tubedem_contact_params *p, enum td_normal_law law,
                                   tubedem_error *err)
{
  TD_TRY(td_check_null(err, "params", p));
  if (p->struct_size < sizeof *p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "params struct_size = %zu: expected >= %zu (call "
                             "tubedem_contact_params_init)",
                             p->struct_size, sizeof *p);
  /* Each law checks the stiffness it uses; the other one is ignored. */
  if (law == TD_LAW_LINEAR)
    TD_TRY(td_check_pos(err, "k_n", p->k_n, "N/m"));
  else
    TD_TRY(td_check_pos(err, "youngs_modulus", p->youngs_modulus, "Pa"));
  TD_TRY(td_check_nonneg(err, "damping_ratio", p->damping_ratio, "(ratio)"));
  TD_TRY(td_check_nonneg(err, "friction", p->friction, "(Coulomb mu)"));
  TD_TRY(td_check_nonneg(err, "gamma_t", p->gamma_t, "N s/m"));
  if (p->denting != 0 && p->denting != 1)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "denting = %d: expected 0 or 1",
                             p->denting);
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */

static tubedem_status linear_check(const void *params, tubedem_error *err)
{
  return check_common(params, TD_LAW_LINEAR, err);
}
static void linear_evaluate(const void *params, size_t count, const tubedem_contact_input *in,
                            tubedem_contact_output *out)
{
  /* several contacts per vector register (simd/contact_lanes.inl, the same bits) */
  if (count > 1)
    tubedem_i_simd()->contact_linear(params, count, in, out);
  else
    evaluate_law(params, TD_LAW_LINEAR, count, in, out);
}
static void linear_bound(const void *params, const tubedem_contact_input *in, double *k, double *c)
{
  bound_law(params, TD_LAW_LINEAR, in, k, c);
}

static tubedem_status hertz_check(const void *params, tubedem_error *err)
{
  return check_common(params, TD_LAW_HERTZ, err);
}
static void hertz_evaluate(const void *params, size_t count, const tubedem_contact_input *in,
                           tubedem_contact_output *out)
{
  evaluate_law(params, TD_LAW_HERTZ, count, in, out);
}
static void hertz_bound(const void *params, const tubedem_contact_input *in, double *k, double *c)
{
  bound_law(params, TD_LAW_HERTZ, in, k, c);
}

static const tubedem_contact_law_type linear_type = {
    .struct_size = sizeof(tubedem_contact_law_type),
    .abi_version = TUBEDEM_CONTACT_LAW_ABI,
    .name = "linear",
    .params_size = sizeof(tubedem_contact_params),
    .check = linear_check,
    .evaluate = linear_evaluate,
    .stiffness_bound = linear_bound,
    .destroy = NULL,
};

static const tubedem_contact_law_type hertz_type = {
    .struct_size = sizeof(tubedem_contact_law_type),
    .abi_version = TUBEDEM_CONTACT_LAW_ABI,
    .name = "hertz",
    .params_size = sizeof(tubedem_contact_params),
    .check = hertz_check,
    .evaluate = hertz_evaluate,
    .stiffness_bound = hertz_bound,
    .destroy = NULL,
};

const tubedem_contact_law_type *tubedem_contact_law_type_linear(void) { return &linear_type; }
const tubedem_contact_law_type *tubedem_contact_law_type_hertz(void) { return &hertz_type; }
