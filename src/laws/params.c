/* Parameters of the built-in laws, their checks, and the closed forms of
 * Eq. 6 (ovalisation) and Eqs. 10-14 (flattening by buckling). */
#include <math.h>
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "laws/section.h"

#define TD_DEG (TD_PI / 180.0)

tubedem_status tubedem_bending_params_init(tubedem_bending_params *p, size_t struct_size)
{
  if (!p || struct_size < sizeof *p)
    return TUBEDEM_E_INVALID;
  memset(p, 0, sizeof *p);
  p->struct_size = sizeof *p;
  p->kb = 0.945e6;
  p->cb = 0.0;
  p->p_ov = 0.0029;
  p->theta_b = 1.21 * TD_DEG;
  p->b = 112.4;
  p->theta_b2 = 2.13 * TD_DEG;
  p->b2 = 0.0176;
  p->pivot = TUBEDEM_PIVOT_CENTROID;
  return TUBEDEM_OK;
}

tubedem_status tubedem_i_bending_check(const void *params, const tubedem_joint_def *def, int features,
                                int min_springs, int spring_multiple, tubedem_error *err)
{
  const tubedem_bending_params *p = params;
  TD_TRY(td_check_null(err, "params", p));
  if (p->struct_size < sizeof *p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "params struct_size = %zu: expected >= %zu (call "
                             "tubedem_bending_params_init)",
                             p->struct_size, sizeof *p);
  TD_TRY(td_check_nonneg(err, "kb", p->kb, "N/m"));
  TD_TRY(td_check_nonneg(err, "cb", p->cb, "N s/m"));
  if (features & TD_SEC_OVAL)
    TD_TRY(td_check_nonneg(err, "p_ov", p->p_ov, "1/m^2"));
  if (features & TD_SEC_BUCKLE) {
    TD_TRY(td_check_nonneg(err, "theta_b", p->theta_b, "rad"));
    TD_TRY(td_check_pos(err, "b", p->b, "rad/rad"));
    TD_TRY(td_check_pos(err, "theta_b2", p->theta_b2, "rad"));
    TD_TRY(td_check_pos(err, "b2", p->b2, "rad"));
    if (!(p->theta_b2 > p->theta_b))
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "theta_b2 = %g rad: expected > theta_b = %g rad (Eq. 11 follows Eq. 10)",
                               p->theta_b2, p->theta_b);
    if (p->pivot != TUBEDEM_PIVOT_CENTROID && p->pivot != TUBEDEM_PIVOT_CENTRE)
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "pivot = %d: expected TUBEDEM_PIVOT_CENTROID (0) or "
                               "TUBEDEM_PIVOT_CENTRE (1)",
                               p->pivot);
  }
  if (def) {
    TD_TRY(tubedem_joint_def_check(def, err));
    if (def->n_springs < min_springs || def->n_springs % spring_multiple != 0 ||
        def->n_springs > 4096)
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "n_springs = %d: this law needs a multiple of %d between %d and 4096",
                               def->n_springs, spring_multiple, min_springs);
  }
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

double tubedem_ovalisation_xi(double p_ov, const tubedem_joint_def *def, double d_max)
{
  if (!def)
    return NAN;
  double r = def->outer_radius, s = def->segment_length;
  double xi = p_ov * r * r * d_max * d_max / (s * s);
  /* the cap must not turn a NaN into 1: NaN fails every comparison */
  return xi >= 1.0 ? 1.0 : xi;
}

double tubedem_buckling_delta(const tubedem_bending_params *p, const tubedem_joint_def *def,
                              double theta)
{
  if (!p || !def || isnan(theta))
    return NAN; /* a NaN angle would otherwise read as "below theta_b" */
  /* Eq. 11's constants only where it applies: a user's law calling this
   * per joint pays no library call below theta_b and one (Eq. 10's cos)
   * up to theta_b2, as before they were kept per law */
  double cs[2] = {0.0, 0.0};
  if (theta > p->theta_b2)
    td_buckling_phase2_cs(p, cs);
  return td_buckling_delta_cs(p, def, theta, cs);
}
