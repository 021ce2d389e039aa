/*
 * The bulk scene (bulk.h): a seeded pile of tubes in a box, settled under
 * gravity and compressed by a plate, built from the public world API only:
 * the def and its checks, the world with its walls and plate, the phases
 * (settling, compression) and their samples, the scene's checkpoints. The
 * tubes are drawn and placed in bulk_place.c.
 */
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/check.h"
#include "core/mathx.h"
#include "tubedem/bulk.h"
#include "tubedem/checkpoint.h"
#include "tubedem/contact_model.h"
#include "tubedem/host.h"
#include "tubedem/joint_law.h"

#include "scenes/bulk_private.h"

tubedem_status tubedem_bulk_def_init(tubedem_bulk_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->n_tubes = 100;
  def->seed = 1;
  def->length_min = 0.2;
  def->length_max = 0.3;
  def->diameter_min = 0.004;
  def->diameter_max = 0.016;
  def->wall_fraction = 0.1;
  def->youngs_modulus = 1e9;
  def->poisson = 0.3;
  def->density = 1000.0;
  def->n_segments = 7;
  def->n_springs = 20;
  def->damping_ratio = 0.1;
  def->inertia_scale = 1.0;
  def->friction = 0.4;
  def->gamma_t = 0.5;
  def->contact_stiffness = 1e6;
  def->contact_damping_ratio = 0.3;
  def->box_side = 0.0;
  def->dt = 0.0;
  def->dt_fraction = 0.8;
  def->threads = 1;
  def->settle_speed = 0.05;
  def->settle_time_min = 0.1;
  def->settle_time_max = 1.0;
  def->check_interval = 200;
  def->settle_spin_damping = 0.5;
  def->plate_gap = 0.001;
  def->plate_speed = 0.2;
  def->compress_ratio = 0.5;
  def->sample_travel = 2e-4;
  return TUBEDEM_OK;
}

static tubedem_status check_def(const tubedem_bulk_def *d, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "bulk def", d));
  if (d->struct_size < sizeof *d)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "bulk def struct_size = %zu: expected >= %zu (call tubedem_bulk_def_init)",
                             d->struct_size, sizeof *d);
  if (d->n_tubes < 1 || d->n_tubes > 10000000)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "n_tubes = %d: expected 1 to 10000000",
                             d->n_tubes);
  TD_TRY(td_check_pos(err, "length_min", d->length_min, "m"));
  TD_TRY(td_check_pos(err, "diameter_min", d->diameter_min, "m"));
  if (!(d->length_max >= d->length_min) || !isfinite(d->length_max))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "length_max = %g m: expected finite and >= length_min = %g m",
                             d->length_max, d->length_min);
  if (!(d->diameter_max >= d->diameter_min) || !isfinite(d->diameter_max))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "diameter_max = %g m: expected finite and >= diameter_min = %g m",
                             d->diameter_max, d->diameter_min);
  if (!(d->wall_fraction > 0 && d->wall_fraction < 0.5))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "wall_fraction = %g: expected 0 < f < 0.5",
                             d->wall_fraction);
  TD_TRY(td_check_pos(err, "youngs_modulus", d->youngs_modulus, "Pa"));
  if (!(d->poisson > -1.0 && d->poisson < 0.5))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "poisson = %g: expected -1 < nu < 0.5",
                             d->poisson);
  TD_TRY(td_check_pos(err, "density", d->density, "kg/m^3"));
  if (d->n_segments < 2 || d->n_segments > 1000)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "n_segments = %d: expected 2 to 1000",
                             d->n_segments);
  TD_TRY(td_check_nonneg(err, "damping_ratio", d->damping_ratio, ""));
  if (!isfinite(d->inertia_scale) || d->inertia_scale < 1.0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "inertia_scale = %g: expected finite, >= 1",
                             d->inertia_scale);
  TD_TRY(td_check_nonneg(err, "friction", d->friction, ""));
  TD_TRY(td_check_nonneg(err, "gamma_t", d->gamma_t, "N s/m"));
  TD_TRY(td_check_pos(err, "contact_stiffness", d->contact_stiffness, "N/m"));
  TD_TRY(td_check_nonneg(err, "contact_damping_ratio", d->contact_damping_ratio, ""));
  TD_TRY(td_check_nonneg(err, "box_side", d->box_side, "m"));
  TD_TRY(td_check_nonneg(err, "dt", d->dt, "s"));
  if (!(d->dt_fraction > 0 && d->dt_fraction <= 0.9))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "dt_fraction = %g: expected 0 < f <= 0.9",
                             d->dt_fraction);
  if (d->threads < 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "threads = %d: expected >= 0", d->threads);
  TD_TRY(td_check_pos(err, "settle_speed", d->settle_speed, "m/s"));
  TD_TRY(td_check_nonneg(err, "settle_time_min", d->settle_time_min, "s"));
  TD_TRY(td_check_pos(err, "settle_time_max", d->settle_time_max, "s"));
  if (d->check_interval < 1)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "check_interval = %d: expected >= 1",
                             d->check_interval);
  if (!(d->settle_spin_damping >= 0 && d->settle_spin_damping < 1))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "settle_spin_damping = %g: expected 0 <= f < 1",
                             d->settle_spin_damping);
  TD_TRY(td_check_nonneg(err, "plate_gap", d->plate_gap, "m"));
  TD_TRY(td_check_pos(err, "plate_speed", d->plate_speed, "m/s"));
  if (!(d->compress_ratio > 0 && d->compress_ratio < 1))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "compress_ratio = %g: expected 0 < r < 1",
                             d->compress_ratio);
  TD_TRY(td_check_pos(err, "sample_travel", d->sample_travel, "m"));
  return TUBEDEM_OK;
}

