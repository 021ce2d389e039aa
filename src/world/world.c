/*
 * The world (world.h): its def, creation and destruction, the worker
 * threads and their scratch, the read-back of energies, contacts and
 * counters, and the memory helpers of src/world/. world_private.h maps the
 * other files of the folder: tubes, elements, the stages of a force
 * evaluation, the step, the critical time step, the state blob.
 *
 * The step is the sequence of public host kernels documented in host.h; a
 * host that calls them in the same order reproduces it bit for bit.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/alloc.h"
#include "core/check.h"
#include "core/mathx.h"
#include "kernels/body.h"
#include "world/parallel.h"
#include "world/world_internal.h"
#include "world/world_private.h"

tubedem_status tubedem_i_world_error(tubedem_world *w, tubedem_status s, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(w->message, sizeof w->message, fmt, ap);
  va_end(ap);
  if (w->def.log)
    w->def.log(TUBEDEM_LOG_ERROR, w->message, w->def.log_user_data);
  return s;
}

tubedem_status tubedem_i_world_from_err(tubedem_world *w, const tubedem_error *e)
{
  return tubedem_i_world_error(w, e->status, "%s", e->message);
}

int tubedem_i_grow(const tubedem_allocator *a, void **p, size_t *cap, size_t need, size_t sz)
{
  if (need <= *cap)
    return 1;
  size_t n = *cap ? *cap : 16;
  while (n < need)
    n *= 2;
  void *q = tubedem_i_alloc(a, n * sz);
  if (!q)
    return 0;
  if (*p && *cap)
    memcpy(q, *p, *cap * sz);
  tubedem_i_free(a, *p, *cap * sz);
  *p = q;
  *cap = n;
  return 1;
}

/* A grown array zeroed whole (its old contents are dropped: the callers
 * take everything afresh after growing). */
int tubedem_i_grow_zeroed(const tubedem_allocator *a, void **p, size_t *cap, size_t need, size_t sz)
{
  if (need <= *cap)
    return 1;
  tubedem_i_free(a, *p, *cap * sz);
  *p = NULL;
  *cap = 0;
  if (!tubedem_i_grow(a, p, cap, need, sz))
    return 0;
  memset(*p, 0, *cap * sz);
  return 1;
}

tubedem_status tubedem_world_def_init(tubedem_world_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->gravity[2] = -9.81;
  def->dt = 1e-6;
  def->stability = TUBEDEM_STABILITY_REFUSE;
  def->stability_margin = 0.9;
  def->self_contact = 1;
  def->threads = 1;
  def->contact_skin = 0.0;
  return TUBEDEM_OK;
}

static tubedem_status check_world_def(const tubedem_world_def *d, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "world def", d));
  if (d->struct_size < sizeof *d)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "world def struct_size = %zu: expected >= %zu (call tubedem_world_def_init)",
                             d->struct_size, sizeof *d);
  for (int i = 0; i < 3; i++)
    if (!isfinite(d->gravity[i]))
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "gravity[%d] = %g m/s^2: expected finite", i,
                               d->gravity[i]);
  TD_TRY(td_check_pos(err, "dt", d->dt, "s"));
  if (d->stability < TUBEDEM_STABILITY_REFUSE || d->stability > TUBEDEM_STABILITY_IGNORE)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "stability = %d: expected TUBEDEM_STABILITY_REFUSE, _WARN or _IGNORE",
                             d->stability);
  if (!(d->stability_margin > 0 && d->stability_margin <= 1))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "stability_margin = %g: expected 0 < margin <= 1", d->stability_margin);
  if (d->self_contact != 0 && d->self_contact != 1)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "self_contact = %d: expected 0 or 1",
                             d->self_contact);
  TD_TRY(td_check_nonneg(err, "contact_margin", d->contact_margin, "m"));
  if (d->threads < 0 || d->threads > TUBEDEM_MAX_THREADS)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "threads = %d: expected 0 to %d", d->threads,
                             TUBEDEM_MAX_THREADS);
  TD_TRY(td_check_nonneg(err, "contact_skin", d->contact_skin, "m"));
  return TUBEDEM_OK;
}

