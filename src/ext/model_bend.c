/*
 * The bending test run with a model: a measured test turned into a bend
 * def, the rig's displacement, the model's extensions set up as joint law,
 * contact laws and tube stiffnesses, and a specimen drawn from a model's
 * population. Written against the public headers only.
 */
#include <math.h>
#include <string.h>

#include "tubedem/host.h"
#include "tubedem/model_file.h"

tubedem_status tubedem_bend_def_from_measurement(const tubedem_measurement *m, size_t test,
                                                 int accelerated, tubedem_bend_def *def,
                                                 tubedem_error *err)
{
  if (!m || !def || def->struct_size < sizeof *def)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "bend_def_from_measurement: NULL argument or def not initialised");
  if (test >= m->n_tests)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "bend_def_from_measurement: test %zu: expected < %zu", test,
                             m->n_tests);
  const tubedem_measurement_test *t = &m->tests[test];
  double dmax = 0;
  size_t imax = 0;
  for (size_t i = 0; i < t->n; i++)
    if (t->displacement[i] > dmax) {
      dmax = t->displacement[i];
      imax = i;
    }
  if (!(dmax > 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "test '%s': largest displacement %g mm: expected > 0", t->name,
                             dmax * 1e3);
  def->span = t->span;
  def->tube.outer_diameter = tubedem_measurement_get_outer_diameter(m, test);
  def->tube.wall = tubedem_measurement_get_wall(m, test);
  def->tube.youngs_modulus = tubedem_measurement_get_youngs_modulus(m, test);
  def->tube.poisson = m->poisson;
  def->tube.mass_per_length = tubedem_measurement_get_mass_per_length(m, test);
  def->tube.length = tubedem_measurement_get_tube_length(m, test);
  def->support_radius = m->support_radius;
  def->plunger_radius = m->plunger_radius;
  def->friction_support = m->friction_support;
  def->max_travel = dmax;
  double last = t->displacement[t->n - 1];
  def->unload_travel = -1;
  def->unload_stop_at_zero = 0;
  if (imax + 1 < t->n && dmax - last > fmax(0.02 * dmax, 5e-5)) {
    /* 1.5 mm below the last point: a rig model may add that much
     * displacement at the end of unloading; the run stops anyway once the
     * plunger has lost the tube. */
    def->unload_travel = fmax(0.0, last - 1.5e-3);
    def->unload_stop_at_zero = 1;
  }
  /* fine enough that interpolating the recorded curve at the measured
   * displacements adds far less than a transducer's noise, even at the
   * sharp buckling peak; recording costs little next to the steps */
  def->sample_travel = fmin(dmax / 1000.0, 1e-5);
  if (accelerated)
    tubedem_bend_def_accelerate(def);
  else {
    def->unload_ramp = 0;
    def->tube.inertia_scale = 1;
    def->rate = t->rate;
  }
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

double tubedem_model_rig_displacement(const tubedem_model *m, double travel, double force,
                                      double force_max)
{
  if (!m)
    return travel;
  double d = travel;
  if (m->extensions & (1u << TUBEDEM_EXT_RIG_COMPLIANCE))
    d += m->ext[TUBEDEM_EXT_RIG_COMPLIANCE][0] * force;
  if (m->extensions & (1u << TUBEDEM_EXT_SEATING)) {
    double g = m->ext[TUBEDEM_EXT_SEATING][0], fs = m->ext[TUBEDEM_EXT_SEATING][1];
    d += g * (1.0 - exp(-fmax(force_max, 0.0) / fs));
  }
  return d;
}

tubedem_status tubedem_model_bend_run(const tubedem_model *model, const tubedem_bend_def *def,
                                      double test_rate, tubedem_bend_sample *samples, size_t cap,
                                      size_t *count, double *displacement,
                                      tubedem_bend_result *result, tubedem_error *err)
{
  if (!def || def->struct_size < sizeof *def)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model_bend_run: def not initialised");
  if (def->tube.law || def->support_contact || def->plunger_contact)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "model_bend_run: def->tube.law, support_contact and plunger_contact "
                             "must be NULL (the model provides them)");
  tubedem_status s = tubedem_model_check(model, err);
  if (s != TUBEDEM_OK)
    return s;
  if (!(test_rate >= 0) || !isfinite(test_rate))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "model_bend_run: test_rate = %g m/s: expected >= 0", test_rate);
  if (test_rate == 0)
    test_rate = def->rate;
  const unsigned x = model->extensions;
  tubedem_bend_def d = *def;
  d.bending = model->bending;
  tubedem_joint_law *law = NULL;
  tubedem_contact_model *plunger = NULL;
  const unsigned joint_exts = (1u << TUBEDEM_EXT_PLASTIC_HINGE) |
                              (1u << TUBEDEM_EXT_VISCOELASTIC) |
                              (1u << TUBEDEM_EXT_PRE_PEAK_YIELD) | (1u << TUBEDEM_EXT_FRACTURE);
  if (x & (1u << TUBEDEM_EXT_CONTACT_STIFFNESS)) {
    /* Eq. 17's radial stiffness as the tube would derive it, times the factor */
    tubedem_tube_def td = d.tube;
    tubedem_joint_law *tmp = NULL;
    s = tubedem_joint_law_create(tubedem_joint_law_type_combined(), &d.bending, NULL, &tmp, err);
    if (s != TUBEDEM_OK)
      return s;
    td.law = tmp;
    td.length = td.length > 0 ? td.length : d.span + 2.0 * td.outer_diameter;
    td.k_radial = 0;
    tubedem_tube_info info;
    s = tubedem_tube_derive(&td, &info, err);
    tubedem_joint_law_destroy(tmp);
    if (s != TUBEDEM_OK)
      return s;
    d.tube.k_radial = model->ext[TUBEDEM_EXT_CONTACT_STIFFNESS][0] * info.k_radial;
  }
  if (x & joint_exts) {
    /* The world derives cb from the damping ratio for built-in laws only:
     * derive it with the combined law, then hand it to the extended law. */
    tubedem_joint_law *tmp = NULL;
    s = tubedem_joint_law_create(tubedem_joint_law_type_combined(), &d.bending, NULL, &tmp, err);
    if (s != TUBEDEM_OK)
      return s;
    tubedem_tube_def td = d.tube;
    td.law = tmp;
    td.length = td.length > 0 ? td.length : d.span + 2.0 * td.outer_diameter;
    tubedem_tube_info info;
    s = tubedem_tube_derive(&td, &info, err);
    tubedem_joint_law_destroy(tmp);
    if (s != TUBEDEM_OK)
      return s;
    tubedem_extended_law_params ep;
    tubedem_extended_law_params_init(&ep, sizeof ep);
    ep.bending = d.bending;
    ep.bending.cb = info.cb;
    if (x & (1u << TUBEDEM_EXT_PLASTIC_HINGE))
      ep.hinge = model->ext[TUBEDEM_EXT_PLASTIC_HINGE][0];
    if (x & (1u << TUBEDEM_EXT_VISCOELASTIC))
      ep.rate_factor = pow(test_rate / TUBEDEM_VISCO_REFERENCE_RATE,
                           model->ext[TUBEDEM_EXT_VISCOELASTIC][0]);
    if (x & (1u << TUBEDEM_EXT_PRE_PEAK_YIELD))
      ep.yield_moment = model->ext[TUBEDEM_EXT_PRE_PEAK_YIELD][0];
    if (x & (1u << TUBEDEM_EXT_FRACTURE)) {
      ep.fracture_angle = model->ext[TUBEDEM_EXT_FRACTURE][0];
      ep.fracture_residual = model->ext[TUBEDEM_EXT_FRACTURE][1];
    }
    s = tubedem_joint_law_create(tubedem_joint_law_type_extended(), &ep, NULL, &law, err);
    if (s != TUBEDEM_OK)
      return s;
    d.tube.law = law;
    d.tube.flags &= ~(unsigned)TUBEDEM_TUBE_CB_FROM_RATIO;
  }
  if (x & (1u << TUBEDEM_EXT_SUPPORT_FRICTION))
    d.friction_support = model->ext[TUBEDEM_EXT_SUPPORT_FRICTION][0];
  if (x & (1u << TUBEDEM_EXT_PLASTIC_DENTING)) {
    tubedem_plastic_dent_params pp;
    tubedem_plastic_dent_params_init(&pp, sizeof pp);
    pp.base.k_n = d.contact_stiffness;
    pp.base.friction = d.friction_plunger;
    pp.base.gamma_t = d.gamma_t;
    pp.yield_force = model->ext[TUBEDEM_EXT_PLASTIC_DENTING][0];
    pp.ratio = model->ext[TUBEDEM_EXT_PLASTIC_DENTING][1];
    s = tubedem_contact_model_create(tubedem_contact_law_type_plastic_dent(), &pp, NULL, &plunger,
                                     err);
    if (s != TUBEDEM_OK) {
      tubedem_joint_law_destroy(law);
      return s;
    }
    d.plunger_contact = plunger;
  }
  size_t n = 0;
  s = tubedem_bend_run(&d, samples, cap, &n, result, err);
  if (count)
    *count = n;
  if (displacement) {
    double fmax_ = 0;
    for (size_t i = 0; i < n; i++) {
      if (samples[i].force > fmax_)
        fmax_ = samples[i].force;
      displacement[i] =
          tubedem_model_rig_displacement(model, samples[i].travel, samples[i].force, fmax_);
    }
  }
  tubedem_joint_law_destroy(law);
  tubedem_contact_model_destroy(plunger);
  return s;
}