static int plate_force_cb(tubedem_world *w, double time, void *user)
{
  (void)time;
  tubedem_bulk *b = user;
  if (b->phase == TUBEDEM_BULK_COMPRESSING) {
    double f[3];
    if (tubedem_element_get_force(w, b->plate, f, NULL) == TUBEDEM_OK) {
      b->force_sum += f[2];
      b->force_steps++;
    }
  }
  return 0;
}

static tubedem_status add_plane(tubedem_bulk *b, const double pos[3], const double q[4],
                                const double vel[3], tubedem_element_id *id)
{
  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.kind = TUBEDEM_ELEMENT_PLANE;
  v3_copy(ed.position, pos);
  memcpy(ed.rotation, q, sizeof ed.rotation);
  if (vel)
    v3_copy(ed.velocity, vel);
  ed.contact = b->contact;
  return tubedem_world_add_element(b->world, &ed, id);
}

tubedem_status tubedem_bulk_create(const tubedem_bulk_def *def, tubedem_bulk **out,
                                   tubedem_error *err)
{
  TD_TRY(td_check_null(err, "out", out));
  TD_TRY(check_def(def, err));
  tubedem_allocator a;
  tubedem_i_alloc_init(&a, NULL);
  tubedem_bulk *b = tubedem_i_alloc(&a, sizeof *b);
  if (!b)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "bulk: out of memory");
  b->def = *def;
  b->def.struct_size = sizeof b->def;
  b->alloc = a;
  b->box_side = def->box_side > 0 ? def->box_side : 0.35 * sqrt(def->n_tubes / 100.0);
  b->pile_height = b->plate_z0 = b->plate_target = b->settle_time = NAN;
  b->phase = TUBEDEM_BULK_SETTLING;
  tubedem_status s;

  tubedem_bending_params bp;
  tubedem_bending_params_init(&bp, sizeof bp);
  s = tubedem_joint_law_create(tubedem_joint_law_type_combined(), &bp, NULL, &b->law, err);
  if (s == TUBEDEM_OK) {
    tubedem_contact_params cp;
    tubedem_contact_params_init(&cp, sizeof cp);
    cp.k_n = def->contact_stiffness;
    cp.damping_ratio = def->contact_damping_ratio;
    cp.friction = def->friction;
    cp.gamma_t = def->gamma_t;
    s = tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &b->contact, err);
  }
  if (s == TUBEDEM_OK) {
    tubedem_world_def wd;
    tubedem_world_def_init(&wd, sizeof wd);
    wd.tube_contact = b->contact;
    wd.threads = def->threads;
    /* adjacent segments of a tube are joined; farther ones of the same tube
     * may touch when it folds */
    wd.self_contact = 1;
    s = tubedem_world_create(&wd, &b->world, err);
  }
  if (s == TUBEDEM_OK) {
    /* the box: floor and four walls, planes whose normals point inwards */
    const double h = 0.70710678118654752440, L = b->box_side;
    const double q_floor[4] = {1, 0, 0, 0};
    const double q_px[4] = {h, 0, h, 0}, q_nx[4] = {h, 0, -h, 0};
    const double q_py[4] = {h, -h, 0, 0}, q_ny[4] = {h, h, 0, 0};
    const double p0[3] = {0, 0, 0}, px[3] = {L, 0, 0}, py[3] = {0, L, 0};
    s = add_plane(b, p0, q_floor, NULL, NULL);
    if (s == TUBEDEM_OK)
      s = add_plane(b, p0, q_px, NULL, NULL);
    if (s == TUBEDEM_OK)
      s = add_plane(b, px, q_nx, NULL, NULL);
    if (s == TUBEDEM_OK)
      s = add_plane(b, p0, q_py, NULL, NULL);
    if (s == TUBEDEM_OK)
      s = add_plane(b, py, q_ny, NULL, NULL);
    if (s != TUBEDEM_OK)
      s = td_bulk_world_fail(b->world, s, err, "adding the box");
  }
  if (s == TUBEDEM_OK)
    s = tubedem_i_bulk_place(b, err);
  if (s == TUBEDEM_OK) {
    /* The plate exists from the start, parked above the placed tubes and
     * still, so that the world has the same elements in every phase (a
     * checkpoint of any phase fits a freshly built scene). */
    const double pos[3] = {0.5 * b->box_side, 0.5 * b->box_side, b->initial_top + 0.01};
    const double q_down[4] = {0, 1, 0, 0}; /* normal -z: the solid is above */
    s = add_plane(b, pos, q_down, NULL, &b->plate);
    if (s != TUBEDEM_OK)
      s = td_bulk_world_fail(b->world, s, err, "adding the plate");
  }
  if (s == TUBEDEM_OK) {
    s = tubedem_world_get_critical_dt(b->world, &b->critical_dt);
    if (s != TUBEDEM_OK)
      s = tubedem_error_set(err, s, "bulk: critical time step: %s", tubedem_status_string(s));
  }
  if (s == TUBEDEM_OK) {
    double dt = def->dt > 0 ? def->dt : def->dt_fraction * b->critical_dt;
    s = tubedem_world_set_dt(b->world, dt);
    if (s != TUBEDEM_OK)
      s = td_bulk_world_fail(b->world, s, err, "setting dt");
    /* the steps between samples become an integer count when the plate
     * starts: bounded here, where the def can still be named */
    double sps = def->sample_travel / (def->plate_speed * dt);
    if (s == TUBEDEM_OK && !(sps <= 1e12))
      s = tubedem_error_set(err, TUBEDEM_E_INVALID,
                            "sample_travel = %g m is %g steps of the plate (plate_speed %g m/s, "
                            "dt %g s): expected at most 1e12 steps between samples",
                            def->sample_travel, sps, def->plate_speed, dt);
  }
  if (s == TUBEDEM_OK) {
    tubedem_step_callbacks cb = {sizeof cb, NULL, plate_force_cb, b};
    s = tubedem_world_set_callbacks(b->world, &cb);
  }
  if (s != TUBEDEM_OK) {
    tubedem_bulk_destroy(b);
    return s;
  }
  *out = b;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