/* 0: what OpenMP would use; without OpenMP every count runs on one thread. */
static int resolve_threads(int threads)
{
#ifdef _OPENMP
  if (threads == 0)
    threads = omp_get_max_threads();
#else
  threads = 1;
#endif
  if (threads < 1)
    threads = 1;
  if (threads > TUBEDEM_MAX_THREADS)
    threads = TUBEDEM_MAX_THREADS;
  return threads;
}

tubedem_status tubedem_world_create(const tubedem_world_def *def, tubedem_world **out,
                                    tubedem_error *err)
{
  TD_TRY(td_check_null(err, "out", out));
  TD_TRY(check_world_def(def, err));
  tubedem_allocator a;
  tubedem_i_alloc_init(&a, &def->allocator);
  tubedem_world *w = tubedem_i_alloc(&a, sizeof *w);
  if (!w)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "world: out of memory");
  w->def = *def;
  w->def.struct_size = sizeof w->def;
  w->alloc = a;
  w->crit_dt = NAN;
  w->warned_dt = NAN;
  w->ahead.on = 1;
  w->rc.on = 1;
  w->rc.generation = 1; /* rc.gen entries start at 0: none taken */
  w->nthreads = resolve_threads(def->threads);
  *out = w;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

static void tl_free(tubedem_world *w);

void tubedem_world_destroy(tubedem_world *w)
{
  if (!w || w->locked)
    return;
  const tubedem_allocator *a = &w->alloc;
  for (size_t i = 0; i < w->n_tubes; i++)
    tubedem_joint_law_destroy(w->tubes[i].own_law);
  tubedem_i_free(a, w->tubes, w->cap_tubes * sizeof *w->tubes);
  tubedem_i_free(a, w->elements, w->cap_elements * sizeof *w->elements);
  for (int k = 0; k < 2; k++) {
    tubedem_i_free(a, w->seg[k], w->cap_seg * sizeof *w->seg[k]);
    tubedem_i_free(a, w->force[k], w->cap_seg * sizeof *w->force[k]);
    tubedem_i_free(a, w->jout[k], w->cap_joint * sizeof *w->jout[k]);
    tubedem_i_free(a, w->jstate[k], w->cap_state);
    tubedem_i_free(a, w->contacts[k], w->cap_contacts[k] * sizeof *w->contacts[k]);
  }
  tubedem_i_free(a, w->mass, w->cap_seg * sizeof *w->mass);
  tubedem_i_free(a, w->minv, w->cap_seg * sizeof *w->minv);
  tubedem_i_free(a, w->ahead.seg, w->cap_seg * sizeof *w->ahead.seg);
  tubedem_i_free(a, w->radius, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->kdent, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->cdent, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->gmass, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->seg_tube, w->cap_seg * sizeof(uint32_t));
  tubedem_i_free(a, w->bp.cell, w->cap_seg * 3 * sizeof(int32_t));
  tubedem_i_free(a, w->bp.pairs, w->bp.cap_pairs * sizeof *w->bp.pairs);
  tubedem_i_free(a, w->bp.pslot, w->bp.cap_pslot * sizeof *w->bp.pslot);
  tubedem_i_free(a, w->bp.seg_pairs_start, w->bp.cap_spstart * sizeof(uint32_t));
  tubedem_i_free(a, w->bp.seg_pairs, w->bp.cap_sp * sizeof(uint32_t));
  tubedem_i_free(a, w->bp.bucket_start, (w->bp.cap_buckets + 1) * sizeof(uint32_t));
  tubedem_i_free(a, w->bp.bucket_items, w->bp.cap_items * sizeof *w->bp.bucket_items);
  tubedem_i_free(a, w->bp.ref, w->cap_seg * 6 * sizeof(double));
  tubedem_i_free(a, w->ends, w->cap_seg * 6 * sizeof(double));
  tubedem_i_free(a, w->elem_cache, w->cap_elem_cache * sizeof(double));
  tubedem_i_free(a, w->rc.mask, w->rc.cap_mask * sizeof(uint64_t));
  tubedem_i_free(a, w->rc.ref, w->rc.cap_ref * sizeof(double));
  tubedem_i_free(a, w->rc.gen, w->rc.cap_gen * sizeof(uint64_t));
  tubedem_i_free(a, w->rc.eref, w->rc.cap_eref * sizeof(double));
  tl_free(w);
  tubedem_allocator copy = w->alloc;
  tubedem_i_free(&copy, w, sizeof *w);
}