/* Standard normal deviate from a SplitMix64 stream (Box-Muller). */
static double draw_normal(uint64_t *state)
{
  double u[2];
  for (int k = 0; k < 2; k++) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    u[k] = ((double)(z >> 11) + 0.5) * 0x1.0p-53;
  }
  return sqrt(-2.0 * log(u[0])) * cos(2.0 * 3.14159265358979323846 * u[1]);
}

tubedem_status tubedem_model_draw(const tubedem_model *model, uint64_t seed,
                                  tubedem_model *specimen, tubedem_error *err)
{
  if (!specimen || specimen->struct_size < sizeof *specimen)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "model_draw: specimen is NULL or not initialised");
  tubedem_status s = tubedem_model_check(model, err);
  if (s != TUBEDEM_OK)
    return s;
  tubedem_model m = *model;
  m.struct_size = sizeof m;
  const unsigned v = 1u << TUBEDEM_EXT_SPECIMEN_VARIABILITY;
  if (m.extensions & v) {
    /* lognormal factors whose coefficient of variation is the model's:
     * sigma^2 = ln(1 + cv^2), median 1 */
    uint64_t st = seed ^ 0x73706563696d656eull;
    const double cvk = m.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][0];
    const double cvt = m.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][1];
    const double fk = exp(sqrt(log1p(cvk * cvk)) * draw_normal(&st));
    const double ft = exp(sqrt(log1p(cvt * cvt)) * draw_normal(&st));
    m.bending.kb *= fk;
    m.bending.theta_b *= ft;
    m.bending.theta_b2 *= ft;
    m.extensions &= ~v;
    m.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][0] = 0;
    m.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][1] = 0;
  }
  *specimen = m;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}
