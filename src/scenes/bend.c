/*
 * The three-point bending and denting test (Leblicq et al. 2015, Sec. 2.3)
 * built from the public world API: a tube, two support cylinders and a
 * plunger cylinder moved at a prescribed speed.
 */
#include <math.h>
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "tubedem/bend.h"
#include "tubedem/contact_model.h"
#include "tubedem/host.h"
#include "world/world_internal.h"

typedef struct table2_row {
  const char *label;
  int pvc;
  double span, D, t;                        /* m */
  double kb, p_ov, theta_b, b, theta_b2, b2; /* N/m, 1/m^2, deg, -, deg, rad */
} table2_row;

/* Tables 1 and 2 of the paper. */
static const table2_row table2[TUBEDEM_BEND_TABLE2_COUNT] = {
    {"Cu200-12.9", 0, 0.2, 8.24e-3, 0.64e-3, 0.945e6, 0.0029, 1.21, 112.4, 2.13, 0.0176},
    {"Cu200-13.4", 0, 0.2, 10.16e-3, 0.76e-3, 1.34e6, 0.0025, 1.22, 117.9, 1.97, 0.0143},
    {"Cu200-17.4", 0, 0.2, 15.05e-3, 0.86e-3, 1.592e6, 0.0024, 1.22, 144.3, 2.05, 0.0130},
    {"Cu300-12.9", 0, 0.3, 8.24e-3, 0.64e-3, 0.666e6, 0.0031, 2.64, 82.4, 3.31, 0.0166},
    {"Cu300-13.4", 0, 0.3, 10.16e-3, 0.76e-3, 1.20e6, 0.0022, 1.53, 123.8, 2.87, 0.0151},
    {"Cu300-17.4", 0, 0.3, 15.05e-3, 0.86e-3, 1.34e6, 0.0023, 1.23, 144.8, 2.73, 0.0132},
    {"PVC200-10.7", 1, 0.2, 16e-3, 1.49e-3, 0.242e6, 0.0032, 0.55, 107.3, 1.06, 0.0320},
    {"PVC200-12.3", 1, 0.2, 20e-3, 1.62e-3, 0.295e6, 0.0028, 0.49, 119.8, 0.98, 0.0249},
    {"PVC300-10.7", 1, 0.3, 16e-3, 1.49e-3, 0.241e6, 0.0031, 0.65, 123.8, 0.97, 0.0339},
    {"PVC300-12.3", 1, 0.3, 20e-3, 1.62e-3, 0.249e6, 0.0030, 0.85, 130.4, 1.02, 0.0294},
};

tubedem_status tubedem_bend_def_init(tubedem_bend_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->span = 0.2;
  tubedem_tube_def_init(&def->tube, sizeof def->tube);
  def->tube.length = 0;
  def->tube.damping_ratio = 0.2;
  def->tube.flags = TUBEDEM_TUBE_CB_FROM_RATIO;
  tubedem_bending_params_init(&def->bending, sizeof def->bending);
  def->support_radius = 0.01;
  def->plunger_radius = 0.01;
  def->friction_support = 0.4;
  def->friction_plunger = 0.4;
  def->contact_stiffness = 1e8;
  def->gamma_t = 200.0;
  def->rate = 1e-3;
  def->max_travel = 0.01;
  def->unload_travel = -1;
  def->sample_travel = 2e-5;
  def->dt = 0;
  def->dt_fraction = 0.5;
  return TUBEDEM_OK;
}

/* The inertia scale of the accelerated mode: 1000, or less for a tube
 * whose scaled first bending period would pass TD_ACCEL_PERIOD_MAX. The
 * period is a simply supported beam's with its mass lumped at mid-span,
 * 2 pi sqrt(s M / k), k = 48 E I / span^3. The cap is the largest of
 * Table 2's ten tubes at 1000 (PVC300-10.7, 0.339 s), the set the mode
 * reproduces the paper on. A PVC tube 30.87 x 2.84 mm on a 630 mm span
 * has 0.77 s, and after its snap at 1000 it fell between its supports (no
 * force from 34 mm on, where the same test at the true inertia keeps 32
 * N); at 194, its cap, it keeps 28 N (at 500: 24 N). */