void tubedem_bulk_destroy(tubedem_bulk *b)
{
  if (!b)
    return;
  tubedem_world_destroy(b->world);
  tubedem_contact_model_destroy(b->contact);
  tubedem_joint_law_destroy(b->law);
  tubedem_i_free(&b->alloc, b->samples, b->cap_samples * sizeof *b->samples);
  tubedem_allocator a = b->alloc;
  tubedem_i_free(&a, b, sizeof *b);
}

tubedem_world *tubedem_bulk_get_world(tubedem_bulk *b) { return b ? b->world : NULL; }

/* Settled: place the plate above the pile and start it moving. */
static tubedem_status start_compression(tubedem_bulk *b)
{
  const tubedem_bulk_def *d = &b->def;
  b->pile_height = tubedem_world_get_max_z(b->world);
  b->settle_time = tubedem_world_get_time(b->world);
  b->plate_z0 = b->pile_height + d->plate_gap;
  b->plate_target = d->compress_ratio * b->pile_height;
  const double pos[3] = {0.5 * b->box_side, 0.5 * b->box_side, b->plate_z0};
  const double vel[3] = {0, 0, -d->plate_speed};
  tubedem_status s = tubedem_element_set_pose(b->world, b->plate, pos, NULL);
  if (s == TUBEDEM_OK)
    s = tubedem_element_set_velocity(b->world, b->plate, vel, NULL);
  if (s != TUBEDEM_OK)
    return s;
  double step_travel = d->plate_speed * tubedem_world_get_dt(b->world);
  double sps = ceil(d->sample_travel / step_travel); /* <= 1e12: checked at creation */
  b->steps_per_sample = sps < 1 ? 1 : sps > 1e12 ? (uint64_t)1e12 : (uint64_t)sps;
  b->force_sum = 0;
  b->force_steps = 0;
  b->phase = TUBEDEM_BULK_COMPRESSING;
  return TUBEDEM_OK;
}