const char *tubedem_world_last_error(const tubedem_world *w) { return w ? w->message : ""; }

/* Make sure there are scratch entries for the world's threads. */
int tubedem_i_world_tl_reserve(tubedem_world *w)
{
  int nt = w->nthreads < 1 ? 1 : w->nthreads;
  if (nt <= w->cap_tl)
    return 1;
  td_tl *p = tubedem_i_alloc(&w->alloc, (size_t)nt * sizeof *p);
  if (!p)
    return 0;
  if (w->tl)
    memcpy(p, w->tl, (size_t)w->cap_tl * sizeof *p);
  tubedem_i_free(&w->alloc, w->tl, (size_t)w->cap_tl * sizeof *p);
  w->tl = p;
  w->cap_tl = nt;
  return 1;
}

/* ------------------------------------------------------------------------ */
/* Read-back                                                                */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_world_get_energy(const tubedem_world *w, tubedem_world_energy *e)
{
  if (!w || !e)
    return TUBEDEM_E_INVALID;
  double kin = 0, el = 0, gr = 0;
  for (size_t i = 0; i < w->n_seg; i++) {
    kin += tubedem_body_kinetic_energy(&w->seg[0][i], &w->mass[i]);
    gr -= w->gmass[i] * v3_dot(w->def.gravity, w->seg[0][i].pos);
  }
  for (size_t j = 0; j < w->n_joint; j++)
    el += w->jout[0][j].energy;
  for (size_t c = 0; c < w->n_contacts[0]; c++)
    el += w->contacts[0][c].energy;
  e->kinetic = kin;
  e->elastic = el;
  e->gravity = gr;
  return TUBEDEM_OK;
}

size_t tubedem_world_get_contact_count(const tubedem_world *w) { return w ? w->n_contacts[0] : 0; }

tubedem_status tubedem_world_get_contacts(const tubedem_world *w, tubedem_contact_record *out, size_t n)
{
  if (!w || (n > 0 && !out))
    return TUBEDEM_E_INVALID;
  if (n > w->n_contacts[0])
    return TUBEDEM_E_INVALID;
  for (size_t i = 0; i < n; i++)
    out[i] = w->contacts[0][i].rec;
  return TUBEDEM_OK;
}

static void tl_free(tubedem_world *w)
{
  for (int t = 0; t < w->cap_tl; t++) {
    td_tl *tl = &w->tl[t];
    tubedem_i_free(&w->alloc, tl->hits, tl->cap_hits * sizeof *tl->hits);
    tubedem_i_free(&w->alloc, tl->pc, tl->cap_pc * sizeof *tl->pc);
    tubedem_i_free(&w->alloc, tl->pairs, tl->cap_pairs * sizeof *tl->pairs);
    tubedem_i_free(&w->alloc, tl->cand, tl->cap_cand * sizeof *tl->cand);
    tubedem_i_free(&w->alloc, tl->jin, tl->cap_jin * sizeof *tl->jin);
    tubedem_i_free(&w->alloc, tl->kin, tl->cap_kin * sizeof *tl->kin);
    tubedem_i_free(&w->alloc, tl->ein, tl->cap_ein * sizeof *tl->ein);
    tubedem_i_free(&w->alloc, tl->eout, tl->cap_eout * sizeof *tl->eout);
    tubedem_i_free(&w->alloc, tl->epend, tl->cap_epend * sizeof *tl->epend);
  }
  tubedem_i_free(&w->alloc, w->tl, (size_t)w->cap_tl * sizeof *w->tl);
  w->tl = NULL;
  w->cap_tl = 0;
}

tubedem_status tubedem_world_set_threads(tubedem_world *w, int threads)
{
  TD_LOCKED_CHECK(w);
  if (threads < 0 || threads > TUBEDEM_MAX_THREADS)
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "threads = %d: expected 0 to %d", threads,
                       TUBEDEM_MAX_THREADS);
  w->def.threads = threads;
  w->nthreads = resolve_threads(threads);
  return TUBEDEM_OK;
}

int tubedem_world_get_threads(const tubedem_world *w) { return w ? w->nthreads : 0; }

void tubedem_i_world_set_drift_ahead(tubedem_world *w, int on)
{
  w->ahead.on = on != 0;
  w->ahead.valid = 0;
}