#define TD_ACCEL_PERIOD_MAX 0.34 /* s */
static double accelerated_inertia_scale(const tubedem_bend_def *def)
{
  const tubedem_tube_def *t = &def->tube;
  const double D = t->outer_diameter, w = t->wall, di = D - 2.0 * w;
  const double area = 0.25 * TD_PI * (D * D - di * di);
  const double I = TD_PI / 64.0 * (D * D * D * D - di * di * di * di);
  const double mpl = t->mass_per_length > 0 ? t->mass_per_length : t->density * area;
  const double len = t->length > 0 ? t->length : def->span + 2.0 * D;
  const double k = 48.0 * t->youngs_modulus * I / (def->span * def->span * def->span);
  const double M = mpl * len;
  if (!(k > 0 && M > 0) || !isfinite(k / M))
    return 1000.0; /* an invalid def: the run refuses it and names the field */
  const double omega = TD_ACCEL_PERIOD_MAX / (2.0 * TD_PI);
  const double s = omega * omega * k / M; /* the scale whose period is the cap */
  return s >= 1000.0 ? 1000.0 : s <= 1.0 ? 1.0 : s;
}

tubedem_status tubedem_bend_def_accelerate(tubedem_bend_def *def)
{
  if (!def || def->struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  def->tube.inertia_scale = accelerated_inertia_scale(def);
  def->rate = 0.01;
  def->unload_ramp = def->unload_travel >= 0 ? 3e-4 : 0.0;
  /* the post-buckle path of the 1 mm/s test (see the fields' comments) */
  def->plunger_offset = 3e-4 * def->span;
  def->servo = 2.0;
  /* 0.9 of the critical step, not 0.5: the same curves within 0.06% of
   * the peak (RMS, Table 2's Cu200-12.9, Cu300-12.9, PVC200-10.7 and
   * PVC300-12.3 to 12 mm) in 0.55 of the steps */
  def->dt_fraction = 0.9;
  return TUBEDEM_OK;
}

const char *tubedem_bend_table2_label(int index)
{
  if (index < 0 || index >= TUBEDEM_BEND_TABLE2_COUNT)
    return NULL;
  return table2[index].label;
}

tubedem_status tubedem_bend_def_table2(tubedem_bend_def *def, int index)
{
  if (!def || def->struct_size < sizeof *def || index < 0 || index >= TUBEDEM_BEND_TABLE2_COUNT)
    return TUBEDEM_E_INVALID;
  const table2_row *r = &table2[index];
  const double deg = TD_PI / 180.0;
  def->span = r->span;
  def->tube.outer_diameter = r->D;
  def->tube.wall = r->t;
  def->tube.length = 0;
  def->tube.youngs_modulus = r->pvc ? 3.38e9 : 120e9; /* Table 1 */
  def->tube.poisson = r->pvc ? 0.38 : 0.34;
  def->tube.density = r->pvc ? 1400.0 : 8960.0;
  def->tube.mass_per_length = 0;
  def->bending.kb = r->kb;
  def->bending.p_ov = r->p_ov;
  def->bending.theta_b = r->theta_b * deg;
  def->bending.b = r->b;
  def->bending.theta_b2 = r->theta_b2 * deg;
  def->bending.b2 = r->b2;
  return TUBEDEM_OK;
}

/* The plunger's whole path: down to max_travel, and back up to
 * unload_travel when it unloads. */
static double bend_path(const tubedem_bend_def *d)
{
  return d->max_travel + (d->unload_travel >= 0 ? d->max_travel - d->unload_travel : 0.0);
}

static tubedem_status check_bend_def(const tubedem_bend_def *d, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "bend def", d));
  if (d->struct_size < sizeof *d)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "bend def struct_size = %zu: expected >= %zu (call tubedem_bend_def_init)",
                             d->struct_size, sizeof *d);
  TD_TRY(td_check_pos(err, "span", d->span, "m"));
  TD_TRY(td_check_pos(err, "support_radius", d->support_radius, "m"));
  TD_TRY(td_check_pos(err, "plunger_radius", d->plunger_radius, "m"));
  TD_TRY(td_check_nonneg(err, "friction_support", d->friction_support, ""));
  TD_TRY(td_check_nonneg(err, "friction_plunger", d->friction_plunger, ""));
  TD_TRY(td_check_pos(err, "contact_stiffness", d->contact_stiffness, "N/m"));
  TD_TRY(td_check_nonneg(err, "gamma_t", d->gamma_t, "N s/m"));
  TD_TRY(td_check_pos(err, "rate", d->rate, "m/s"));
  TD_TRY(td_check_pos(err, "max_travel", d->max_travel, "m"));
  if (!isfinite(d->unload_travel) || d->unload_travel >= d->max_travel)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "unload_travel = %g m: expected < 0 (no unloading) or 0 <= value < "
                             "max_travel = %g m",
                             d->unload_travel, d->max_travel);
  TD_TRY(td_check_pos(err, "sample_travel", d->sample_travel, "m"));
  TD_TRY(td_check_nonneg(err, "unload_ramp", d->unload_ramp, "m"));
  TD_TRY(td_check_nonneg(err, "servo", d->servo, ""));
  if (!(fabs(d->plunger_offset) < 0.5 * d->span))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "plunger_offset = %g m: expected |value| < span / 2 = %g m",
                             d->plunger_offset, 0.5 * d->span);
  TD_TRY(td_check_nonneg(err, "dt", d->dt, "s"));
  if (d->dt == 0 && !(d->dt_fraction > 0 && d->dt_fraction <= 0.9))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "dt_fraction = %g: expected 0 < value <= 0.9",
                             d->dt_fraction);
  double L = d->tube.length > 0 ? d->tube.length : d->span + 2.0 * d->tube.outer_diameter;
  if (!(L > d->span))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "tube.length = %g m: expected longer than the span %g m", L, d->span);
  if (d->tube.n_segments > TUBEDEM_BEND_MAX_JOINTS + 1)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "tube.n_segments = %d: expected at most %d",
                             d->tube.n_segments, TUBEDEM_BEND_MAX_JOINTS + 1);
  /* the run records one sample per sample_travel of the plunger's path: a
   * count that must fit, and a loop that must end */
  const double samples = bend_path(d) / d->sample_travel;
  if (!(samples <= TUBEDEM_BEND_MAX_SAMPLES))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "sample_travel = %g m: %g samples over the %g m of travel (max_travel "
                             "%g m, unload_travel %g m): expected at most %g",
                             d->sample_travel, samples, bend_path(d), d->max_travel,
                             d->unload_travel, (double)TUBEDEM_BEND_MAX_SAMPLES);
  return TUBEDEM_OK;
}