static tubedem_status record_sample(tubedem_bulk *b)
{
  tubedem_body_state ps;
  tubedem_status s = tubedem_element_get_state(b->world, b->plate, &ps);
  if (s != TUBEDEM_OK)
    return s;
  if (b->n_samples == b->cap_samples) {
    size_t nc = b->cap_samples ? 2 * b->cap_samples : 256;
    tubedem_bulk_sample *p = tubedem_i_alloc(&b->alloc, nc * sizeof *p);
    if (!p)
      return TUBEDEM_E_NOMEM;
    if (b->n_samples)
      memcpy(p, b->samples, b->n_samples * sizeof *p);
    tubedem_i_free(&b->alloc, b->samples, b->cap_samples * sizeof *p);
    b->samples = p;
    b->cap_samples = nc;
  }
  tubedem_bulk_sample *x = &b->samples[b->n_samples++];
  x->time = tubedem_world_get_time(b->world);
  x->height = ps.pos[2];
  x->travel = b->plate_z0 - ps.pos[2];
  x->force = b->force_steps ? b->force_sum / (double)b->force_steps : 0.0;
  b->force_sum = 0;
  b->force_steps = 0;
  if (ps.pos[2] <= b->plate_target) {
    b->phase = TUBEDEM_BULK_DONE;
    s = tubedem_element_set_velocity(b->world, b->plate, NULL, NULL);
  }
  return s;
}

/* Remove a fraction of every segment's spin about its own axis. */
static tubedem_status damp_spin(tubedem_bulk *b)
{
  size_t n = 0;
  tubedem_status s = tubedem_world_get_tubes(b->world, NULL, 0, &n);
  tubedem_tube_id *ids = tubedem_i_alloc(&b->alloc, (n ? n : 1) * sizeof *ids);
  tubedem_body_state *seg = tubedem_i_alloc(&b->alloc, (size_t)b->def.n_segments * sizeof *seg);
  if (!ids || !seg)
    s = TUBEDEM_E_NOMEM;
  if (s == TUBEDEM_OK)
    s = tubedem_world_get_tubes(b->world, ids, n, &n);
  const double keep = 1.0 - b->def.settle_spin_damping;
  for (size_t t = 0; t < n && s == TUBEDEM_OK; t++) {
    size_t ns = (size_t)b->def.n_segments;
    s = tubedem_tube_get_segments(b->world, ids[t], seg, ns);
    for (size_t i = 0; i < ns && s == TUBEDEM_OK; i++) {
      const double *q = seg[i].rot;
      double ax[3] = {2 * (q[1] * q[3] + q[0] * q[2]), 2 * (q[2] * q[3] - q[0] * q[1]),
                      1 - 2 * (q[1] * q[1] + q[2] * q[2])};
      double wa = v3_dot(seg[i].omega, ax);
      v3_axpy(seg[i].omega, (keep - 1.0) * wa, ax);
    }
    if (s == TUBEDEM_OK)
      s = tubedem_tube_set_segments(b->world, ids[t], seg, ns);
  }
  tubedem_i_free(&b->alloc, ids, (n ? n : 1) * sizeof *ids);
  tubedem_i_free(&b->alloc, seg, (size_t)b->def.n_segments * sizeof *seg);
  return s;
}