void tubedem_i_world_set_reach_cache(tubedem_world *w, int on)
{
  w->rc.on = on != 0;
  w->rc.generation++;
}

uint64_t tubedem_i_world_steps_ahead(const tubedem_world *w) { return w->ahead.n; }

double tubedem_world_get_max_z(const tubedem_world *w)
{
  double top = -INFINITY;
  if (!w)
    return NAN;
  for (size_t i = 0; i < w->n_seg; i++) {
    const tubedem_body_state *s = &w->seg[0][i];
    double n[3];
    td_axis_of(s->rot, n);
    double z = s->pos[2] + 0.5 * w->tubes[w->seg_tube[i]].info.segment_length * fabs(n[2]) +
               w->radius[i];
    if (z > top)
      top = z;
  }
  return top;
}

double tubedem_world_get_max_speed(const tubedem_world *w)
{
  double vmax = 0;
  if (!w)
    return NAN;
  for (size_t i = 0; i < w->n_seg; i++) {
    const tubedem_body_state *s = &w->seg[0][i];
    /* a material point's speed is at most |v| + |w_perp| S/2 + |w_axial| r:
     * spin about the axis moves the surface by r, not by S/2 */
    double n[3], wp[3];
    td_axis_of(s->rot, n);
    double wa = v3_dot(s->omega, n);
    v3_copy(wp, s->omega);
    v3_axpy(wp, -wa, n);
    double v = v3_norm(s->vel) + v3_norm(wp) * 0.5 * w->tubes[w->seg_tube[i]].info.segment_length +
               fabs(wa) * w->radius[i];
    if (!(v <= vmax))
      vmax = v;
  }
  return vmax;
}

tubedem_status tubedem_world_get_stats(const tubedem_world *w, tubedem_world_stats *st)
{
  if (!w || !st)
    return TUBEDEM_E_INVALID;
  memset(st, 0, sizeof *st);
  st->struct_size = sizeof *st;
  st->threads = w->nthreads;
  st->segments = w->n_seg;
  st->joints = w->n_joint;
  st->pairs = w->bp.valid ? w->bp.n_pairs : 0;
  st->contacts = w->n_contacts[0];
  st->pair_builds = w->bp.n_builds;
  st->skin = w->bp.skin;
  size_t bytes = sizeof *w;
  bytes += w->cap_tubes * sizeof *w->tubes + w->cap_elements * sizeof *w->elements;
  td_arr segs[16];
  const int nsa = tubedem_i_world_segment_arrays((tubedem_world *)w, segs);
  for (int k = 0; k < nsa; k++)
    bytes += w->cap_seg * segs[k].elem;
  bytes += w->cap_joint * 2 * sizeof(tubedem_joint_output);
  bytes += 2 * w->cap_state;
  bytes += (w->cap_contacts[0] + w->cap_contacts[1]) * sizeof(td_contact);
  bytes += w->bp.cap_pslot * sizeof(td_pslot) + (w->bp.cap_spstart + w->bp.cap_sp) * sizeof(uint32_t);
  bytes += w->bp.cap_pairs * sizeof(td_pair) + (w->bp.cap_buckets + 1) * sizeof(uint32_t) +
           w->bp.cap_items * sizeof(td_item);
  bytes += w->cap_elem_cache * sizeof(double);
  bytes += (w->rc.cap_mask + w->rc.cap_gen) * sizeof(uint64_t) + (w->rc.cap_ref + w->rc.cap_eref) * sizeof(double);
  for (int t = 0; t < w->cap_tl; t++) {
    const td_tl *tl = &w->tl[t];
    bytes += sizeof *tl + tl->cap_hits * sizeof *tl->hits + tl->cap_pc * sizeof *tl->pc +
             tl->cap_pairs * sizeof *tl->pairs + tl->cap_cand * sizeof *tl->cand +
             tl->cap_jin * sizeof *tl->jin + tl->cap_kin * sizeof *tl->kin +
             tl->cap_ein * sizeof *tl->ein + tl->cap_eout * sizeof *tl->eout +
             tl->cap_epend * sizeof *tl->epend;
  }
  for (size_t i = 0; i < w->n_tubes; i++)
    if (w->tubes[i].own_law)
      bytes += 128; /* a derived law: its object and parameter copy, rounded up */
  st->bytes = bytes;
  return TUBEDEM_OK;
}