tubedem_status tubedem_bend_sample_count(const tubedem_bend_def *def, size_t *count,
                                         tubedem_error *err)
{
  TD_TRY(td_check_null(err, "count", count));
  TD_TRY(check_bend_def(def, err));
  /* one at the start, one per sample_travel of path, one at the end; the
   * quotient nudged up by 1e-12 of itself, as the run's own comparison
   * allows for rounding (10 mm / 0.02 mm is 499.99999999999994) */
  *count = (size_t)floor(bend_path(def) / def->sample_travel * (1.0 + 1e-12)) + 2;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* Mid-span height of the tube's centreline. */
static double mid_height(const tubedem_body_state *s, int n, double S)
{
  if (n % 2 == 1)
    return s[n / 2].pos[2];
  const double *a = s[n / 2 - 1].pos, *b = s[n / 2].pos;
  (void)S;
  return 0.5 * (a[2] + b[2]);
}

typedef struct bend_scene {
  tubedem_world *world;
  tubedem_joint_law *law;
  tubedem_contact_model *support, *plunger;
  tubedem_tube_id tube;
  tubedem_element_id el_plunger, el_s1, el_s2;
} bend_scene;

static void scene_free(bend_scene *sc)
{
  tubedem_world_destroy(sc->world);
  tubedem_contact_model_destroy(sc->support);
  tubedem_contact_model_destroy(sc->plunger);
  tubedem_joint_law_destroy(sc->law);
}

static tubedem_status make_contact(double k, double mu, double gamma_t, tubedem_contact_model **out,
                                   tubedem_error *err)
{
  tubedem_contact_params cp;
  tubedem_contact_params_init(&cp, sizeof cp);
  cp.k_n = k;
  cp.friction = mu;
  cp.gamma_t = gamma_t;
  return tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, out, err);
}