tubedem_status tubedem_bulk_advance(tubedem_bulk *b, uint64_t max_steps, uint64_t *done_steps)
{
  if (done_steps)
    *done_steps = 0;
  if (!b)
    return TUBEDEM_E_INVALID;
  const tubedem_bulk_def *d = &b->def;
  uint64_t done = 0;
  tubedem_status s = TUBEDEM_OK;
  while (done < max_steps && b->phase != TUBEDEM_BULK_DONE && s == TUBEDEM_OK) {
    uint64_t chunk;
    uint64_t now = tubedem_world_get_step_count(b->world);
    if (b->phase == TUBEDEM_BULK_SETTLING) {
      /* checks at fixed multiples of the step count, so that a run split
       * into any advance() calls checks at the same steps */
      uint64_t ci = (uint64_t)d->check_interval;
      chunk = ci - now % ci;
    } else {
      chunk = b->steps_per_sample - b->force_steps;
    }
    if (chunk > max_steps - done)
      chunk = max_steps - done;
    uint64_t before = now;
    s = tubedem_world_step(b->world, chunk);
    done += tubedem_world_get_step_count(b->world) - before;
    if (s != TUBEDEM_OK)
      break;
    now = tubedem_world_get_step_count(b->world);
    if (b->phase == TUBEDEM_BULK_SETTLING) {
      if (now % (uint64_t)d->check_interval != 0)
        continue;
      double t = tubedem_world_get_time(b->world);
      b->max_speed = tubedem_world_get_max_speed(b->world);
      tubedem_world_energy en;
      tubedem_world_get_energy(b->world, &en);
      b->rms_speed = sqrt(2.0 * en.kinetic / b->total_mass);
      int slow = b->rms_speed < d->settle_speed && t >= d->settle_time_min;
      if (slow || t >= d->settle_time_max) {
        b->settled = slow;
        s = start_compression(b);
      } else if (d->settle_spin_damping > 0) {
        s = damp_spin(b);
      }
    } else if (b->force_steps >= b->steps_per_sample) {
      s = record_sample(b);
    }
  }
  if (done_steps)
    *done_steps = done;
  return s;
}