static tubedem_status scene_build(const tubedem_bend_def *d, bend_scene *sc, tubedem_tube_info *info,
                                  tubedem_error *err)
{
  memset(sc, 0, sizeof *sc);
  tubedem_tube_def td = d->tube;
  if (!td.law) {
    TD_TRY(tubedem_joint_law_create(tubedem_joint_law_type_combined(), &d->bending, NULL, &sc->law, err));
    td.law = sc->law;
  }
  /* A caller's models are used as they are; only the built-in ones are owned here. */
  const tubedem_contact_model *support = d->support_contact, *plunger = d->plunger_contact;
  if (!support) {
    TD_TRY(make_contact(d->contact_stiffness, d->friction_support, d->gamma_t, &sc->support, err));
    support = sc->support;
  }
  if (!plunger && !d->support_contact && d->friction_plunger == d->friction_support) {
    /* the same law and parameters: one model, so that the world evaluates
     * a tube's three element contacts in one call (one run of a model),
     * not three */
    plunger = support;
  } else if (!plunger) {
    TD_TRY(make_contact(d->contact_stiffness, d->friction_plunger, d->gamma_t, &sc->plunger, err));
    plunger = sc->plunger;
  }
  const double r = 0.5 * td.outer_diameter;
  td.length = td.length > 0 ? td.length : d->span + 2.0 * td.outer_diameter;
  v3_set(td.origin, -0.5 * td.length, 0, r);
  v3_set(td.axis, 1, 0, 0);
  TD_TRY(tubedem_tube_derive(&td, info, err));

  tubedem_world_def wd;
  tubedem_world_def_init(&wd, sizeof wd);
  wd.dt = 1e-7; /* replaced below */
  TD_TRY(tubedem_world_create(&wd, &sc->world, err));
  tubedem_status st = tubedem_world_add_tube(sc->world, &td, &sc->tube);
  if (st != TUBEDEM_OK)
    return tubedem_error_set(err, st, "%s", tubedem_world_last_error(sc->world));
  TD_TRY(tubedem_tube_get_info(sc->world, sc->tube, info));

  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.kind = TUBEDEM_ELEMENT_CYLINDER;
  /* body z (the cylinder's axis) along world y */
  ed.rotation[0] = sqrt(0.5);
  ed.rotation[1] = -sqrt(0.5);
  ed.half_length = 2.0 * td.outer_diameter + 0.01;
  ed.radius = d->support_radius;
  ed.contact = support;
  v3_set(ed.position, -0.5 * d->span, 0, -d->support_radius);
  tubedem_status s = tubedem_world_add_element(sc->world, &ed, &sc->el_s1);
  v3_set(ed.position, 0.5 * d->span, 0, -d->support_radius);
  if (s == TUBEDEM_OK)
    s = tubedem_world_add_element(sc->world, &ed, &sc->el_s2);
  ed.radius = d->plunger_radius;
  ed.contact = plunger;
  v3_set(ed.position, d->plunger_offset, 0, 2.0 * r + d->plunger_radius);
  if (s == TUBEDEM_OK)
    s = tubedem_world_add_element(sc->world, &ed, &sc->el_plunger);
  if (s != TUBEDEM_OK)
    return tubedem_error_set(err, s, "%s", tubedem_world_last_error(sc->world));
  return TUBEDEM_OK;
}