tubedem_status tubedem_bulk_get_info(const tubedem_bulk *b, tubedem_bulk_info *info)
{
  if (!b || !info)
    return TUBEDEM_E_INVALID;
  memset(info, 0, sizeof *info);
  info->struct_size = sizeof *info;
  info->phase = b->phase;
  info->box_side = b->box_side;
  info->initial_top = b->initial_top;
  info->layers = b->layers;
  info->dt = tubedem_world_get_dt(b->world);
  info->critical_dt = b->critical_dt;
  info->pile_height = b->pile_height;
  info->plate_target = b->plate_target;
  info->plate_height = NAN;
  tubedem_body_state ps;
  if (tubedem_element_get_state(b->world, b->plate, &ps) == TUBEDEM_OK)
    info->plate_height = ps.pos[2];
  info->settle_time = b->settle_time;
  info->settled = b->settled;
  info->max_speed = b->max_speed;
  info->rms_speed = b->rms_speed;
  info->n_samples = b->n_samples;
  /* settling is weighted as if it took as long (in steps) as the whole
   * compression would, which is near what the default scene does */
  if (b->phase == TUBEDEM_BULK_SETTLING) {
    double f = tubedem_world_get_time(b->world) / b->def.settle_time_max;
    info->fraction_done = 0.5 * (f < 1 ? f : 1);
  } else if (b->phase == TUBEDEM_BULK_COMPRESSING) {
    double f = (b->plate_z0 - info->plate_height) / (b->plate_z0 - b->plate_target);
    info->fraction_done = 0.5 + 0.5 * (f < 0 ? 0 : f > 1 ? 1 : f);
  } else {
    info->fraction_done = 1.0;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_bulk_get_samples(const tubedem_bulk *b, tubedem_bulk_sample *samples, size_t n)
{
  if (!b || (n > 0 && !samples) || n > b->n_samples)
    return TUBEDEM_E_INVALID;
  if (n)
    memcpy(samples, b->samples, n * sizeof *samples);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Checkpoints of the whole scene: the world's state plus the scene's own
 * bookkeeping as the checkpoint's host bytes. */

#define BULK_CK_MAGIC 0x4b4c5542u /* "BULK" */
#define BULK_CK_VERSION 1u

typedef struct bulk_ck {
  uint32_t magic, version;
  int32_t phase, settled;
  uint64_t n_tubes, seed;
  double pile_height, plate_z0, plate_target, settle_time, max_speed, rms_speed, force_sum;
  uint64_t force_steps, steps_per_sample, n_samples;
} bulk_ck;

tubedem_status tubedem_bulk_checkpoint_save(const tubedem_bulk *b, const char *path,
                                            tubedem_error *err)
{
  TD_TRY(td_check_null(err, "bulk", b));
  bulk_ck h;
  memset(&h, 0, sizeof h);
  h.magic = BULK_CK_MAGIC;
  h.version = BULK_CK_VERSION;
  h.phase = b->phase;
  h.settled = b->settled;
  h.n_tubes = (uint64_t)b->def.n_tubes;
  h.seed = b->def.seed;
  h.pile_height = b->pile_height;
  h.plate_z0 = b->plate_z0;
  h.plate_target = b->plate_target;
  h.settle_time = b->settle_time;
  h.max_speed = b->max_speed;
  h.rms_speed = b->rms_speed;
  h.force_sum = b->force_sum;
  h.force_steps = b->force_steps;
  h.steps_per_sample = b->steps_per_sample;
  h.n_samples = b->n_samples;
  size_t n = sizeof h + b->n_samples * sizeof *b->samples;
  unsigned char *buf = malloc(n);
  if (!buf)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "bulk checkpoint: out of memory");
  memcpy(buf, &h, sizeof h);
  if (b->n_samples)
    memcpy(buf + sizeof h, b->samples, b->n_samples * sizeof *b->samples);
  tubedem_status s = tubedem_checkpoint_save_with(b->world, path, buf, n, err);
  free(buf);
  return s;
}

tubedem_status tubedem_bulk_checkpoint_load(tubedem_bulk *b, const char *path, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "bulk", b));
  TD_TRY(td_check_null(err, "path", path));
  /* the scene's bytes first (the file is checked whole), then the world:
   * each refuses without changing anything */
  size_t cap = sizeof(bulk_ck) + 4096 * sizeof(tubedem_bulk_sample), got = 0;
  unsigned char *buf = NULL;
  tubedem_status s;
  for (;;) {
    free(buf);
    buf = malloc(cap);
    if (!buf)
      return tubedem_error_set(err, TUBEDEM_E_NOMEM, "bulk checkpoint: out of memory");
    s = tubedem_checkpoint_read_user(path, buf, cap, &got, err);
    if (s == TUBEDEM_E_INVALID && got > cap) {
      cap = got;
      continue;
    }
    break;
  }
  bulk_ck h;
  memset(&h, 0, sizeof h);
  if (s == TUBEDEM_OK) {
    int ok = got >= sizeof h;
    if (ok)
      memcpy(&h, buf, sizeof h);
    ok = ok && h.magic == BULK_CK_MAGIC && h.version == BULK_CK_VERSION &&
         h.phase >= TUBEDEM_BULK_SETTLING && h.phase <= TUBEDEM_BULK_DONE &&
         h.n_samples <= (got - sizeof h) / sizeof(tubedem_bulk_sample) &&
         got == sizeof h + h.n_samples * sizeof(tubedem_bulk_sample);
    if (!ok)
      s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                            "bulk checkpoint '%s': no scene data in it (a plain world checkpoint?)",
                            path);
    else if (h.n_tubes != (uint64_t)b->def.n_tubes || h.seed != b->def.seed)
      s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                            "bulk checkpoint '%s': saved from a scene of %llu tubes, seed %llu; "
                            "this scene has %d tubes, seed %llu",
                            path, (unsigned long long)h.n_tubes, (unsigned long long)h.seed,
                            b->def.n_tubes, (unsigned long long)b->def.seed);
  }
  if (s == TUBEDEM_OK && h.n_samples > b->cap_samples) {
    tubedem_bulk_sample *p = tubedem_i_alloc(&b->alloc, h.n_samples * sizeof *p);
    if (!p)
      s = tubedem_error_set(err, TUBEDEM_E_NOMEM, "bulk checkpoint: out of memory");
    else {
      if (b->n_samples)
        memcpy(p, b->samples, b->n_samples * sizeof *p);
      tubedem_i_free(&b->alloc, b->samples, b->cap_samples * sizeof *p);
      b->samples = p;
      b->cap_samples = h.n_samples;
    }
  }
  if (s == TUBEDEM_OK)
    s = tubedem_checkpoint_load_with(b->world, path, buf, cap, NULL, err);
  if (s != TUBEDEM_OK) {
    free(buf);
    return s;
  }
  b->phase = h.phase;
  b->settled = h.settled;
  b->pile_height = h.pile_height;
  b->plate_z0 = h.plate_z0;
  b->plate_target = h.plate_target;
  b->settle_time = h.settle_time;
  b->max_speed = h.max_speed;
  b->rms_speed = h.rms_speed;
  b->force_sum = h.force_sum;
  b->force_steps = h.force_steps;
  b->steps_per_sample = h.steps_per_sample;
  b->n_samples = h.n_samples;
  if (h.n_samples)
    memcpy(b->samples, buf + sizeof h, h.n_samples * sizeof *b->samples);
  free(buf);
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}