tubedem_status tubedem_bend_run(const tubedem_bend_def *d, tubedem_bend_sample *samples, size_t cap,
                                size_t *count, tubedem_bend_result *result, tubedem_error *err)
{
  TD_TRY(check_bend_def(d, err));
  if (cap > 0 && !samples)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "samples is NULL with cap = %zu", cap);
  if (count)
    *count = 0;
  bend_scene sc;
  tubedem_tube_info info;
  tubedem_status s = scene_build(d, &sc, &info, err);
  if (s != TUBEDEM_OK) {
    scene_free(&sc);
    return s;
  }
  double dt = d->dt;
  if (dt == 0) {
    double crit;
    s = tubedem_world_get_critical_dt(sc.world, &crit);
    if (s != TUBEDEM_OK) {
      scene_free(&sc);
      return tubedem_error_set(err, s, "bend: the joint law offers no stiffness bound; give dt");
    }
    dt = d->dt_fraction * crit;
  }
  s = tubedem_world_set_dt(sc.world, dt);
  if (s != TUBEDEM_OK) {
    tubedem_error_set(err, s, "%s", tubedem_world_last_error(sc.world));
    scene_free(&sc);
    return s;
  }
  /* a run of more steps than TUBEDEM_BEND_MAX_STEPS never ends in any
   * useful sense (hours at the fastest steps): refused, named */
  const double steps = bend_path(d) / (d->rate * dt);
  if (!(steps <= TUBEDEM_BEND_MAX_STEPS)) {
    scene_free(&sc);
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "rate = %g m/s with dt = %g s: %g steps over %g m of travel: expected "
                             "at most %g (a higher rate, or the accelerated mode)",
                             d->rate, dt, steps, bend_path(d), (double)TUBEDEM_BEND_MAX_STEPS);
  }

  const int nseg = info.n_segments, nj = info.n_joints;
  tubedem_body_state seg[TUBEDEM_BEND_MAX_JOINTS + 1];
  tubedem_joint_output jo[TUBEDEM_BEND_MAX_JOINTS];
  tubedem_tube_get_segments(sc.world, sc.tube, seg, (size_t)nseg);
  const double z0 = mid_height(seg, nseg, info.segment_length);

  tubedem_bend_result res;
  memset(&res, 0, sizeof res);
  res.struct_size = sizeof res;
  res.dt = dt;
  res.n_joints = nj;

  const double down[3] = {0, 0, -d->rate}, up[3] = {0, 0, d->rate};
  /* The plunger starts from rest and reaches its speed along a half cosine
   * over three periods of the tube's fundamental bending mode on the
   * supports (beam estimate: k = 48 E I / span^3 with half the tube's mass
   * as integrated). A sudden start would strike the tube, and with a scaled
   * inertia (the accelerated mode) the rebound spoils the first millimetre
   * of the curve; over three periods the tube follows quasi-statically. */
  double ramp_time;
  {
    const double ro = 0.5 * d->tube.outer_diameter, ri = ro - d->tube.wall;
    const double EI = d->tube.youngs_modulus * 0.25 * TD_PI * (ro * ro * ro * ro - ri * ri * ri * ri);
    const double k_beam = 48.0 * EI / (d->span * d->span * d->span);
    const double m_half = 0.5 * info.segment_mass * (double)nseg;
    ramp_time = 3.0 * 2.0 * TD_PI * sqrt(m_half / k_beam);
  }
  {
    const double v0[3] = {0, 0, 0};
    tubedem_element_set_velocity(sc.world, sc.el_plunger, v0, NULL);
  }
  const double unload = d->unload_travel;
  const double total = bend_path(d);
  int loading = 1, collapsed = 0;
  const double collapse_floor = 50.0 * 9.81 * info.gravity_mass * (double)nseg;
  double t_turn = 0;   /* time of the turn at max_travel */
  double zero_from = -1; /* travel where the force last became 0 while unloading */
  double travel = 0, path = 0, work = 0, last_force = 0, next_sample = 0;
  size_t n = 0;
  double max_ratio = 0;
  tubedem_body_state pl0;
  tubedem_element_get_state(sc.world, sc.el_plunger, &pl0);
  /* The servo (def->servo): two measures of motion the plunger's own pace
   * does not explain, against the threshold: the tube's kinetic energy over
   * that of the whole tube moving at the plunger's speed, and the fastest
   * joint's rate of bending over three times the pace the plunger sets
   * (travel / span per unit of travel: the quasi-static loading of the
   * paper's tubes stays near one). The plunger stops above the threshold
   * and starts again below a twentieth of it, or after five starting ramps
   * at the most: a tube that slides off its supports never comes to rest,
   * and is not held again until it has. */
  const int servo = d->servo > 0;
  const double ke_ref = 0.5 * info.segment_mass * (double)nseg * d->rate * d->rate;
  const double pace_ref = 3.0 * d->rate / d->span;
  int holding = 0, restless = 0;
  double go_time = 0, hold_time = 0;
  double alpha_prev[TUBEDEM_BEND_MAX_JOINTS] = {0};

  for (;;) {
    /* record */
    if (path >= next_sample - 1e-15) {
      tubedem_tube_get_segments(sc.world, sc.tube, seg, (size_t)nseg);
      tubedem_world_energy en;
      tubedem_world_get_energy(sc.world, &en);
      tubedem_bend_sample sm = {tubedem_world_get_time(sc.world), travel, last_force,
                                z0 - mid_height(seg, nseg, info.segment_length), en.kinetic, work};
      if (n < cap)
        samples[n] = sm;
      n++;
      if (count)
        *count = n < cap ? n : cap;
      next_sample += d->sample_travel;
      if (d->frame && d->frame(sc.world, &sm, d->frame_user_data)) {
        s = tubedem_error_set(err, TUBEDEM_E_CALLBACK, "bend: stopped by the frame callback");
        break;
      }
      if (d->progress && d->progress(path / total, d->progress_user_data)) {
        s = tubedem_error_set(err, TUBEDEM_E_CALLBACK, "bend: stopped by the progress callback");
        break;
      }
    }
    if (path >= total - 1e-12 * total)
      break;
    if (servo) {
      /* the speed the plunger would have without the servo, times the
       * servo's factor: 0 while the tube is in motion, then the start's
       * half cosine again */
      double tnow = tubedem_world_get_time(sc.world) + dt;
      tubedem_tube_get_segments(sc.world, sc.tube, seg, (size_t)nseg);
      double ke = 0;
      for (int k = 0; k < nseg; k++)
        ke += 0.5 * info.segment_mass * v3_dot(seg[k].vel, seg[k].vel);
      size_t nq = 0;
      const tubedem_joint_output *jq = tubedem_i_tube_joints(sc.world, sc.tube, &nq);
      double wmax = 0;
      for (size_t j = 0; jq && j < nq && j < TUBEDEM_BEND_MAX_JOINTS; j++) {
        wmax = fmax(wmax, fabs(jq[j].alpha - alpha_prev[j]) / dt);
        alpha_prev[j] = jq[j].alpha;
      }
      const double motion = fmax(ke / ke_ref, wmax / pace_ref);
      if (!holding && !restless && motion > d->servo && tnow > ramp_time) {
        holding = 1;
        hold_time = tnow;
      } else if (holding && (motion < d->servo / 20.0 || tnow - hold_time > 5.0 * ramp_time)) {
        /* released by the time-out: the tube does not come to rest (it
         * slides off a support, or rings). Held again at once, as it was,
         * the plunger crept a step per five ramps and a run to 51 mm on a
         * 630 mm span did not end in 47 million steps; it goes on at the
         * prescribed pace until the tube has been at rest once. */
        restless = !(motion < d->servo / 20.0);
        holding = 0;
        go_time = tnow;
      } else if (restless && motion < d->servo / 20.0)
        restless = 0;
      double nominal = 1.0;
      if (!loading && unload >= 0 && d->unload_ramp > 0) {
        double frac = (tnow - dt - t_turn) / (2.0 * d->unload_ramp / d->rate);
        nominal = frac < 1 ? frac : 1;
      }
      double since = tnow - go_time;
      double f = holding ? 0.0 : since < ramp_time ? 0.5 * (1.0 - cos(TD_PI * since / ramp_time)) : 1.0;
      const double v[3] = {0, 0, (loading ? -1.0 : 1.0) * d->rate * nominal * f};
      tubedem_element_set_velocity(sc.world, sc.el_plunger, v, NULL);
    } else if (loading) {
      double tnow = tubedem_world_get_time(sc.world) + dt;
      if (tnow < ramp_time + dt) {
        double f = tnow < ramp_time ? 0.5 * (1.0 - cos(TD_PI * tnow / ramp_time)) : 1.0;
        const double v[3] = {0, 0, f * down[2]};
        tubedem_element_set_velocity(sc.world, sc.el_plunger, v, NULL);
      }
    }
    s = tubedem_world_step(sc.world, 1);
    if (s != TUBEDEM_OK) {
      tubedem_error_set(err, s, "bend: %s", tubedem_world_last_error(sc.world));
      break;
    }
    tubedem_body_state pl;
    double f[3];
    tubedem_element_get_state(sc.world, sc.el_plunger, &pl);
    tubedem_element_get_force(sc.world, sc.el_plunger, f, NULL);
    double new_travel = pl0.pos[2] - pl.pos[2];
    double force = f[2];
    work += 0.5 * (force + last_force) * (new_travel - travel);
    path += fabs(new_travel - travel);
    travel = new_travel;
    last_force = force;
    /* The peak is the tube's strength: the largest force before it first
     * falls below half of it (the collapse). After a snap-through the
     * plunger strikes the collapsed tube again, and those spikes are not it.
     * Below 50 times the tube's weight the force is still the settling of
     * first contact, whose ripples are no collapse. */
    if (loading && !collapsed && force < 0.5 * res.peak_force && res.peak_force > collapse_floor)
      collapsed = 1;
    if (loading && !collapsed && force > res.peak_force) {
      double f1[3], f2[3];
      res.peak_force = force;
      res.peak_travel = travel;
      tubedem_element_get_force(sc.world, sc.el_s1, f1, NULL);
      tubedem_element_get_force(sc.world, sc.el_s2, f2, NULL);
      res.support_reaction = -(f1[2] + f2[2]);
    }
    /* in place: a copy of every joint's whole output each step cost 2% of
     * the step at the paper's settings */
    size_t njo = 0;
    const tubedem_joint_output *jc = tubedem_i_tube_joints(sc.world, sc.tube, &njo);
    for (size_t j = 0; jc && j < njo && j < TUBEDEM_BEND_MAX_JOINTS; j++)
      if (jc[j].alpha > res.alpha_max[j])
        res.alpha_max[j] = jc[j].alpha;
    if (loading && travel >= d->max_travel - 1e-12) {
      loading = 0;
      t_turn = tubedem_world_get_time(sc.world);
      if (unload >= 0 && d->unload_ramp > 0) {
        const double still[3] = {0, 0, 0};
        tubedem_element_set_velocity(sc.world, sc.el_plunger, still, NULL);
      } else if (unload >= 0)
        tubedem_element_set_velocity(sc.world, sc.el_plunger, up, NULL);
      else
        path = total;
    } else if (!servo && !loading && unload >= 0 && d->unload_ramp > 0) {
      /* linear rise of the speed over unload_ramp of travel: it takes
       * 2 ramp / rate of time */
      double up_time = 2.0 * d->unload_ramp / d->rate;
      double frac = (tubedem_world_get_time(sc.world) - t_turn) / up_time;
      double v[3] = {0, 0, d->rate * (frac < 1 ? frac : 1)};
      tubedem_element_set_velocity(sc.world, sc.el_plunger, v, NULL);
    }
    if (!loading && unload >= 0 && travel <= unload)
      path = total;
    /* Once the plunger has left the tube for good the rest of the curve is
     * zeros: stop after 0.1 mm of travel without force (a shorter loss of
     * contact, a bounce, is not the end). */
    if (!loading && unload >= 0 && d->unload_stop_at_zero) {
      if (force > 0.0)
        zero_from = -1;
      else if (zero_from < 0)
        zero_from = travel;
      else if (zero_from - travel >= 1e-4)
        path = total;
    }
  }
  /* kinetic over work, on the recorded samples past the first 1% of the work */
  size_t stored = n < cap ? n : cap;
  double wfinal = stored ? samples[stored - 1].work : 0;
  for (size_t i = 0; i < stored; i++)
    if (samples[i].work > 0.01 * wfinal && samples[i].work > 0) {
      double ratio = samples[i].kinetic / samples[i].work;
      if (ratio > max_ratio)
        max_ratio = ratio;
    }
  res.max_kinetic_ratio = max_ratio;
  res.steps = tubedem_world_get_step_count(sc.world);
  tubedem_tube_get_joints(sc.world, sc.tube, jo, (size_t)nj);
  for (int j = 0; j < nj; j++)
    res.delta[j] = jo[j].delta;
  if (result)
    *result = res;
  scene_free(&sc);
  if (s == TUBEDEM_OK)
    tubedem_error_clear(err);
  return s;
}
