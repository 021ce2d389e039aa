/*
 * The world: storage of tubes and machine elements, the step loop, and the
 * critical time step.
 *
 * Storage. Segments of all tubes live in flat arrays (poses, forces, masses,
 * contact properties), tube after tube, so that the step streams through
 * memory and a segment has one world-wide index for contacts and output.
 * Joint outputs and joint law states are flat too. Every per-step array is
 * held twice ([0] committed, [1] trial): a step computes the trial copy from
 * the committed one and swaps only when everything is finite, so a failed
 * step leaves the world exactly as it was, and plastic joint memory is not
 * advanced by a step that did not happen.
 *
 * The step is the sequence of public host kernels documented in host.h; a
 * host that calls them in the same order reproduces it bit for bit.
 *
 * Drift ahead. A step's last pass kicks each body with its new forces and,
 * while the body is in registers, also makes the next step's first half
 * kick and drift from the same committed state and forces, into a third
 * state buffer (seg_ahead): the next step starts from it instead of reading
 * every body again. The same kernel on the same inputs, so the same bits;
 * it is used only when nothing changed in between (no refresh of the
 * forces, which every change to tubes, segments or masses triggers, the
 * same dt, the next step number, no state loaded; tests/test_drift_ahead.c
 * goes through each). It saves a pass over the bodies' states, forces and
 * masses: 5% of the step of 10000 tubes, whose states stream from memory.
 *
 * Broad phase (tube-tube): a Verlet list of pairs within a skin, rebuilt
 * when some segment has moved by 0.45 skin, from a uniform grid of cells as
 * wide as the largest bounding sphere plus the skin, hashed into buckets
 * (counting sort). Each segment looks at the 27 cells around its own and
 * keeps the j > i whose capsules come within the skin, sorted by j: O(N) for
 * a pile of bounded density, and the pairs come out sorted by (a, b) without
 * a global sort. The list only decides which pairs are tested, so neither
 * it nor when it was built changes any force.
 *
 * Threads (OpenMP, world def `threads`): each parallel part writes only what
 * its thread owns (its segments' rows, its tubes' joints, its own list of
 * contacts); the sums that several threads would share are formed by one
 * thread afterwards in host.h's order. Every force is thus the same sum in
 * the same order for any thread count, and results are bit-identical.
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
#include "joint/joint_internal.h"
#include "core/mathx.h"
#include "tubedem/host.h"
#include "simd/simd.h"
#include "kernels/body.h"
#include "world/world_internal.h"
#include "world/world_private.h"
#include "tubedem/world.h"

typedef struct td_tube {
  uint32_t generation; /* odd while alive */
  tubedem_tube_def def;
  tubedem_tube_info info;
  tubedem_joint_law *own_law; /* when kb or cb were derived; else NULL */
  size_t seg0, nseg;          /* into the segment arrays */
  size_t joint0, njoint;      /* into the joint arrays */
  size_t state0, state_size;  /* byte offset into the joint-state arrays, bytes per joint */
} td_tube;

typedef struct td_element {
  uint32_t generation; /* odd while alive */
  tubedem_element_def def;
  tubedem_body_state state[2];
  double force[2][3], torque[2][3];
} td_element;

typedef struct td_pair {
  uint32_t a, b; /* segment indices, a < b */
} td_pair;

/* A tube-tube contact's force where the scatter finds it. */
typedef struct td_pslot {
  double point[3];
  double force[3]; /* on body b */
  int on;
} td_pslot;

/* A segment as the broad phase scans it: what the bounding-sphere test
 * needs, copied in bucket order so that a bucket's segments sit together in
 * memory instead of scattered over the segment arrays. */
typedef struct td_item {
  double pos[3];
  double reach;    /* bounding radius */
  int32_t cell[3];
  uint32_t seg;
  uint32_t tube;
} td_item;

typedef struct td_contact {
  tubedem_contact_record rec;
  double energy;
} td_contact;

struct tubedem_world {
  tubedem_world_def def;
  tubedem_allocator alloc;
  char message[TUBEDEM_ERROR_MESSAGE_SIZE];
  int locked;
  double warned_dt; /* the dt last warned about (STABILITY_WARN) */

  double time;
  uint64_t steps;
  tubedem_step_callbacks cb;
  int have_cb;

  td_tube *tubes;
  size_t n_tubes, cap_tubes; /* slots, including dead ones */

  td_element *elements;
  size_t n_elements, cap_elements;

  /* segments */
  size_t n_seg, cap_seg;
  tubedem_body_state *seg[2];
  tubedem_body_force *force[2];
  /* The next step's first half kick and drift, done ahead by the end of
   * this one while each body is in registers (finish_part): the trial state
   * it starts from, valid for the step after step number ahead_steps if
   * nothing was changed in between (refresh_forces() runs after any change
   * and clears it) and dt is ahead_dt. ahead_moved: its displacement
   * measure since the pair list was built (tl->moved of the drift). */
  tubedem_body_state *seg_ahead;
  int ahead_on;    /* drift ahead at all (1; 0 for tests comparing the two) */
  int ahead_make;  /* this force evaluation drifts ahead */
  int ahead_valid;
  uint64_t ahead_steps, n_ahead; /* n_ahead: steps that started from one */
  double ahead_dt, ahead_moved;
  tubedem_body_mass *mass;
  td_body_inv *minv; /* masses prepared for the integrator's half step minv_h */
  double minv_h;      /* NAN: stale (tubes added, dt changed) */
  double *radius, *kdent, *cdent, *gmass;
  uint32_t *seg_tube; /* tube slot of each segment */

  /* joints */
  size_t n_joint, cap_joint;
  tubedem_joint_output *jout[2];
  size_t state_bytes, cap_state;
  unsigned char *jstate[2];

  /* contacts of the last committed step [0] and of the trial [1] */
  td_contact *contacts[2];
  size_t n_contacts[2], cap_contacts[2];

  /* broad phase scratch */
  td_pair *pairs;
  size_t n_pairs, cap_pairs;
  /* per pair of the list, this evaluation's contact (on = 0: not touching),
   * and each segment's pairs in pair order (CSR: seg_pairs[seg_pairs_start[i]
   * ...]), so that threads scatter onto the segments they own */
  td_pslot *pslot;
  size_t cap_pslot;
  uint32_t *seg_pairs_start, *seg_pairs;
  size_t cap_spstart, cap_sp;
  uint32_t *bucket_start;
  td_item *bucket_items;
  int32_t *cell; /* 3 per segment */
  size_t cap_buckets, cap_items;
  /* a dense grid over the cells the segments occupy (1 cell of padding all
   * round) when it is small enough, else hashed buckets (dense_n[0] == 0) */
  int32_t dense_lo[3];
  uint32_t dense_n[3];

  int finish_kick; /* compute_forces() ends with the second half kick */
  int dirty;      /* the stored forces are not those of the committed state */
  double crit_dt; /* cached; NAN when stale */
  tubedem_status crit_status;

  /* parallel step */
  int nthreads;           /* resolved from def.threads */
  struct td_tl *tl;       /* per-thread scratch, cap_tl entries */
  int cap_tl;
  double *elem_cache;     /* TD_EC per element, once per force evaluation: axis
                           * (a plane's normal), bounding radius, a
                           * cylinder's axis ends, and what the reach test
                           * reads (simd.h's TD_ER_*) */
  size_t cap_elem_cache;

  /* Verlet list of tube-tube pairs (pairs[], n_pairs): every pair whose
   * capsules were within skin + contact_margin when it was built at
   * positions ref; valid while no segment moved more than half the skin. */
  double skin;
  int pairs_valid;
  int rebuild_now;
  int fuse_drift;      /* compute_forces() starts with the first half kick and drift */
  int tube_contacts_now;
  uint64_t n_builds;
  size_t n_buckets;
  double *ref;  /* 6 per segment: centre and axis at the last build */
  double *ends; /* 6 per segment: capsule ends of the trial state */

  /* Element reach masks kept per tube (reach_cache_prepare): each tube's
   * masks, taken with its reach grown by rc_skin, hold while none of its
   * segment centres has moved rc_skin / 2 from rc_ref and no element
   * rc_skin / 4 from rc_eref (nor turned at all), each with some room for
   * rounding; rc_gen[t] == rc_generation marks tube t's as taken since the
   * elements' references and every change of the world. Of the changes,
   * adding or removing an element needs the new generation (an element
   * added where one was removed has not moved); the others (tubes, poses,
   * segments, a loaded state) move something or change a count, which the
   * checks see anyway. rc_mask: block b of 64 elements, segment i at
   * b * n_seg + i. */
  int rc_on;
  uint64_t rc_generation;
  double rc_skin;
  size_t rc_nseg, rc_ne, rc_ntubes;
  uint64_t *rc_mask;
  size_t cap_rc_mask;
  double *rc_ref; /* 3 per segment */
  size_t cap_rc_ref;
  uint64_t *rc_gen; /* per tube */
  size_t cap_rc_gen;
  double *rc_eref; /* 7 per element: position, orientation */
  size_t cap_rc_eref;
};

/* ------------------------------------------------------------------------ */

static tubedem_status world_error(tubedem_world *w, tubedem_status s, const char *fmt, ...)
    TUBEDEM_PRINTF(3, 4);

/* doubles per element in elem_cache; the layout is simd.h's TD_ER_* */
enum { TD_EC = TD_ER_SIZE };

static tubedem_status world_error(tubedem_world *w, tubedem_status s, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(w->message, sizeof w->message, fmt, ap);
  va_end(ap);
  if (w->def.log)
    w->def.log(TUBEDEM_LOG_ERROR, w->message, w->def.log_user_data);
  return s;
}

static tubedem_status world_from_err(tubedem_world *w, const tubedem_error *e)
{
  return world_error(w, e->status, "%s", e->message);
}

/* Grow *p (elements of size sz) to hold at least need, doubling. */
static int grow(const tubedem_allocator *a, void **p, size_t *cap, size_t need, size_t sz)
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

/* ------------------------------------------------------------------------ */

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
  w->ahead_on = 1;
  w->rc_on = 1;
  w->rc_generation = 1; /* rc_gen entries start at 0: none taken */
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
  tubedem_i_free(a, w->seg_ahead, w->cap_seg * sizeof *w->seg_ahead);
  tubedem_i_free(a, w->radius, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->kdent, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->cdent, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->gmass, w->cap_seg * sizeof(double));
  tubedem_i_free(a, w->seg_tube, w->cap_seg * sizeof(uint32_t));
  tubedem_i_free(a, w->cell, w->cap_seg * 3 * sizeof(int32_t));
  tubedem_i_free(a, w->pairs, w->cap_pairs * sizeof *w->pairs);
  tubedem_i_free(a, w->pslot, w->cap_pslot * sizeof *w->pslot);
  tubedem_i_free(a, w->seg_pairs_start, w->cap_spstart * sizeof(uint32_t));
  tubedem_i_free(a, w->seg_pairs, w->cap_sp * sizeof(uint32_t));
  tubedem_i_free(a, w->bucket_start, (w->cap_buckets + 1) * sizeof(uint32_t));
  tubedem_i_free(a, w->bucket_items, w->cap_items * sizeof *w->bucket_items);
  tubedem_i_free(a, w->ref, w->cap_seg * 6 * sizeof(double));
  tubedem_i_free(a, w->ends, w->cap_seg * 6 * sizeof(double));
  tubedem_i_free(a, w->elem_cache, w->cap_elem_cache * sizeof(double));
  tubedem_i_free(a, w->rc_mask, w->cap_rc_mask * sizeof(uint64_t));
  tubedem_i_free(a, w->rc_ref, w->cap_rc_ref * sizeof(double));
  tubedem_i_free(a, w->rc_gen, w->cap_rc_gen * sizeof(uint64_t));
  tubedem_i_free(a, w->rc_eref, w->cap_rc_eref * sizeof(double));
  tl_free(w);
  tubedem_allocator copy = w->alloc;
  tubedem_i_free(&copy, w, sizeof *w);
}

const char *tubedem_world_last_error(const tubedem_world *w) { return w ? w->message : ""; }

#define LOCKED_CHECK(w)                                                                    \
  do {                                                                                     \
    if (!(w))                                                                              \
      return TUBEDEM_E_INVALID;                                                            \
    if ((w)->locked)                                                                       \
      return world_error((w), TUBEDEM_E_LOCKED, "%s: the world is stepping (called from a " \
                                                "step callback)", __func__);               \
  } while (0)

/* ------------------------------------------------------------------------ */
/* Tubes                                                                    */
/* ------------------------------------------------------------------------ */

static td_tube *tube_get(const tubedem_world *w, tubedem_tube_id id)
{
  if (!w || id.index >= w->n_tubes)
    return NULL;
  td_tube *t = &w->tubes[id.index];
  if (t->generation != id.generation || !(t->generation & 1u))
    return NULL;
  return t;
}

/* Grow a set of parallel arrays from cap to at least need elements, all or
 * none: on failure every array keeps its memory and content. */
typedef struct td_arr {
  void **ptr;
  size_t elem;
} td_arr;

static int grow_set(const tubedem_allocator *a, const td_arr *arr, int count, size_t *cap,
                    size_t need, size_t first)
{
  if (need <= *cap)
    return 1;
  void *fresh[16];
  if (count > (int)(sizeof fresh / sizeof fresh[0]))
    return 0;
  size_t n = *cap ? *cap : first;
  while (n < need)
    n *= 2;
  for (int i = 0; i < count; i++) {
    fresh[i] = tubedem_i_alloc(a, n * arr[i].elem);
    if (!fresh[i]) {
      for (int k = 0; k < i; k++)
        tubedem_i_free(a, fresh[k], n * arr[k].elem);
      return 0;
    }
  }
  for (int i = 0; i < count; i++) {
    if (*arr[i].ptr && *cap)
      memcpy(fresh[i], *arr[i].ptr, *cap * arr[i].elem);
    tubedem_i_free(a, *arr[i].ptr, *cap * arr[i].elem);
    *arr[i].ptr = fresh[i];
  }
  *cap = n;
  return 1;
}

/* The per-segment arrays, for growing them together and for the memory
 * count (tubedem_world_get_stats). Returns how many (at most 16). */
static int segment_arrays(tubedem_world *w, td_arr *a)
{
  const td_arr segs[] = {
      {(void **)&w->seg[0], sizeof *w->seg[0]},     {(void **)&w->seg[1], sizeof *w->seg[1]},
      {(void **)&w->force[0], sizeof *w->force[0]}, {(void **)&w->force[1], sizeof *w->force[1]},
      {(void **)&w->mass, sizeof *w->mass},         {(void **)&w->radius, sizeof(double)},
      {(void **)&w->kdent, sizeof(double)},         {(void **)&w->cdent, sizeof(double)},
      {(void **)&w->gmass, sizeof(double)},         {(void **)&w->seg_tube, sizeof(uint32_t)},
      {(void **)&w->cell, 3 * sizeof(int32_t)},     {(void **)&w->ref, 6 * sizeof(double)},
      {(void **)&w->ends, 6 * sizeof(double)},      {(void **)&w->minv, sizeof *w->minv},
      {(void **)&w->seg_ahead, sizeof *w->seg_ahead},
  };
  const int n = (int)(sizeof segs / sizeof segs[0]);
  _Static_assert(sizeof segs / sizeof segs[0] <= 16, "segment_arrays: at most 16");
  memcpy(a, segs, sizeof segs);
  return n;
}

/* Make room for ns more segments, nj more joints and sb more state bytes. */
static int reserve_bodies(tubedem_world *w, size_t ns, size_t nj, size_t sb)
{
  td_arr segs[16];
  const int nsa = segment_arrays(w, segs);
  const td_arr joints[] = {
      {(void **)&w->jout[0], sizeof *w->jout[0]},
      {(void **)&w->jout[1], sizeof *w->jout[1]},
  };
  const td_arr states[] = {{(void **)&w->jstate[0], 1}, {(void **)&w->jstate[1], 1}};
  return grow_set(&w->alloc, segs, nsa, &w->cap_seg, w->n_seg + ns, 64) &&
         grow_set(&w->alloc, joints, 2, &w->cap_joint, w->n_joint + nj, 64) &&
         grow_set(&w->alloc, states, 2, &w->cap_state, w->state_bytes + sb, 1024);
}

/* Joint states are 16-byte aligned per tube so that any law's struct fits. */
static size_t align16(size_t n) { return (n + 15u) & ~(size_t)15u; }

tubedem_status tubedem_world_add_tube(tubedem_world *w, const tubedem_tube_def *def,
                                      tubedem_tube_id *id)
{
  LOCKED_CHECK(w);
  tubedem_error e;
  tubedem_error_clear(&e);
  if (!def)
    return world_error(w, TUBEDEM_E_INVALID, "tubedem_world_add_tube: def is NULL");
  if (!def->law)
    return world_error(w, TUBEDEM_E_INVALID, "tubedem_world_add_tube: law is NULL (required)");
  tubedem_tube_info info;
  if (tubedem_tube_derive(def, &info, &e) != TUBEDEM_OK)
    return world_from_err(w, &e);
  /* a law of our own when kb or cb were derived */
  tubedem_joint_law *own = NULL;
  if (def->flags & (TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO)) {
    if (!isfinite(info.kb))
      return world_error(w, TUBEDEM_E_INVALID,
                         "tube flags = %u: deriving kb or cb needs a built-in law, not '%s'",
                         def->flags, tubedem_joint_law_name(def->law));
    tubedem_bending_params p;
    memcpy(&p, tubedem_joint_law_params(def->law), sizeof p);
    p.kb = info.kb;
    p.cb = info.cb;
    if (tubedem_joint_law_create(tubedem_joint_law_get_type(def->law), &p, &w->alloc, &own, &e) !=
        TUBEDEM_OK)
      return world_from_err(w, &e);
    info.law = own;
  }
  if (tubedem_joint_law_check_def(info.law, &info.joint, &e) != TUBEDEM_OK) {
    tubedem_joint_law_destroy(own);
    return world_from_err(w, &e);
  }
  size_t ns = (size_t)info.n_segments, nj = (size_t)info.n_joints;
  size_t ss = tubedem_joint_law_state_size(info.law);
  size_t sb = align16(ss * nj);
  size_t slot = w->n_tubes;
  for (size_t i = 0; i < w->n_tubes; i++)
    if (!(w->tubes[i].generation & 1u)) {
      slot = i;
      break;
    }
  int ok = reserve_bodies(w, ns, nj, sb);
  if (ok && slot == w->n_tubes)
    ok = grow(&w->alloc, (void **)&w->tubes, &w->cap_tubes, w->n_tubes + 1, sizeof *w->tubes);
  if (!ok) {
    tubedem_joint_law_destroy(own);
    return world_error(w, TUBEDEM_E_NOMEM, "tubedem_world_add_tube: out of memory");
  }
  /* segments are appended at the end, whatever the slot */
  td_tube *t = &w->tubes[slot];
  uint32_t gen = (slot == w->n_tubes) ? 1u : t->generation + 1u;
  memset(t, 0, sizeof *t);
  t->generation = gen;
  t->def = *def;
  t->def.struct_size = sizeof t->def;
  t->info = info;
  t->own_law = own;
  t->seg0 = w->n_seg;
  t->nseg = ns;
  t->joint0 = w->n_joint;
  t->njoint = nj;
  t->state0 = w->state_bytes;
  t->state_size = ss;
  tubedem_tube_initial_states(def, &w->seg[0][t->seg0], ns);
  tubedem_body_mass bm = {info.segment_mass, info.inertia_axial, info.inertia_transverse};
  for (size_t i = 0; i < ns; i++) {
    size_t k = t->seg0 + i;
    w->mass[k] = bm;
    w->radius[k] = info.outer_radius;
    w->kdent[k] = info.k_radial;
    w->cdent[k] = info.c_radial;
    w->gmass[k] = info.gravity_mass;
    w->seg_tube[k] = (uint32_t)slot;
    memset(&w->force[0][k], 0, sizeof w->force[0][k]);
  }
  if (ss > 0)
    tubedem_joint_law_init_states(info.law, &info.joint, nj, w->jstate[0] + t->state0);
  memset(&w->jout[0][t->joint0], 0, nj * sizeof w->jout[0][0]);
  w->n_seg += ns;
  w->n_joint += nj;
  w->state_bytes += sb;
  if (slot == w->n_tubes)
    w->n_tubes++;
  w->crit_dt = NAN;
  w->minv_h = NAN;
  w->dirty = 1;
  w->rc_generation++;
  w->pairs_valid = 0;
  if (id) {
    id->index = (uint32_t)slot;
    id->generation = gen;
  }
  return TUBEDEM_OK;
}

/* Remove the segment range [s0, s0 + n) (and likewise joints, states) by
 * moving the later ones down. */
tubedem_status tubedem_world_remove_tube(tubedem_world *w, tubedem_tube_id id)
{
  LOCKED_CHECK(w);
  td_tube *t = tube_get(w, id);
  if (!t)
    return world_error(w, TUBEDEM_E_STALE, "tubedem_world_remove_tube: tube {%u, %u} does not exist",
                       id.index, id.generation);
  size_t s0 = t->seg0, ns = t->nseg, j0 = t->joint0, nj = t->njoint, b0 = t->state0;
  size_t sb = align16(t->state_size * nj);
  size_t tail_s = w->n_seg - s0 - ns, tail_j = w->n_joint - j0 - nj, tail_b = w->state_bytes - b0 - sb;
  memmove(&w->seg[0][s0], &w->seg[0][s0 + ns], tail_s * sizeof w->seg[0][0]);
  memmove(&w->force[0][s0], &w->force[0][s0 + ns], tail_s * sizeof w->force[0][0]);
  memmove(&w->mass[s0], &w->mass[s0 + ns], tail_s * sizeof w->mass[0]);
  memmove(&w->minv[s0], &w->minv[s0 + ns], tail_s * sizeof w->minv[0]);
  memmove(&w->radius[s0], &w->radius[s0 + ns], tail_s * sizeof(double));
  memmove(&w->kdent[s0], &w->kdent[s0 + ns], tail_s * sizeof(double));
  memmove(&w->cdent[s0], &w->cdent[s0 + ns], tail_s * sizeof(double));
  memmove(&w->gmass[s0], &w->gmass[s0 + ns], tail_s * sizeof(double));
  memmove(&w->seg_tube[s0], &w->seg_tube[s0 + ns], tail_s * sizeof(uint32_t));
  memmove(&w->jout[0][j0], &w->jout[0][j0 + nj], tail_j * sizeof w->jout[0][0]);
  if (tail_b)
    memmove(w->jstate[0] + b0, w->jstate[0] + b0 + sb, tail_b);
  w->n_seg -= ns;
  w->n_joint -= nj;
  w->state_bytes -= sb;
  for (size_t i = 0; i < w->n_tubes; i++) {
    td_tube *u = &w->tubes[i];
    if (!(u->generation & 1u) || u == t)
      continue;
    if (u->seg0 > s0)
      u->seg0 -= ns;
    if (u->joint0 > j0)
      u->joint0 -= nj;
    if (u->state0 > b0)
      u->state0 -= sb;
  }
  tubedem_joint_law_destroy(t->own_law);
  t->own_law = NULL;
  t->generation++; /* even: dead */
  /* contacts of the last step refer to old indices: drop them */
  w->n_contacts[0] = 0;
  w->crit_dt = NAN;
  w->dirty = 1;
  w->rc_generation++;
  w->pairs_valid = 0;
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_get_info(const tubedem_world *w, tubedem_tube_id id,
                                     tubedem_tube_info *info)
{
  const td_tube *t = tube_get(w, id);
  if (!t || !info)
    return t ? TUBEDEM_E_INVALID : TUBEDEM_E_STALE;
  *info = t->info;
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_get_segments(const tubedem_world *w, tubedem_tube_id id,
                                         tubedem_body_state *states, size_t n)
{
  const td_tube *t = tube_get(w, id);
  if (!t)
    return TUBEDEM_E_STALE;
  if (!states || n != t->nseg)
    return TUBEDEM_E_INVALID;
  memcpy(states, &w->seg[0][t->seg0], n * sizeof *states);
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_set_segments(tubedem_world *w, tubedem_tube_id id,
                                         const tubedem_body_state *states, size_t n)
{
  LOCKED_CHECK(w);
  td_tube *t = tube_get(w, id);
  if (!t)
    return world_error(w, TUBEDEM_E_STALE, "tubedem_tube_set_segments: stale tube {%u, %u}",
                       id.index, id.generation);
  if (!states)
    return world_error(w, TUBEDEM_E_INVALID, "tubedem_tube_set_segments: states is NULL");
  if (n != t->nseg)
    return world_error(w, TUBEDEM_E_INVALID, "tubedem_tube_set_segments: n = %zu: expected %zu",
                       n, t->nseg);
  for (size_t i = 0; i < n; i++) {
    const tubedem_body_state *s = &states[i];
    int ok = v3_finite(s->pos) && v3_finite(s->vel) && v3_finite(s->omega) && q_norm(s->rot) > 0.5 &&
             isfinite(q_norm(s->rot));
    if (!ok)
      return world_error(w, TUBEDEM_E_INVALID,
                         "tubedem_tube_set_segments: states[%zu] is not finite or its quaternion "
                         "is far from unit (|q| = %g)",
                         i, q_norm(s->rot));
  }
  for (size_t i = 0; i < n; i++) {
    w->seg[0][t->seg0 + i] = states[i];
    q_normalize(w->seg[0][t->seg0 + i].rot);
  }
  w->dirty = 1;
  w->rc_generation++;
  w->pairs_valid = 0;
  return TUBEDEM_OK;
}

tubedem_status tubedem_tube_get_joints(const tubedem_world *w, tubedem_tube_id id,
                                       tubedem_joint_output *joints, size_t n)
{
  const td_tube *t = tube_get(w, id);
  if (!t)
    return TUBEDEM_E_STALE;
  if ((n > 0 && !joints) || n != t->njoint)
    return TUBEDEM_E_INVALID;
  memcpy(joints, &w->jout[0][t->joint0], n * sizeof *joints);
  return TUBEDEM_OK;
}

const tubedem_joint_output *tubedem_i_tube_joints(const tubedem_world *w, tubedem_tube_id id, size_t *n)
{
  const td_tube *t = tube_get(w, id);
  *n = t ? t->njoint : 0;
  return t && t->njoint ? &w->jout[0][t->joint0] : NULL;
}

tubedem_status tubedem_tube_get_joint_states(const tubedem_world *w, tubedem_tube_id id,
                                             void *states, size_t size)
{
  const td_tube *t = tube_get(w, id);
  if (!t)
    return TUBEDEM_E_STALE;
  size_t need = t->state_size * t->njoint;
  if (size != need || (need > 0 && !states))
    return TUBEDEM_E_INVALID;
  if (need)
    memcpy(states, w->jstate[0] + t->state0, need);
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_get_tubes(const tubedem_world *w, tubedem_tube_id *ids, size_t n,
                                       size_t *count)
{
  if (!w || !count)
    return TUBEDEM_E_INVALID;
  size_t c = 0;
  for (size_t i = 0; i < w->n_tubes; i++) {
    if (!(w->tubes[i].generation & 1u))
      continue;
    if (ids && c < n) {
      ids[c].index = (uint32_t)i;
      ids[c].generation = w->tubes[i].generation;
    }
    c++;
  }
  *count = c;
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Elements                                                                 */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_element_def_init(tubedem_element_def *def, size_t struct_size)
{
  if (!def || struct_size < sizeof *def)
    return TUBEDEM_E_INVALID;
  memset(def, 0, sizeof *def);
  def->struct_size = sizeof *def;
  def->kind = TUBEDEM_ELEMENT_PLANE;
  def->rotation[0] = 1.0;
  def->radius = 0.01;
  def->half_length = 0.05;
  def->half_extents[0] = def->half_extents[1] = def->half_extents[2] = 0.05;
  return TUBEDEM_OK;
}

static td_element *element_get(const tubedem_world *w, tubedem_element_id id)
{
  if (!w || id.index >= w->n_elements)
    return NULL;
  td_element *e = &w->elements[id.index];
  if (e->generation != id.generation || !(e->generation & 1u))
    return NULL;
  return e;
}

static tubedem_status check_vec(tubedem_error *err, const char *what, const double *v)
{
  for (int i = 0; i < 3; i++)
    if (!isfinite(v[i]))
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "%s[%d] = %g: expected finite", what, i, v[i]);
  return TUBEDEM_OK;
}

static tubedem_status check_element_def(const tubedem_element_def *d, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "element def", d));
  if (d->struct_size < sizeof *d)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "element def struct_size = %zu: expected >= %zu (call "
                             "tubedem_element_def_init)",
                             d->struct_size, sizeof *d);
  if (d->kind < TUBEDEM_ELEMENT_PLANE || d->kind > TUBEDEM_ELEMENT_BOX)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "element kind = %d: expected PLANE (0), CYLINDER (1) or BOX (2)", d->kind);
  TD_TRY(check_vec(err, "position", d->position));
  TD_TRY(check_vec(err, "velocity", d->velocity));
  TD_TRY(check_vec(err, "omega", d->omega));
  double qn = q_norm(d->rotation);
  if (!isfinite(qn) || fabs(qn - 1.0) > 1e-6)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "rotation = (%g, %g, %g, %g): expected a unit quaternion", d->rotation[0],
                             d->rotation[1], d->rotation[2], d->rotation[3]);
  if (d->kind == TUBEDEM_ELEMENT_CYLINDER) {
    TD_TRY(td_check_pos(err, "radius", d->radius, "m"));
    TD_TRY(td_check_nonneg(err, "half_length", d->half_length, "m"));
  }
  if (d->kind == TUBEDEM_ELEMENT_BOX)
    for (int i = 0; i < 3; i++)
      if (!isfinite(d->half_extents[i]) || d->half_extents[i] <= 0)
        return tubedem_error_set(err, TUBEDEM_E_INVALID,
                                 "half_extents[%d] = %g m: expected a finite value > 0", i,
                                 d->half_extents[i]);
  TD_TRY(td_check_null(err, "contact", d->contact));
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_add_element(tubedem_world *w, const tubedem_element_def *def,
                                         tubedem_element_id *id)
{
  LOCKED_CHECK(w);
  tubedem_error e;
  tubedem_error_clear(&e);
  if (check_element_def(def, &e) != TUBEDEM_OK)
    return world_from_err(w, &e);
  size_t slot = w->n_elements;
  for (size_t i = 0; i < w->n_elements; i++)
    if (!(w->elements[i].generation & 1u)) {
      slot = i;
      break;
    }
  if (slot == w->n_elements &&
      !grow(&w->alloc, (void **)&w->elements, &w->cap_elements, w->n_elements + 1, sizeof *w->elements))
    return world_error(w, TUBEDEM_E_NOMEM, "tubedem_world_add_element: out of memory");
  td_element *el = &w->elements[slot];
  uint32_t gen = (slot == w->n_elements) ? 1u : el->generation + 1u;
  memset(el, 0, sizeof *el);
  el->generation = gen;
  el->def = *def;
  el->def.struct_size = sizeof el->def;
  tubedem_body_state *s = &el->state[0];
  v3_copy(s->pos, def->position);
  memcpy(s->rot, def->rotation, sizeof s->rot);
  q_normalize(s->rot);
  v3_copy(s->vel, def->velocity);
  v3_copy(s->omega, def->omega);
  if (slot == w->n_elements)
    w->n_elements++;
  w->crit_dt = NAN;
  w->dirty = 1;
  w->rc_generation++;
  if (id) {
    id->index = (uint32_t)slot;
    id->generation = gen;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_remove_element(tubedem_world *w, tubedem_element_id id)
{
  LOCKED_CHECK(w);
  td_element *e = element_get(w, id);
  if (!e)
    return world_error(w, TUBEDEM_E_STALE, "tubedem_world_remove_element: element {%u, %u} does not "
                                           "exist", id.index, id.generation);
  e->generation++;
  w->n_contacts[0] = 0;
  w->crit_dt = NAN;
  w->dirty = 1;
  w->rc_generation++;
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_set_velocity(tubedem_world *w, tubedem_element_id id,
                                            const double velocity[3], const double omega[3])
{
  LOCKED_CHECK(w);
  td_element *e = element_get(w, id);
  if (!e)
    return world_error(w, TUBEDEM_E_STALE, "tubedem_element_set_velocity: stale element {%u, %u}",
                       id.index, id.generation);
  tubedem_error err;
  static const double zero[3] = {0, 0, 0};
  if (!velocity)
    velocity = zero;
  if (!omega)
    omega = zero;
  if (check_vec(&err, "velocity", velocity) != TUBEDEM_OK || check_vec(&err, "omega", omega) != TUBEDEM_OK)
    return world_from_err(w, &err);
  v3_copy(e->state[0].vel, velocity);
  v3_copy(e->state[0].omega, omega);
  /* Not dirty: the forces stored from the last step stand for the first half
   * kick of the next one (the new velocity acts from that step on, like any
   * prescription that changes between steps). Recomputing them would double
   * the cost of every step of a ramped plunger. */
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_set_pose(tubedem_world *w, tubedem_element_id id,
                                        const double position[3], const double rot[4])
{
  LOCKED_CHECK(w);
  td_element *e = element_get(w, id);
  if (!e)
    return world_error(w, TUBEDEM_E_STALE, "tubedem_element_set_pose: stale element {%u, %u}",
                       id.index, id.generation);
  tubedem_error err;
  if (position && check_vec(&err, "position", position) != TUBEDEM_OK)
    return world_from_err(w, &err);
  if (rot) {
    double qn = q_norm(rot);
    if (!isfinite(qn) || fabs(qn - 1.0) > 1e-6)
      return world_error(w, TUBEDEM_E_INVALID,
                         "tubedem_element_set_pose: rot = (%g, %g, %g, %g): expected a unit "
                         "quaternion",
                         rot[0], rot[1], rot[2], rot[3]);
  }
  if (position)
    v3_copy(e->state[0].pos, position);
  if (rot) {
    memcpy(e->state[0].rot, rot, sizeof e->state[0].rot);
    q_normalize(e->state[0].rot);
  }
  w->dirty = 1;
  w->rc_generation++;
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_get_state(const tubedem_world *w, tubedem_element_id id,
                                         tubedem_body_state *state)
{
  const td_element *e = element_get(w, id);
  if (!e)
    return TUBEDEM_E_STALE;
  if (!state)
    return TUBEDEM_E_INVALID;
  *state = e->state[0];
  return TUBEDEM_OK;
}

tubedem_status tubedem_element_get_force(const tubedem_world *w, tubedem_element_id id,
                                         double force[3], double torque[3])
{
  const td_element *e = element_get(w, id);
  if (!e)
    return TUBEDEM_E_STALE;
  if (force)
    v3_copy(force, e->force[0]);
  if (torque)
    v3_copy(torque, e->torque[0]);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Forces                                                                   */
/* ------------------------------------------------------------------------ */

/*
 * Per-thread scratch of the step. Each worker writes only its own entry and
 * the force rows of the bodies it owns; what several bodies share (element
 * totals, both ends of a tube-tube contact, the contact list) is summed
 * afterwards by one thread in the documented order, so that every sum is
 * formed in the same order whatever the thread count.
 */
typedef struct td_hit {
  td_contact c;       /* record of an element contact */
  double fe[6];       /* force and torque the element received */
  uint32_t elem;
} td_hit;

typedef struct td_tl {
  td_hit *hits; /* element contacts of the segments this thread owns, segment by segment */
  size_t n_hits, cap_hits;
  td_contact *pc; /* tube-tube contacts of this thread's share of the pair list, in order */
  size_t n_pc, cap_pc;
  size_t pc_off; /* where they go in the world's list */
  td_pair *pairs; /* pair-list build: pairs (i, j) of this thread's i range, sorted */
  size_t n_pairs, cap_pairs;
  uint32_t *cand; /* candidates of one segment during the build */
  size_t cap_cand;
  tubedem_joint_input *jin; /* joint inputs of the tubes being evaluated */
  size_t cap_jin;
  tubedem_joint_kinematics *kin; /* and their kinematics */
  size_t cap_kin;
  /* that tube's element contacts, found but not yet evaluated */
  tubedem_contact_input *ein;
  tubedem_contact_output *eout;
  uint32_t *epend; /* segment, element of each */
  size_t n_ep, cap_ein, cap_eout, cap_epend;
  tubedem_status status;
  size_t bad;       /* first segment that left finite values (SIZE_MAX: none) */
  double moved;     /* largest displacement measure since the last build */
  double ahead_moved; /* the same, of its share of the drift done ahead */
  char pad[64];     /* keeps neighbouring threads' counters off one cache line */
} td_tl;

#ifdef _OPENMP
#define TD_THREAD() omp_get_thread_num()
#define TD_NTHREADS() omp_get_num_threads()
#define TD_BARRIER() _Pragma("omp barrier")
#else
#define TD_THREAD() 0
#define TD_NTHREADS() 1
#define TD_BARRIER() ((void)0)
#endif

/* Run fn(w, thread, threads) on the world's threads; with one thread, no
 * OpenMP region at all (nothing to start, and the same code path). fn may
 * use TD_BARRIER() only when threads > 1 (see forces_part). */
typedef void (*td_par_fn)(tubedem_world *w, int t, int nt);
static void run_parallel(tubedem_world *w, td_par_fn fn)
{
  int nt = w->nthreads;
  if (nt <= 1) {
    fn(w, 0, 1);
    return;
  }
#ifdef _OPENMP
#pragma omp parallel num_threads(nt)
  fn(w, TD_THREAD(), TD_NTHREADS());
#else
  fn(w, 0, 1);
#endif
}

/* Contiguous share [*lo, *hi) of n items for thread t of nt: thread order is
 * item order, which the serial gathers rely on. */
static void share(size_t n, int t, int nt, size_t *lo, size_t *hi)
{
  *lo = n * (size_t)t / (size_t)nt;
  *hi = n * (size_t)(t + 1) / (size_t)nt;
}

/* Grow a per-thread buffer. The world's allocator is called one thread at a
 * time (world.h says so); buffers persist, so this is rare after the first
 * steps. */
static int tl_grow(tubedem_world *w, void **p, size_t *cap, size_t need, size_t sz)
{
  if (need <= *cap)
    return 1;
  int ok;
#ifdef _OPENMP
  /* unnamed: a named critical section makes GCC emit a global lock symbol
   * (.gomp_critical_user_<name>) that the shared library would export */
#pragma omp critical
#endif
  ok = grow(&w->alloc, p, cap, need, sz);
  return ok;
}


static uint32_t cell_hash(int32_t x, int32_t y, int32_t z, uint32_t mask)
{
  uint32_t h = (uint32_t)x * 73856093u ^ (uint32_t)y * 19349663u ^ (uint32_t)z * 83492791u;
  return h & mask;
}

/* Make sure there are scratch entries for the world's threads. */
static int tl_reserve(tubedem_world *w)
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

static double bounding_radius(const tubedem_world *w, size_t i)
{
  return 0.5 * w->tubes[w->seg_tube[i]].info.segment_length + w->radius[i];
}

/* Bucket of a cell: its index in the dense grid, or its hash. */
static uint32_t cell_bucket(const tubedem_world *w, int32_t x, int32_t y, int32_t z)
{
  if (w->dense_n[0] == 0)
    return cell_hash(x, y, z, (uint32_t)(w->n_buckets - 1));
  return (uint32_t)(x - w->dense_lo[0]) +
         w->dense_n[0] * ((uint32_t)(y - w->dense_lo[1]) + w->dense_n[1] * (uint32_t)(z - w->dense_lo[2]));
}

/* Candidate k of bucket scans for segment i: appended to tl->cand when it is
 * a later segment, not a joined neighbour, within reach. 0 on no memory. */
static inline int consider(tubedem_world *w, td_tl *tl, size_t *nc, const td_item *it, size_t i,
                           uint32_t ti, const double *pi, double ri, double reach_pad)
{
  uint32_t j = it->seg;
  if (j <= i)
    return 1;
  if (it->tube == ti && (!w->def.self_contact || j - i <= 1))
    return 1; /* neighbours are joined, not in contact */
  double d[3];
  v3_sub(d, it->pos, pi);
  double reach = ri + it->reach + reach_pad;
  if (v3_dot(d, d) > reach * reach)
    return 1;
  if (!tl_grow(w, (void **)&tl->cand, &tl->cap_cand, *nc + 1, sizeof *tl->cand))
    return 0;
  tl->cand[(*nc)++] = j;
  return 1;
}

/*
 * Pair list build, thread t's share of segments i: every j > i whose
 * capsule comes within skin + contact_margin of i's (after the
 * bounding-sphere test against the grid's 27 neighbour cells), sorted by j,
 * so that the concatenation over threads is sorted by (i, j). In a dense
 * grid the three cells along x of each (y, z) row are consecutive buckets:
 * nine contiguous runs of items.
 */
static void build_pairs_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  tl->n_pairs = 0;
  const tubedem_body_state *seg = w->seg[1];
  const uint32_t *start = w->bucket_start;
  const td_item *items = w->bucket_items;
  const int dense = w->dense_n[0] != 0;
  const double reach_pad = w->def.contact_margin + w->skin;
  const td_simd_ops *simd = tubedem_i_simd();
  size_t lo, hi;
  share(w->n_seg, t, nt, &lo, &hi);
  for (size_t i = lo; i < hi && tl->status == TUBEDEM_OK; i++) {
    const int32_t *ci = &w->cell[3 * i];
    uint32_t ti = w->seg_tube[i];
    const double *pi = seg[i].pos;
    double ri = bounding_radius(w, i);
    size_t nc = 0;
    for (int dz = -1; dz <= 1; dz++)
      for (int dy = -1; dy <= 1; dy++) {
        int32_t cy = ci[1] + dy, cz = ci[2] + dz;
        if (dense) {
          uint32_t b = cell_bucket(w, ci[0] - 1, cy, cz);
          for (uint32_t k = start[b]; k < start[b + 3]; k++)
            if (!consider(w, tl, &nc, &items[k], i, ti, pi, ri, reach_pad)) {
              tl->status = TUBEDEM_E_NOMEM;
              return;
            }
          continue;
        }
        for (int dx = -1; dx <= 1; dx++) {
          int32_t cx = ci[0] + dx;
          uint32_t b = cell_bucket(w, cx, cy, cz);
          for (uint32_t k = start[b]; k < start[b + 1]; k++) {
            const td_item *it = &items[k];
            if (it->cell[0] != cx || it->cell[1] != cy || it->cell[2] != cz)
              continue; /* another cell sharing the bucket */
            if (!consider(w, tl, &nc, it, i, ti, pi, ri, reach_pad)) {
              tl->status = TUBEDEM_E_NOMEM;
              return;
            }
          }
        }
      }
    /* a few dozen candidates: insertion sort */
    for (size_t a = 1; a < nc; a++) {
      uint32_t v = tl->cand[a];
      size_t b = a;
      while (b > 0 && tl->cand[b - 1] > v) {
        tl->cand[b] = tl->cand[b - 1];
        b--;
      }
      tl->cand[b] = v;
    }
    /* the capsule test, batched (simd/capsule_lanes.inl: the overlap's bits are
     * tubedem_geometry_capsule_capsule's, so the same pairs pass) */
    enum { CHUNK = 32 };
    uint32_t ab[2 * CHUNK];
    tubedem_contact_geometry gc[CHUNK];
    for (size_t a = 0; a < nc; a++) {
      uint32_t j = tl->cand[a];
      if (a % CHUNK == 0) {
        size_t m = nc - a < CHUNK ? nc - a : CHUNK;
        for (size_t c = 0; c < m; c++) {
          ab[2 * c] = (uint32_t)i;
          ab[2 * c + 1] = tl->cand[a + c];
        }
        simd->capsule_pairs(w->ends, w->radius, ab, m, gc);
      }
      if (!(gc[a % CHUNK].overlap > -reach_pad))
        continue;
      if (!tl_grow(w, (void **)&tl->pairs, &tl->cap_pairs, tl->n_pairs + 1, sizeof *tl->pairs)) {
        tl->status = TUBEDEM_E_NOMEM;
        return;
      }
      tl->pairs[tl->n_pairs].a = (uint32_t)i;
      tl->pairs[tl->n_pairs].b = j;
      tl->n_pairs++;
    }
  }
}

/*
 * Rebuild the Verlet list of tube-tube pairs at the trial state: a uniform
 * grid of cells as wide as the largest bounding sphere plus the skin, hashed
 * into buckets by a counting sort (O(N), items within a bucket in segment
 * order), then each segment's 27 neighbour cells. Needs w->ends current.
 */
static tubedem_status rebuild_pairs(tubedem_world *w)
{
  size_t n = w->n_seg;
  const tubedem_body_state *seg = w->seg[1];
  w->n_pairs = 0;
  double rmax = 0, rmin = INFINITY;
  for (size_t i = 0; i < n; i++) {
    double rb = bounding_radius(w, i);
    if (rb > rmax)
      rmax = rb;
    if (w->radius[i] < rmin)
      rmin = w->radius[i];
  }
  /* half the smallest radius: in a settled pile a quarter rebuilt the list
   * every 14 steps and cost 4% more per step than this (bench/bulk.sh); a
   * skin of a whole radius was no faster still, with 40% more pairs */
  w->skin = w->def.contact_skin > 0 ? w->def.contact_skin : 0.5 * rmin;
  double h = 2.0 * rmax + w->def.contact_margin + w->skin;
  double inv = 1.0 / h;
  int32_t clo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, chi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
  for (size_t i = 0; i < n; i++)
    for (int k = 0; k < 3; k++) {
      double c = floor(seg[i].pos[k] * inv);
      if (c > 1e9) c = 1e9;
      if (!(c >= -1e9)) c = -1e9; /* NaN too: the step fails later, cleanly */
      int32_t ic = (int32_t)c;
      w->cell[3 * i + k] = ic;
      if (ic < clo[k]) clo[k] = ic;
      if (ic > chi[k]) chi[k] = ic;
    }
  /* Dense when the padded box of occupied cells has at most 4 cells per
   * segment (a pile, a bale: most scenes); hashed otherwise (a few tubes
   * flying apart), so memory stays O(N) either way. */
  double cells = 1.0;
  for (int k = 0; k < 3; k++)
    cells *= (double)chi[k] - (double)clo[k] + 3.0;
  size_t nb;
  if (cells <= 4.0 * (double)n + 64.0) {
    for (int k = 0; k < 3; k++) {
      w->dense_lo[k] = clo[k] - 1;
      w->dense_n[k] = (uint32_t)(chi[k] - clo[k] + 3);
    }
    nb = (size_t)cells;
  } else {
    w->dense_n[0] = w->dense_n[1] = w->dense_n[2] = 0;
    nb = 1;
    while (nb < 2 * n)
      nb *= 2;
  }
  /* +2: a dense row scan reads start[b + 3] for the last x cell */
  if (nb + 2 > w->cap_buckets) {
    uint32_t *p = tubedem_i_alloc(&w->alloc, (nb + 3) * sizeof *p);
    if (!p)
      return TUBEDEM_E_NOMEM;
    tubedem_i_free(&w->alloc, w->bucket_start, (w->cap_buckets + 1) * sizeof(uint32_t));
    w->bucket_start = p;
    w->cap_buckets = nb + 2;
  }
  if (!grow(&w->alloc, (void **)&w->bucket_items, &w->cap_items, n, sizeof *w->bucket_items))
    return TUBEDEM_E_NOMEM;
  w->n_buckets = nb;
  uint32_t *start = w->bucket_start;
  td_item *items = w->bucket_items;
  memset(start, 0, (nb + 3) * sizeof *start);
  for (size_t i = 0; i < n; i++)
    start[cell_bucket(w, w->cell[3 * i], w->cell[3 * i + 1], w->cell[3 * i + 2]) + 1]++;
  for (size_t b = 0; b < nb + 2; b++)
    start[b + 1] += start[b];
  for (size_t i = 0; i < n; i++) {
    uint32_t b = cell_bucket(w, w->cell[3 * i], w->cell[3 * i + 1], w->cell[3 * i + 2]);
    td_item *it = &items[start[b]++];
    v3_copy(it->pos, seg[i].pos);
    it->reach = bounding_radius(w, i);
    it->cell[0] = w->cell[3 * i];
    it->cell[1] = w->cell[3 * i + 1];
    it->cell[2] = w->cell[3 * i + 2];
    it->seg = (uint32_t)i;
    it->tube = w->seg_tube[i];
  }
  for (size_t b = nb + 2; b > 0; b--)
    start[b] = start[b - 1];
  start[0] = 0;

  int nt = w->nthreads;
  for (int t = 0; t < nt; t++) {
    w->tl[t].status = TUBEDEM_OK;
    w->tl[t].n_pairs = 0;
  }
  run_parallel(w, build_pairs_part);
  size_t total = 0;
  for (int t = 0; t < nt; t++) {
    if (w->tl[t].status != TUBEDEM_OK)
      return w->tl[t].status;
    total += w->tl[t].n_pairs;
  }
  if (!grow(&w->alloc, (void **)&w->pairs, &w->cap_pairs, total, sizeof *w->pairs))
    return TUBEDEM_E_NOMEM;
  for (int t = 0; t < nt; t++) {
    if (w->tl[t].n_pairs)
      memcpy(&w->pairs[w->n_pairs], w->tl[t].pairs, w->tl[t].n_pairs * sizeof *w->pairs);
    w->n_pairs += w->tl[t].n_pairs;
  }
  /* each segment's pairs, in pair order (a counting sort by segment) */
  if (!grow(&w->alloc, (void **)&w->pslot, &w->cap_pslot, w->n_pairs, sizeof *w->pslot) ||
      !grow(&w->alloc, (void **)&w->seg_pairs_start, &w->cap_spstart, n + 1, sizeof(uint32_t)) ||
      !grow(&w->alloc, (void **)&w->seg_pairs, &w->cap_sp, 2 * w->n_pairs, sizeof(uint32_t)))
    return TUBEDEM_E_NOMEM;
  uint32_t *sps = w->seg_pairs_start;
  memset(sps, 0, (n + 1) * sizeof *sps);
  for (size_t p = 0; p < w->n_pairs; p++) {
    sps[w->pairs[p].a + 1]++;
    sps[w->pairs[p].b + 1]++;
  }
  for (size_t i = 0; i < n; i++)
    sps[i + 1] += sps[i];
  for (size_t p = 0; p < w->n_pairs; p++) {
    w->seg_pairs[sps[w->pairs[p].a]++] = (uint32_t)p;
    w->seg_pairs[sps[w->pairs[p].b]++] = (uint32_t)p;
  }
  for (size_t i = n; i > 0; i--)
    sps[i] = sps[i - 1];
  sps[0] = 0;
  /* where every segment was, to tell when the list may miss a contact */
  for (size_t i = 0; i < n; i++) {
    v3_copy(&w->ref[6 * i], seg[i].pos);
    td_axis_of(seg[i].rot, &w->ref[6 * i + 3]);
  }
  w->pairs_valid = 1;
  w->n_builds++;
  return TUBEDEM_OK;
}

/*
 * How far segment i's axis (the core of its capsule) may have moved since
 * the list was built, squared and doubled: every point of the core moved by
 * at most |dpos| + S/2 |daxis|, and (a + b)^2 <= 2 (a^2 + b^2).
 */
static double moved_measure(const tubedem_world *w, size_t i, const tubedem_body_state *s)
{
  double n[3], dp[3], dn[3];
  td_axis_of(s->rot, n);
  v3_sub(dp, s->pos, &w->ref[6 * i]);
  v3_sub(dn, n, &w->ref[6 * i + 3]);
  double hs = 0.5 * w->tubes[w->seg_tube[i]].info.segment_length;
  return 2.0 * (v3_dot(dp, dp) + hs * hs * v3_dot(dn, dn));
}

/* The list stays valid while no core point moved more than half the skin:
 * two capsules that were farther apart than the skin then still do not
 * touch. 0.45 instead of 0.5 leaves room for rounding. */
static int pairs_stale(const tubedem_world *w, double moved)
{
  double lim = 0.45 * w->skin;
  return !w->pairs_valid || !(moved <= lim * lim);
}

/* Geometry of element e against segment k; 1 if they touch. */
static int element_geometry(const td_element *el, const tubedem_body_state *es, const double *ec,
                            const double *p0, const double *p1, double r, double margin,
                            tubedem_contact_geometry *g)
{
  switch (el->def.kind) {
  case TUBEDEM_ELEMENT_PLANE:
    return tubedem_geometry_plane_capsule(es->pos, ec, p0, p1, r, margin, g);
  case TUBEDEM_ELEMENT_CYLINDER:
    return tubedem_geometry_capsule_capsule(ec + 4, ec + 7, el->def.radius, p0, p1, r, margin, g);
  default:
    return tubedem_geometry_box_capsule(es->pos, es->rot, el->def.half_extents, p0, p1, r, margin, g);
  }
}

/* Contacts of every element with segment k (its ends in w->ends), scattered
 * onto f[k] in element order and recorded for the element totals. */
static tubedem_status element_contact(tubedem_world *w, td_tl *tl, size_t k, size_t ei,
                                      const tubedem_contact_geometry *cyl);
static tubedem_status element_contacts_flush(tubedem_world *w, td_tl *tl);

/* Index of the lowest set bit of m != 0. */
static inline size_t td_ctz64(uint64_t m)
{
#if defined(__GNUC__)
  return (size_t)__builtin_ctzll(m);
#else
  size_t i = 0;
  while (!(m & 1u)) {
    m >>= 1;
    i++;
  }
  return i;
#endif
}

/*
 * Segment-element pairs that passed the reach test, up to TD_ECHUNK at a
 * time, in the order their contacts are recorded. A cylinder's geometry is
 * a capsule pair's, so those of a chunk go to the batched capsule kernel in
 * one call (simd/capsule_lanes.inl: the same bits as
 * tubedem_geometry_capsule_capsule) before the pairs are taken in order: in
 * a bending test the three scalar calls per step had cost about 9% of it
 * (perf). Planes and boxes keep their scalar calls.
 */
enum { TD_ECHUNK = 32 };
typedef struct td_echunk {
  uint32_t n, ncyl;
  uint32_t k[TD_ECHUNK], ei[TD_ECHUNK];
  int32_t slot[TD_ECHUNK];          /* index into g of a cylinder pair, else -1 */
  double ends[12 * TD_ECHUNK];     /* cylinder axis, then segment, as capsule pairs */
  double r[2 * TD_ECHUNK];
  uint32_t ab[2 * TD_ECHUNK];
  tubedem_contact_geometry g[TD_ECHUNK];
} td_echunk;

static tubedem_status echunk_flush(tubedem_world *w, td_tl *tl, td_echunk *c)
{
  if (c->ncyl > 0) {
    /* fewer than four: the last pair repeated, so that one four-wide batch
     * does them (simd.h's batches narrow to pairs below their width);
     * the repeats' results are not read */
    size_t m = c->ncyl;
    for (; m < 4; m++) {
      c->ab[2 * m] = c->ab[2 * (m - 1)];
      c->ab[2 * m + 1] = c->ab[2 * (m - 1) + 1];
    }
    tubedem_i_simd()->capsule_pairs(c->ends, c->r, c->ab, m, c->g);
  }
  for (uint32_t i = 0; i < c->n; i++)
    TD_TRY(element_contact(w, tl, c->k[i], c->ei[i], c->slot[i] >= 0 ? &c->g[c->slot[i]] : NULL));
  c->n = c->ncyl = 0;
  return TUBEDEM_OK;
}

/* Segment k against the elements whose bits are set in mask (elements
 * base, base + 1, ...), in element order, into the chunk. */
static tubedem_status element_contacts_masked(tubedem_world *w, td_tl *tl, td_echunk *c, size_t k,
                                              size_t base, uint64_t mask)
{
  while (mask) {
    size_t j = td_ctz64(mask);
    mask &= mask - 1;
    if (c->n == TD_ECHUNK)
      TD_TRY(echunk_flush(w, tl, c));
    const size_t ei = base + j;
    const uint32_t i = c->n++;
    c->k[i] = (uint32_t)k;
    c->ei[i] = (uint32_t)ei;
    c->slot[i] = -1;
    const td_element *el = &w->elements[ei];
    if (el->def.kind == TUBEDEM_ELEMENT_CYLINDER) {
      const uint32_t q = c->ncyl++;
      const double *ec = &w->elem_cache[TD_EC * ei];
      memcpy(&c->ends[12 * q], ec + 4, 6 * sizeof(double));
      memcpy(&c->ends[12 * q + 6], &w->ends[6 * k], 6 * sizeof(double));
      c->r[2 * q] = el->def.radius;
      c->r[2 * q + 1] = w->radius[k];
      c->ab[2 * q] = 2 * q;
      c->ab[2 * q + 1] = 2 * q + 1;
      c->slot[i] = (int32_t)q;
    }
  }
  return TUBEDEM_OK;
}

/* The element contacts of tube tb's segments: which elements each can reach,
 * up to 64 at a time for all of its segments in one batched call (simd.h's
 * element_reach; a test and a branch per segment and element mispredicted
 * often), then the contacts of the set bits, segment by segment and in
 * element order. */
static tubedem_status tube_element_contacts(tubedem_world *w, td_tl *tl, const td_tube *tb)
{
  const size_t ns = tb->nseg;
  const tubedem_body_state *seg = &w->seg[1][tb->seg0];
  const double sreach = 0.5 * tb->info.segment_length + w->radius[tb->seg0];
  td_echunk c;
  c.n = c.ncyl = 0;
  /* the masks kept (reach_cache_prepare), valid while no segment centre
   * has moved rc_skin / 2: every segment-element pair they leave out was
   * more than rc_skin beyond reach when taken, and since then the
   * segment has moved less than half of that and the element less than
   * the other half (its references hold it within rc_skin / 4 of one
   * point), so the same contacts are found */
  const size_t ti = (size_t)(tb - w->tubes);
  double *ref = &w->rc_ref[3 * tb->seg0];
  int keep = w->rc_gen[ti] == w->rc_generation;
  const double lim = 0.2 * w->rc_skin * w->rc_skin; /* 0.25, less room for rounding */
  for (size_t i = 0; i < ns && keep; i++) {
    double d[3];
    v3_sub(d, seg[i].pos, &ref[3 * i]);
    keep = v3_dot(d, d) < lim; /* NaN: taken afresh */
  }
  if (!keep) {
    for (size_t base = 0; base < w->n_elements; base += 64) {
      size_t m = w->n_elements - base < 64 ? w->n_elements - base : 64;
      tubedem_i_simd()->element_reach(&w->elem_cache[TD_EC * base], m, seg, ns, sreach + w->rc_skin,
                                      &w->rc_mask[(base / 64) * w->n_seg + tb->seg0]);
    }
    for (size_t i = 0; i < ns; i++)
      v3_copy(&ref[3 * i], seg[i].pos);
    w->rc_gen[ti] = w->rc_generation;
  }
  for (size_t base = 0; base < w->n_elements; base += 64) {
    const uint64_t *mask = &w->rc_mask[(base / 64) * w->n_seg + tb->seg0];
    for (size_t i = 0; i < ns; i++)
      TD_TRY(element_contacts_masked(w, tl, &c, tb->seg0 + i, base, mask[i]));
  }
  TD_TRY(echunk_flush(w, tl, &c));
  return element_contacts_flush(w, tl);
}

/* The contact(s) of element ei with segment k, if they touch: their inputs
 * queued for element_contacts_flush(). */
static tubedem_status element_contact(tubedem_world *w, td_tl *tl, size_t k, size_t ei,
                                      const tubedem_contact_geometry *cyl)
{
  const tubedem_body_state *seg = w->seg[1];
  const double margin = 0.0;
  const double *p0 = &w->ends[6 * k], *p1 = &w->ends[6 * k + 3];
  const td_element *el = &w->elements[ei];
  const tubedem_body_state *es = &el->state[1];
  const double *ec = &w->elem_cache[TD_EC * ei];
  double er = el->def.kind == TUBEDEM_ELEMENT_CYLINDER ? el->def.radius : INFINITY;
  /* A plane meets a capsule at its end spheres (the deepest points are
   * ends unless the axis is parallel): one contact per end keeps a lying
   * segment supported at both ends instead of see-sawing between them;
   * each carries half the segment's denting stiffness, so a segment
   * lying flat dents as one. */
  int parts = el->def.kind == TUBEDEM_ELEMENT_PLANE ? 2 : 1;
  double kd = parts == 2 ? 0.5 * w->kdent[k] : w->kdent[k];
  double cd = parts == 2 ? 0.5 * w->cdent[k] : w->cdent[k];
  for (int part = 0; part < parts; part++) {
    const double *q0 = p0, *q1 = p1;
    if (parts == 2) {
      q0 = q1 = part == 0 ? p0 : p1;
      /* an end sphere clear of the plane by more than rounding (the
       * kernel's height differs from this one by a few ulps of the
       * distance): skip the call, it would report no overlap. Most
       * segments of a pile's lower layers are within a plane's reach but
       * only the lowest layer touches. |e| by its 1-norm, which is no
       * smaller: the slack only grows, and no square root. */
      double e[3];
      v3_sub(e, q0, es->pos);
      double e1 = fabs(e[0]) + fabs(e[1]) + fabs(e[2]);
      if (v3_dot(e, ec) - w->radius[k] > 1e-9 * (w->radius[k] + e1))
        continue;
    }
    tubedem_contact_geometry geo;
    if (cyl)
      geo = *cyl; /* a cylinder's, batched (parts is 1) */
    else if (!element_geometry(el, es, ec, q0, q1, w->radius[k], margin, &geo))
      continue;
    if (!(geo.overlap > 0))
      continue;
    size_t n = tl->n_ep;
    if (!tl_grow(w, (void **)&tl->ein, &tl->cap_ein, n + 1, sizeof *tl->ein) ||
        !tl_grow(w, (void **)&tl->eout, &tl->cap_eout, n + 1, sizeof *tl->eout) ||
        !tl_grow(w, (void **)&tl->epend, &tl->cap_epend, 2 * (n + 1), sizeof *tl->epend))
      return TUBEDEM_E_NOMEM;
    tubedem_contact_input_make(&geo, es, er, INFINITY, INFINITY, 0.0, &seg[k], w->radius[k],
                               w->mass[k].mass, kd, cd, &tl->ein[n]);
    tl->epend[2 * n] = (uint32_t)k;
    tl->epend[2 * n + 1] = (uint32_t)ei;
    tl->n_ep = n + 1;
  }
  return TUBEDEM_OK;
}

/* The element contacts found for a tube: the contact law for each run of
 * contacts with one model in a single call (several per vector register:
 * simd/contact_lanes.inl), then, in the order found, each one's forces and record. */
static tubedem_status element_contacts_flush(tubedem_world *w, td_tl *tl)
{
  const size_t n = tl->n_ep;
  tl->n_ep = 0;
  for (size_t a = 0, b; a < n; a = b) {
    const tubedem_contact_model *model = w->elements[tl->epend[2 * a + 1]].def.contact;
    for (b = a + 1; b < n && w->elements[tl->epend[2 * b + 1]].def.contact == model; b++)
      ;
    TD_TRY(tubedem_contact_evaluate(model, b - a, &tl->ein[a], &tl->eout[a]));
  }
  if (!tl_grow(w, (void **)&tl->hits, &tl->cap_hits, tl->n_hits + n, sizeof *tl->hits))
    return TUBEDEM_E_NOMEM;
  const tubedem_body_state *seg = w->seg[1];
  tubedem_body_force *f = w->force[1];
  for (size_t i = 0; i < n; i++) {
    const uint32_t k = tl->epend[2 * i], ei = tl->epend[2 * i + 1];
    const tubedem_contact_input *in = &tl->ein[i];
    const tubedem_contact_output *out = &tl->eout[i];
    tubedem_body_force fe;
    memset(&fe, 0, sizeof fe);
    tubedem_contact_scatter(in, out, &w->elements[ei].state[1], &seg[k], &fe, &f[k]);
    td_hit *h = &tl->hits[tl->n_hits++];
    h->elem = ei;
    v3_copy(h->fe, fe.force);
    v3_copy(h->fe + 3, fe.torque);
    h->c.rec.body_a = -1 - (int32_t)ei;
    h->c.rec.body_b = (int32_t)k;
    v3_copy(h->c.rec.point, in->point);
    v3_copy(h->c.rec.normal, in->normal);
    v3_copy(h->c.rec.force, out->force);
    h->c.rec.overlap = in->overlap;
    h->c.energy = out->energy;
  }
  return TUBEDEM_OK;
}

/* The largest of moved and the displacement measures of segments a..b-1
 * at states s (indexed as the segments), when there is a pair list to keep
 * valid; else moved. NaN counts as infinite: the list is rebuilt, and the
 * step fails later. */
static double moved_max(const tubedem_world *w, size_t a, size_t b, const tubedem_body_state *s,
                        double moved)
{
  if (!(w->pairs_valid && w->def.tube_contact != NULL))
    return moved;
  for (size_t i = a; i < b; i++) {
    double m = moved_measure(w, i, &s[i]);
    if (!(m <= moved))
      moved = isnan(m) ? INFINITY : m;
  }
  return moved;
}

/* The first half kick and drift of tubes t0..t1's segments (the step's
 * first pass, fused into the force pass so that each segment's new state is
 * still in cache when its forces read it), and the largest displacement
 * since the pair list was built into tl->moved. Contiguous segments go in
 * one batched call. */
static void drift_range(tubedem_world *w, td_tl *tl, size_t a, size_t b)
{
  if (b <= a)
    return;
  const double dt = w->def.dt;
  tubedem_body_state *s1 = w->seg[1];
  tubedem_i_simd()->kick_drift(&w->seg[0][a], &w->force[0][a], &w->minv[a], dt, &s1[a], b - a);
  tl->moved = moved_max(w, a, b, s1, tl->moved);
}

static void drift_tubes(tubedem_world *w, td_tl *tl, size_t t0, size_t t1)
{
  size_t a = 0, b = 0; /* the current run of contiguous segments */
  for (size_t ti = t0; ti < t1; ti++) {
    const td_tube *tb = &w->tubes[ti];
    if (!(tb->generation & 1u) || tb->nseg == 0)
      continue;
    if (tb->seg0 != b) {
      drift_range(w, tl, a, b);
      a = tb->seg0;
    }
    b = tb->seg0 + tb->nseg;
  }
  drift_range(w, tl, a, b);
}

/*
 * Thread t's share of the bodies' own forces: for each of its tubes,
 * gravity, the joints (tubedem_tube_joint_forces, which scatters onto the
 * tube's own segments only), the segment ends, and the element contacts of
 * its segments. Tubes own disjoint segments, so no two threads write one
 * force row.
 */
static void own_forces_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  tl->n_hits = 0;
  tl->n_ep = 0;
  tl->status = TUBEDEM_OK;
  const tubedem_body_state *seg = w->seg[1];
  tubedem_body_force *f = w->force[1];
  const double *g = w->def.gravity;
  const td_simd_ops *simd = tubedem_i_simd();
  size_t lo, hi;
  share(w->n_tubes, t, nt, &lo, &hi);
  tubedem_status joint_status = TUBEDEM_OK, elem_status = TUBEDEM_OK;
  /* Tubes in chunks of up to TD_JCHUNK joints: each tube's setup and joint
   * inputs, then the kinematics of the whole chunk in one batched call
   * (simd/joint_kin_lanes.inl: full vector registers, where a 6-joint tube alone
   * fills one and a half), then each tube's joints and their scatter: the
   * pieces of host.h's tubedem_tube_joint_forces, in its order for each
   * tube. A chunk's inputs and kinematics (about 100 kB) stay in cache. */
  enum { TD_JCHUNK = 256 };
  for (size_t t0 = lo, t1; t0 < hi; t0 = t1) {
    size_t nj = 0;
    for (t1 = t0; t1 < hi; t1++) {
      const td_tube *tb = &w->tubes[t1];
      size_t add = (tb->generation & 1u) ? tb->njoint : 0;
      if (nj > 0 && nj + add > TD_JCHUNK)
        break;
      nj += add;
    }
    if (!tl_grow(w, (void **)&tl->jin, &tl->cap_jin, nj, sizeof *tl->jin) ||
        !tl_grow(w, (void **)&tl->kin, &tl->cap_kin, nj, sizeof *tl->kin)) {
      tl->status = TUBEDEM_E_NOMEM;
      return;
    }
    if (w->fuse_drift)
      drift_tubes(w, tl, t0, t1);
    size_t off = 0;
    for (size_t ti = t0; ti < t1; ti++) {
      const td_tube *tb = &w->tubes[ti];
      if (!(tb->generation & 1u))
        continue;
      /* gravity, no torque yet, the axis ends (batched: simd/segment_lanes.inl) */
      simd->segment_setup(&seg[tb->seg0], tb->nseg, 0.5 * tb->info.segment_length,
                             &w->gmass[tb->seg0], g, &f[tb->seg0], &w->ends[6 * tb->seg0]);
      if (tb->njoint > 0) {
        simd->joint_inputs(&seg[tb->seg0], tb->nseg, tb->info.segment_length, &tl->jin[off]);
        off += tb->njoint;
      }
    }
    if (nj > 0)
      simd->joint_kinematics(tl->jin, nj, tl->kin);
    off = 0;
    for (size_t ti = t0; ti < t1; ti++) {
      const td_tube *tb = &w->tubes[ti];
      if (!(tb->generation & 1u) || tb->njoint == 0)
        continue;
      tubedem_status s = tubedem_i_tube_joint_forces_kin(
          &tb->info, tb->nseg, &seg[tb->seg0], tb->state_size ? w->jstate[0] + tb->state0 : NULL,
          tb->state_size ? w->jstate[1] + tb->state0 : NULL, &tl->jin[off], &tl->kin[off],
          &w->jout[1][tb->joint0], &f[tb->seg0]);
      if (s != TUBEDEM_OK)
        joint_status = s; /* the last failing tube's, as a serial loop reports */
      off += tb->njoint;
    }
    /* the chunk's element contacts, after its joints (each segment's sum:
     * gravity, joints, elements), while its states and ends are in cache;
     * not once the step has failed. A joint's failure is reported before
     * an element contact's, as when all joints came first. */
    for (size_t ti = t0; ti < t1 && w->n_elements > 0 && joint_status == TUBEDEM_OK &&
                         elem_status == TUBEDEM_OK;
         ti++) {
      const td_tube *tb = &w->tubes[ti];
      if (tb->generation & 1u)
        elem_status = tube_element_contacts(w, tl, tb);
    }
  }
  tl->status = joint_status != TUBEDEM_OK ? joint_status : elem_status;
}

/* Thread t's share of the pair list: geometry and contact law, into its
 * own list of contacts (in pair order). Reads w->ends of any segment. */
static void pair_contacts_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  tl->n_pc = 0;
  if (!w->def.tube_contact)
    return;
  const tubedem_body_state *seg = w->seg[1];
  size_t lo, hi;
  share(w->n_pairs, t, nt, &lo, &hi);
  /* In chunks: the geometry of every pair, then one contact-law call for
   * the chunk's touching pairs, so that both run several pairs per vector
   * register (simd/capsule_lanes.inl, simd/contact_lanes.inl: the same bits as one by
   * one), then the records in pair order. */
  enum { CHUNK = 64 };
  tubedem_contact_geometry gc[CHUNK];
  tubedem_contact_input in[CHUNK];
  tubedem_contact_output out[CHUNK];
  uint32_t hit[CHUNK];
  _Static_assert(sizeof(td_pair) == 2 * sizeof(uint32_t), "td_pair: a, b packed");
  for (size_t p0 = lo; p0 < hi; p0 += CHUNK) {
    const size_t m = hi - p0 < CHUNK ? hi - p0 : CHUNK;
    tubedem_i_simd()->capsule_pairs(w->ends, w->radius, &w->pairs[p0].a, m, gc);
    size_t nh = 0;
    for (size_t q = 0; q < m; q++) {
      w->pslot[p0 + q].on = 0;
      if (!(gc[q].overlap > 0))
        continue;
      uint32_t a = w->pairs[p0 + q].a, b = w->pairs[p0 + q].b;
      tubedem_contact_input_make(&gc[q], &seg[a], w->radius[a], w->mass[a].mass, w->kdent[a],
                                 w->cdent[a], &seg[b], w->radius[b], w->mass[b].mass, w->kdent[b],
                                 w->cdent[b], &in[nh]);
      hit[nh++] = (uint32_t)q;
    }
    if (nh == 0)
      continue;
    tubedem_status s = tubedem_contact_evaluate(w->def.tube_contact, nh, in, out);
    if (s != TUBEDEM_OK) {
      tl->status = s;
      return;
    }
    if (!tl_grow(w, (void **)&tl->pc, &tl->cap_pc, tl->n_pc + nh, sizeof *tl->pc)) {
      tl->status = TUBEDEM_E_NOMEM;
      return;
    }
    for (size_t h = 0; h < nh; h++) {
      size_t p = p0 + hit[h];
      td_pslot *slot = &w->pslot[p];
      v3_copy(slot->point, in[h].point);
      v3_copy(slot->force, out[h].force);
      slot->on = 1;
      td_contact *c = &tl->pc[tl->n_pc++];
      c->rec.body_a = (int32_t)w->pairs[p].a;
      c->rec.body_b = (int32_t)w->pairs[p].b;
      v3_copy(c->rec.point, in[h].point);
      v3_copy(c->rec.normal, in[h].normal);
      v3_copy(c->rec.force, out[h].force);
      c->rec.overlap = in[h].overlap;
      c->energy = out[h].energy;
    }
  }
}

/* Whether the pair list must be rebuilt before the pairs are evaluated,
 * from the threads' displacements when the drift ran in this pass (every
 * thread reads the same values after the barrier, so all agree). */
static int rebuild_due(const tubedem_world *w)
{
  if (!w->fuse_drift)
    return w->rebuild_now;
  double moved = w->pairs_valid ? 0.0 : INFINITY;
  for (int t = 0; t < w->nthreads; t++)
    if (!(w->tl[t].moved <= moved))
      moved = w->tl[t].moved;
  return w->tube_contacts_now && pairs_stale(w, moved);
}

static void forces_part(tubedem_world *w, int t, int nt)
{
  own_forces_part(w, t, nt);
  /* every segment's ends are written before the pairs read them. Only in a
   * team of our own: with one thread run_parallel() calls us outside any
   * region, and an orphaned barrier would then bind to the host's team if
   * the host steps worlds from inside its own parallel region (one world
   * per thread is allowed), stalling or breaking it. */
  if (nt > 1) {
    TD_BARRIER();
  }
  if (w->tl[t].status == TUBEDEM_OK && !rebuild_due(w))
    pair_contacts_part(w, t, nt);
}

static void pairs_part(tubedem_world *w, int t, int nt)
{
  w->tl[t].status = TUBEDEM_OK;
  pair_contacts_part(w, t, nt);
}


/*
 * Thread t's end of a force evaluation: its tube-tube contact records into
 * the world's list at its offset, then for each segment it owns the
 * tube-tube contacts in pair order (the order of the public kernels' serial
 * loop, so the same sums), then, when the step asks, the second half kick
 * and the finiteness check. The segment range is the drift's and the
 * kick's, so a thread touches the rows it already has in cache.
 */
static void finish_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  if (tl->n_pc)
    memcpy(w->contacts[1] + tl->pc_off, tl->pc, tl->n_pc * sizeof *tl->pc);
  tubedem_body_state *s1 = w->seg[1];
  tubedem_body_force *f = w->force[1];
  const uint32_t *sps = w->seg_pairs_start, *sp = w->seg_pairs;
  const int scatter = w->n_pairs > 0, kick = w->finish_kick;
  size_t lo, hi;
  share(w->n_seg, t, nt, &lo, &hi);
  tl->bad = SIZE_MAX;
  if (scatter) {
    for (size_t i = lo; i < hi; i++)
      for (uint32_t k = sps[i]; k < sps[i + 1]; k++) {
        const td_pslot *sl = &w->pslot[sp[k]];
        if (sl->on)
          td_contact_scatter_one(sl->point, sl->force, w->pairs[sp[k]].b == i ? 1.0 : -1.0, &s1[i],
                                 &f[i]);
      }
  }
  if (kick && hi > lo && w->ahead_make) {
    /* the kick and the next step's kick and drift, one load of each body
     * (simd/kick_lanes.inl), in blocks whose new states are still in cache for
     * their displacement measure */
    const double dt = w->def.dt;
    double moved = 0.0;
    enum { BLOCK = 64 };
    for (size_t a = lo; a < hi; a += BLOCK) {
      const size_t b = hi - a < BLOCK ? hi : a + BLOCK;
      size_t bad = tubedem_i_simd()->kick_check_drift(&s1[a], &f[a], &w->minv[a], dt, &w->seg_ahead[a], b - a);
      if (bad < b - a && tl->bad == SIZE_MAX)
        tl->bad = a + bad;
      moved = moved_max(w, a, b, w->seg_ahead, moved);
    }
    tl->ahead_moved = moved;
  } else if (kick && hi > lo) {
    /* batched (simd/kick_lanes.inl); each body's kick reads only its own row, now
     * complete */
    size_t bad = tubedem_i_simd()->kick_check(&s1[lo], &f[lo], &w->minv[lo], hi - lo);
    if (bad < hi - lo)
      tl->bad = lo + bad;
  }
}

/*
 * All forces at the trial state seg[1]: gravity, joints (updating trial
 * joint states), element contacts, tube-tube contacts, added onto each body
 * in that order. Fills force[1], jout[1], jstate[1], contacts[1] and
 * elements' force[1]. `moved` is the largest displacement measure of the
 * trial state since the pair list was built (INFINITY: unknown).
 */
/* A grown array zeroed whole (its old contents are dropped: the callers
 * take everything afresh after growing). */
static int grow_zeroed(const tubedem_allocator *a, void **p, size_t *cap, size_t need, size_t sz)
{
  if (need <= *cap)
    return 1;
  tubedem_i_free(a, *p, *cap * sz);
  *p = NULL;
  *cap = 0;
  if (!grow(a, p, cap, need, sz))
    return 0;
  memset(*p, 0, *cap * sz);
  return 1;
}

/*
 * The element reach masks' references, once per force evaluation (one
 * thread, after elem_cache). Any element moved by rc_skin / 4 or more since
 * its reference, or turned by any amount, or a change in the numbers of
 * segments, tubes or elements, starts a new generation: every tube takes
 * its masks afresh (tube_element_contacts). The skin is a quarter of the
 * smallest segment radius: a tube then keeps its masks while its segments
 * and the elements together have moved less than that (in a bending test
 * a few hundred thousand steps).
 */
static tubedem_status reach_cache_prepare(tubedem_world *w)
{
  if (w->n_elements == 0)
    return TUBEDEM_OK;
  int fresh = w->rc_nseg != w->n_seg || w->rc_ne != w->n_elements || w->rc_ntubes != w->n_tubes;
  if (fresh) {
    const size_t nblk = (w->n_elements + 63) / 64;
    if (!grow_zeroed(&w->alloc, (void **)&w->rc_mask, &w->cap_rc_mask, nblk * w->n_seg, sizeof(uint64_t)) ||
        !grow_zeroed(&w->alloc, (void **)&w->rc_ref, &w->cap_rc_ref, 3 * w->n_seg, sizeof(double)) ||
        !grow_zeroed(&w->alloc, (void **)&w->rc_gen, &w->cap_rc_gen, w->n_tubes, sizeof(uint64_t)) ||
        !grow_zeroed(&w->alloc, (void **)&w->rc_eref, &w->cap_rc_eref, 7 * w->n_elements, sizeof(double))) {
      w->rc_nseg = w->rc_ne = w->rc_ntubes = 0; /* tried again next time */
      return TUBEDEM_E_NOMEM;
    }
  } else {
    /* a quarter of the skin: two evaluations of one generation then see
     * an element less than half the skin apart, and a tube's segments move
     * less than the other half (tube_element_contacts) */
    const double lim = 0.05 * w->rc_skin * w->rc_skin; /* 0.0625 less room for rounding */
    for (size_t ei = 0; ei < w->n_elements && !fresh; ei++) {
      const tubedem_body_state *es = &w->elements[ei].state[1];
      const double *r = &w->rc_eref[7 * ei];
      double d[3];
      v3_sub(d, es->pos, r);
      /* NaN counts as moved; a turn of any size as well */
      uint64_t qa[4], qb[4];
      memcpy(qa, es->rot, sizeof qa);
      memcpy(qb, r + 3, sizeof qb);
      fresh = !(v3_dot(d, d) < lim) || ((qa[0] ^ qb[0]) | (qa[1] ^ qb[1]) | (qa[2] ^ qb[2]) | (qa[3] ^ qb[3])) != 0;
    }
  }
  if (fresh) {
    double rmin = INFINITY;
    for (size_t i = 0; i < w->n_seg; i++)
      rmin = w->radius[i] < rmin ? w->radius[i] : rmin;
    w->rc_skin = 0.25 * rmin;
    for (size_t ei = 0; ei < w->n_elements; ei++) {
      v3_copy(&w->rc_eref[7 * ei], w->elements[ei].state[1].pos);
      memcpy(&w->rc_eref[7 * ei + 3], w->elements[ei].state[1].rot, 4 * sizeof(double));
    }
    w->rc_nseg = w->n_seg;
    w->rc_ne = w->n_elements;
    w->rc_ntubes = w->n_tubes;
    w->rc_generation++;
  } else if (!w->rc_on) {
    w->rc_generation++; /* tests: every tube takes its masks afresh */
  }
  return TUBEDEM_OK;
}

static tubedem_status compute_forces(tubedem_world *w, double moved, int kick, int drift)
{
  if (!tl_reserve(w))
    return TUBEDEM_E_NOMEM;
  const int nt = w->nthreads;
  /* element normals (planes) and bounding radii, once per step */
  if (!grow(&w->alloc, (void **)&w->elem_cache, &w->cap_elem_cache, TD_EC * w->n_elements + TD_EC,
            sizeof(double)))
    return TUBEDEM_E_NOMEM;
  for (size_t ei = 0; ei < w->n_elements; ei++) {
    const td_element *el = &w->elements[ei];
    double *ec = &w->elem_cache[TD_EC * ei];
    _Static_assert(TD_EC == 16 && TD_ER_AXIS == 0 && TD_ER_SPHERE == 3 && TD_ER_POS == 10 &&
                       TD_ER_HALF_LENGTH == 13 && TD_ER_RADIUS == 14 && TD_ER_KIND == 15,
                   "elem_cache: every field written below");
    td_axis_of(el->state[1].rot, ec);
    if (el->def.kind == TUBEDEM_ELEMENT_CYLINDER) {
      ec[3] = el->def.half_length + el->def.radius;
      /* as tubedem_body_segment_ends() computes them */
      for (int k = 0; k < 3; k++) {
        ec[4 + k] = el->state[1].pos[k] - el->def.half_length * ec[k];
        ec[7 + k] = el->state[1].pos[k] + el->def.half_length * ec[k];
      }
    } else {
      ec[3] = el->def.kind == TUBEDEM_ELEMENT_BOX ? v3_norm(el->def.half_extents) : 0.0;
      for (int k = 4; k < 10; k++)
        ec[k] = 0.0;
    }
    v3_copy(&ec[TD_ER_POS], el->state[1].pos);
    ec[TD_ER_HALF_LENGTH] = el->def.half_length;
    ec[TD_ER_RADIUS] = el->def.radius;
    ec[TD_ER_KIND] = !(el->generation & 1u)                     ? TD_ER_DEAD
                     : el->def.kind == TUBEDEM_ELEMENT_PLANE    ? TD_ER_PLANE
                     : el->def.kind == TUBEDEM_ELEMENT_CYLINDER ? TD_ER_CYLINDER
                                                                : TD_ER_SPHERE_ONLY;
  }
  TD_TRY(reach_cache_prepare(w));
  int tube_contacts = w->def.tube_contact != NULL && w->n_seg >= 2;
  w->fuse_drift = drift;
  w->tube_contacts_now = tube_contacts;
  /* with the drift in this pass, decided in it (rebuild_due) */
  w->rebuild_now = !drift && tube_contacts && pairs_stale(w, moved);
  if (!tube_contacts)
    w->n_pairs = 0;
  /* reset here, not only in the workers: OpenMP may start fewer threads
   * than asked (nesting, thread limits), and an entry no thread touched
   * must then count nothing */
  for (int t = 0; t < nt; t++) {
    w->tl[t].n_pc = 0;
    w->tl[t].n_hits = 0;
    w->tl[t].status = TUBEDEM_OK;
  }
  run_parallel(w, forces_part);
  w->rebuild_now = rebuild_due(w);
  w->fuse_drift = 0;
  for (int t = 0; t < nt; t++)
    if (w->tl[t].status != TUBEDEM_OK)
      return w->tl[t].status;
  if (w->rebuild_now) {
    /* the ends are current now: build, then evaluate the pairs */
    TD_TRY(rebuild_pairs(w));
    run_parallel(w, pairs_part);
    for (int t = 0; t < nt; t++)
      if (w->tl[t].status != TUBEDEM_OK)
        return w->tl[t].status;
  }

  /* One thread from here: the shared sums in the documented order. */
  size_t total = 0;
  for (int t = 0; t < nt; t++)
    total += w->tl[t].n_hits + w->tl[t].n_pc;
  if (!grow(&w->alloc, (void **)&w->contacts[1], &w->cap_contacts[1], total, sizeof *w->contacts[1]))
    return TUBEDEM_E_NOMEM;
  w->n_contacts[1] = 0;
  td_contact *rec = w->contacts[1];
  /* element by element, each in segment order (the threads' shares are in
   * segment order) */
  for (size_t ei = 0; ei < w->n_elements; ei++) {
    td_element *el = &w->elements[ei];
    v3_set(el->force[1], 0, 0, 0);
    v3_set(el->torque[1], 0, 0, 0);
    for (int t = 0; t < nt; t++) {
      const td_tl *tl = &w->tl[t];
      for (size_t h = 0; h < tl->n_hits; h++) {
        const td_hit *x = &tl->hits[h];
        if (x->elem != ei)
          continue;
        v3_add(el->force[1], el->force[1], x->fe);
        /* torque about the element's position */
        v3_add(el->torque[1], el->torque[1], x->fe + 3);
        rec[w->n_contacts[1]++] = x->c;
      }
    }
  }
  /* tube-tube contacts: each thread copies its records (in pair order) and
   * scatters onto the segments it owns, then kicks them if asked */
  size_t off = w->n_contacts[1];
  for (int t = 0; t < nt; t++) {
    w->tl[t].pc_off = off;
    off += w->tl[t].n_pc;
  }
  w->n_contacts[1] = off;
  w->finish_kick = kick;
  for (int t = 0; t < nt; t++)
    w->tl[t].ahead_moved = 0.0;
  run_parallel(w, finish_part);
  if (kick && w->ahead_make) {
    double m = 0.0;
    for (int t = 0; t < nt; t++)
      if (!(w->tl[t].ahead_moved <= m))
        m = w->tl[t].ahead_moved;
    w->ahead_moved = m;
  }
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Critical time step                                                       */
/* ------------------------------------------------------------------------ */

static double central_limit(double omega2, double z)
{
  if (!(omega2 > 0))
    return INFINITY;
  return 2.0 / sqrt(omega2) * (sqrt(1.0 + z * z) - z);
}

/* The stiffest contact a segment k may see: every element's model and the
 * tube-tube model, judged at an overlap of 1% of the tube's radius. */
static tubedem_status contact_bound(const tubedem_world *w, size_t k, double *kc, double *cc)
{
  *kc = 0;
  *cc = 0;
  double r = w->radius[k];
  tubedem_contact_input in;
  memset(&in, 0, sizeof in);
  in.normal[2] = 1.0;
  in.overlap = 0.01 * r;
  in.radius_b = r;
  in.k_dent_b = w->kdent[k];
  in.c_dent_b = w->cdent[k];
  in.mass_b = w->mass[k].mass;
  for (size_t e = 0; e <= w->n_elements; e++) {
    const tubedem_contact_model *m;
    if (e < w->n_elements) {
      const td_element *el = &w->elements[e];
      if (!(el->generation & 1u))
        continue;
      m = el->def.contact;
      in.radius_a = el->def.kind == TUBEDEM_ELEMENT_CYLINDER ? el->def.radius : INFINITY;
      in.k_dent_a = INFINITY;
      in.mass_a = INFINITY;
    } else {
      m = w->def.tube_contact;
      if (!m)
        continue;
      in.radius_a = r;
      in.k_dent_a = w->kdent[k];
      in.mass_a = w->mass[k].mass;
    }
    double k1, c1;
    tubedem_status s = tubedem_contact_stiffness_bound(m, &in, &k1, &c1);
    if (s != TUBEDEM_OK)
      return s;
    if (k1 > *kc)
      *kc = k1;
    if (c1 > *cc)
      *cc = c1;
  }
  return TUBEDEM_OK;
}

/*
 * Gershgorin bound of omega^2 (eigenvalues of M^-1/2 K M^-1/2) row by row
 * for a segment between two joints: the translational spring k_t couples
 * both segments' translations and, through the arm S/2, their rotations;
 * the law's k_rot and the twist spring couple rotations. Two contacts per
 * segment at once (a support and a plunger, a neighbour on each side) are
 * added, with the arm S/2 of a contact at a segment's end.
 */
static tubedem_status compute_critical_dt(const tubedem_world *w, double *out)
{
  double best = INFINITY;
  for (size_t ti = 0; ti < w->n_tubes; ti++) {
    const td_tube *t = &w->tubes[ti];
    if (!(t->generation & 1u))
      continue;
    const tubedem_tube_info *inf = &t->info;
    double m = inf->segment_mass, I1 = inf->inertia_transverse, I3 = inf->inertia_axial;
    double S = inf->segment_length, arm = 0.5 * S;
    double kt = inf->joint.k_trans, ct = inf->joint.c_trans;
    double ktw = inf->joint.k_twist, ctw = inf->joint.c_twist;
    double krot = 0, crot = 0;
    if (t->njoint > 0) {
      tubedem_status s = tubedem_joint_law_stiffness_bound(inf->law, &inf->joint, &krot, &crot);
      if (s != TUBEDEM_OK)
        return s;
    }
    double kc, cc;
    TD_TRY(contact_bound(w, t->seg0, &kc, &cc));
    double smi = sqrt(m * I1);
    double nj = t->njoint > 0 ? 2.0 : 0.0; /* joints per segment, at most two */
    /* Row sums of M^-1/2 K M^-1/2 (and of the same with dampers: a pure
     * damper needs dt < 2 / (its row sum), which the limit below tends to) */
    double w_tr = (2.0 * nj * kt) / m + (2.0 * nj * kt * arm) / smi + 2.0 * (kc / m + kc * arm / smi);
    double c_tr = (2.0 * nj * ct) / m + (2.0 * nj * ct * arm) / smi + 2.0 * (cc / m + cc * arm / smi);
    double w_rot = (2.0 * nj * (krot + kt * arm * arm)) / I1 + (2.0 * nj * kt * arm) / smi +
                   2.0 * (kc * arm * arm / I1 + kc * arm / smi);
    double c_rot = (2.0 * nj * (crot + ct * arm * arm)) / I1 + (2.0 * nj * ct * arm) / smi +
                   2.0 * (cc * arm * arm / I1 + cc * arm / smi);
    double w_tw = 2.0 * nj * ktw / I3, c_tw = 2.0 * nj * ctw / I3;
    double z_tr = w_tr > 0 ? 0.5 * c_tr / sqrt(w_tr) : 0;
    double z_rot = w_rot > 0 ? 0.5 * c_rot / sqrt(w_rot) : 0;
    double z_tw = w_tw > 0 ? 0.5 * c_tw / sqrt(w_tw) : 0;
    double d;
    d = central_limit(w_tr, z_tr);
    if (d < best) best = d;
    d = central_limit(w_rot, z_rot);
    if (d < best) best = d;
    d = central_limit(w_tw, z_tw);
    if (d < best) best = d;
  }
  *out = best;
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_critical_dt(const tubedem_world *w, double *dt)
{
  if (!w || !dt)
    return TUBEDEM_E_INVALID;
  tubedem_world *mw = (tubedem_world *)w; /* cache only */
  if (isnan(mw->crit_dt)) {
    double d = INFINITY;
    mw->crit_status = compute_critical_dt(w, &d);
    mw->crit_dt = mw->crit_status == TUBEDEM_OK ? d : INFINITY;
  }
  if (mw->crit_status != TUBEDEM_OK)
    return mw->crit_status;
  *dt = mw->crit_dt;
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Stepping                                                                 */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_world_set_callbacks(tubedem_world *w, const tubedem_step_callbacks *cb)
{
  LOCKED_CHECK(w);
  if (!cb) {
    w->have_cb = 0;
    memset(&w->cb, 0, sizeof w->cb);
    return TUBEDEM_OK;
  }
  if (cb->struct_size < sizeof *cb)
    return world_error(w, TUBEDEM_E_INVALID,
                       "callbacks struct_size = %zu: expected >= %zu", cb->struct_size, sizeof *cb);
  w->cb = *cb;
  w->have_cb = 1;
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_set_dt(tubedem_world *w, double dt)
{
  LOCKED_CHECK(w);
  if (!isfinite(dt) || dt <= 0)
    return world_error(w, TUBEDEM_E_INVALID, "dt = %g s: expected a finite value > 0", dt);
  w->def.dt = dt;
  return TUBEDEM_OK;
}

double tubedem_world_dt(const tubedem_world *w) { return w ? w->def.dt : NAN; }
double tubedem_world_time(const tubedem_world *w) { return w ? w->time : NAN; }
uint64_t tubedem_world_step_count(const tubedem_world *w) { return w ? w->steps : 0; }

static tubedem_status stability_check(tubedem_world *w)
{
  if (w->def.stability == TUBEDEM_STABILITY_IGNORE)
    return TUBEDEM_OK;
  double crit;
  tubedem_status s = tubedem_world_critical_dt(w, &crit);
  if (s != TUBEDEM_OK) {
    if (w->def.stability == TUBEDEM_STABILITY_WARN)
      return TUBEDEM_OK;
    return world_error(w, TUBEDEM_E_UNSTABLE,
                       "step: cannot bound the stable time step (%s: a joint or contact law offers "
                       "no stiffness bound); set stability to TUBEDEM_STABILITY_WARN or _IGNORE to "
                       "step anyway",
                       tubedem_status_string(s));
  }
  double limit = w->def.stability_margin * crit;
  if (w->def.dt <= limit)
    return TUBEDEM_OK;
  if (w->def.stability == TUBEDEM_STABILITY_WARN) {
    if (w->def.dt != w->warned_dt && w->def.log) {
      char msg[256];
      snprintf(msg, sizeof msg, "dt = %g s exceeds %g x the critical time step %g s", w->def.dt,
               w->def.stability_margin, crit);
      w->def.log(TUBEDEM_LOG_WARNING, msg, w->def.log_user_data);
    }
    w->warned_dt = w->def.dt;
    return TUBEDEM_OK;
  }
  return world_error(w, TUBEDEM_E_UNSTABLE,
                     "step: dt = %g s exceeds the stable limit %g s (margin %g x critical %g s); "
                     "lower dt, raise inertia_scale, or set stability to WARN",
                     w->def.dt, limit, w->def.stability_margin, crit);
}

static void swap_ptr(void **a, void **b)
{
  void *t = *a;
  *a = *b;
  *b = t;
}

/* Make the trial buffers the committed ones. */
static void commit(tubedem_world *w)
{
  swap_ptr((void **)&w->seg[0], (void **)&w->seg[1]);
  swap_ptr((void **)&w->force[0], (void **)&w->force[1]);
  swap_ptr((void **)&w->jout[0], (void **)&w->jout[1]);
  swap_ptr((void **)&w->jstate[0], (void **)&w->jstate[1]);
  swap_ptr((void **)&w->contacts[0], (void **)&w->contacts[1]);
  size_t c = w->cap_contacts[0];
  w->cap_contacts[0] = w->cap_contacts[1];
  w->cap_contacts[1] = c;
  w->n_contacts[0] = w->n_contacts[1];
  for (size_t e = 0; e < w->n_elements; e++) {
    td_element *el = &w->elements[e];
    el->state[0] = el->state[1];
    v3_copy(el->force[0], el->force[1]);
    v3_copy(el->torque[0], el->torque[1]);
  }
}

static tubedem_status force_error(tubedem_world *w, tubedem_status s)
{
  if (s == TUBEDEM_E_NOMEM)
    return world_error(w, s, "step: out of memory (contacts or broad phase); the world is unchanged");
  if (s == TUBEDEM_E_NUMERIC)
    return world_error(w, s,
                       "step %llu: a joint or contact force is not finite; the world is unchanged "
                       "(is dt stable?)",
                       (unsigned long long)w->steps);
  return world_error(w, s, "step: force evaluation failed: %s", tubedem_status_string(s));
}

/* Forces of the committed state (after tubes, elements or poses changed), so
 * that the first half kick of the next step uses them. */
static tubedem_status refresh_forces(tubedem_world *w)
{
  w->ahead_valid = 0;
  memcpy(w->seg[1], w->seg[0], w->n_seg * sizeof *w->seg[1]);
  for (size_t e = 0; e < w->n_elements; e++)
    w->elements[e].state[1] = w->elements[e].state[0];
  tubedem_status s = compute_forces(w, INFINITY, 0, 0);
  if (s != TUBEDEM_OK)
    return force_error(w, s);
  for (size_t i = 0; i < w->n_seg; i++)
    if (!td_body_finite(&w->seg[1][i], &w->force[1][i]))
      return force_error(w, TUBEDEM_E_NUMERIC);
  commit(w);
  w->dirty = 0;
  return TUBEDEM_OK;
}

/* One step on the trial buffers; commit by swapping on success. */
static tubedem_status step_once(tubedem_world *w)
{
  const double dt = w->def.dt;
  if (!tl_reserve(w))
    return force_error(w, TUBEDEM_E_NOMEM);
  const int nt = w->nthreads;
  for (int t = 0; t < nt; t++) {
    w->tl[t].moved = 0;
    w->tl[t].bad = SIZE_MAX;
  }
  if (!(w->minv_h == 0.5 * dt)) {
    for (size_t i = 0; i < w->n_seg; i++)
      td_body_prepare(&w->mass[i], 0.5 * dt, &w->minv[i]);
    w->minv_h = 0.5 * dt;
  }
  static const tubedem_body_mass kinematic = {INFINITY, INFINITY, INFINITY};
  for (size_t e = 0; e < w->n_elements; e++) {
    td_element *el = &w->elements[e];
    el->state[1] = el->state[0];
    if (el->generation & 1u)
      tubedem_body_drift(&el->state[1], &kinematic, dt);
  }
  /* The first half kick and drift: done ahead by the last step when nothing
   * changed since (the same kernel on the same committed state, forces, dt
   * and masses, so the same bits), else fused into the force pass's first
   * pass. The second half kick is fused into its last, and drifts the next
   * step ahead. A failed step leaves no drift ahead. */
  /* (the step number and dirty flag are belt and braces: load_state and
   * refresh_forces, the only ways to change either between steps, already
   * clear ahead_valid) */
  const int ahead = w->ahead_valid && w->ahead_steps == w->steps && w->ahead_dt == dt && !w->dirty;
  w->ahead_valid = 0;
  if (ahead) {
    swap_ptr((void **)&w->seg[1], (void **)&w->seg_ahead);
    w->n_ahead++;
  }
  w->ahead_make = w->ahead_on;
  tubedem_status s = compute_forces(w, ahead ? w->ahead_moved : INFINITY, 1, !ahead);
  w->ahead_make = 0;
  if (s != TUBEDEM_OK)
    return force_error(w, s);
  size_t bad = SIZE_MAX;
  for (int t = 0; t < nt; t++)
    if (w->tl[t].bad < bad)
      bad = w->tl[t].bad;
  if (bad != SIZE_MAX)
    return world_error(w, TUBEDEM_E_NUMERIC,
                       "step %llu: segment %zu left finite values; the world is unchanged (is dt "
                       "stable?)",
                       (unsigned long long)w->steps, bad);
  commit(w);
  w->steps++;
  if (w->ahead_on) {
    w->ahead_valid = 1;
    w->ahead_steps = w->steps;
    w->ahead_dt = dt;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_step(tubedem_world *w, uint64_t n_steps)
{
  LOCKED_CHECK(w);
  TD_TRY(stability_check(w));
  if (w->dirty)
    TD_TRY(refresh_forces(w));
  /* keep the time exact across dt changes */
  double t0 = w->time;
  uint64_t s0 = w->steps;
  for (uint64_t k = 0; k < n_steps; k++) {
    if (w->have_cb && w->cb.pre) {
      w->locked = 1;
      int stop = w->cb.pre(w, w->time, w->cb.user_data);
      w->locked = 0;
      if (stop)
        return world_error(w, TUBEDEM_E_CALLBACK, "step: the pre-step callback asked to stop at t = %g s",
                           w->time);
    }
    tubedem_status s = step_once(w);
    if (s != TUBEDEM_OK)
      return s;
    w->time = t0 + (double)(w->steps - s0) * w->def.dt;
    if (w->have_cb && w->cb.post) {
      w->locked = 1;
      int stop = w->cb.post(w, w->time, w->cb.user_data);
      w->locked = 0;
      if (stop)
        return world_error(w, TUBEDEM_E_CALLBACK,
                           "step: the post-step callback asked to stop at t = %g s", w->time);
    }
  }
  return TUBEDEM_OK;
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

size_t tubedem_world_contact_count(const tubedem_world *w) { return w ? w->n_contacts[0] : 0; }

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
  LOCKED_CHECK(w);
  if (threads < 0 || threads > TUBEDEM_MAX_THREADS)
    return world_error(w, TUBEDEM_E_INVALID, "threads = %d: expected 0 to %d", threads,
                       TUBEDEM_MAX_THREADS);
  w->def.threads = threads;
  w->nthreads = resolve_threads(threads);
  return TUBEDEM_OK;
}

int tubedem_world_threads(const tubedem_world *w) { return w ? w->nthreads : 0; }

void tubedem_i_world_set_drift_ahead(tubedem_world *w, int on)
{
  w->ahead_on = on != 0;
  w->ahead_valid = 0;
}

void tubedem_i_world_set_reach_cache(tubedem_world *w, int on)
{
  w->rc_on = on != 0;
  w->rc_generation++;
}

uint64_t tubedem_i_world_steps_ahead(const tubedem_world *w) { return w->n_ahead; }

double tubedem_world_top(const tubedem_world *w)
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

double tubedem_world_max_speed(const tubedem_world *w)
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
  st->pairs = w->pairs_valid ? w->n_pairs : 0;
  st->contacts = w->n_contacts[0];
  st->pair_builds = w->n_builds;
  st->skin = w->skin;
  size_t bytes = sizeof *w;
  bytes += w->cap_tubes * sizeof *w->tubes + w->cap_elements * sizeof *w->elements;
  td_arr segs[16];
  const int nsa = segment_arrays((tubedem_world *)w, segs);
  for (int k = 0; k < nsa; k++)
    bytes += w->cap_seg * segs[k].elem;
  bytes += w->cap_joint * 2 * sizeof(tubedem_joint_output);
  bytes += 2 * w->cap_state;
  bytes += (w->cap_contacts[0] + w->cap_contacts[1]) * sizeof(td_contact);
  bytes += w->cap_pslot * sizeof(td_pslot) + (w->cap_spstart + w->cap_sp) * sizeof(uint32_t);
  bytes += w->cap_pairs * sizeof(td_pair) + (w->cap_buckets + 1) * sizeof(uint32_t) +
           w->cap_items * sizeof(td_item);
  bytes += w->cap_elem_cache * sizeof(double);
  bytes += (w->cap_rc_mask + w->cap_rc_gen) * sizeof(uint64_t) + (w->cap_rc_ref + w->cap_rc_eref) * sizeof(double);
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

/* ------------------------------------------------------------------------ */
/* State save and restore (the payload of checkpoint.h's files)             */
/* ------------------------------------------------------------------------ */

/* Layout version of the state blob; bumped when what it holds changes. */
#define TD_STATE_LAYOUT 1u
static const char td_state_magic[8] = {'T', 'D', 'W', 'S', 'T', 'A', 'T', 'E'};

typedef struct td_writer {
  unsigned char *p; /* NULL: only count */
  size_t n;
} td_writer;

static void put(td_writer *wr, const void *src, size_t n)
{
  if (wr->p && n)
    memcpy(wr->p + wr->n, src, n);
  wr->n += n;
}
static void put_u32(td_writer *wr, uint32_t v) { put(wr, &v, sizeof v); }
static void put_u64(td_writer *wr, uint64_t v) { put(wr, &v, sizeof v); }
static void put_f64(td_writer *wr, double v) { put(wr, &v, sizeof v); }

/* FNV-1a over the arrays that the defs determine (masses, radii, dent
 * springs, the tubes' joint defs and laws' kb, cb, the elements' kinds and
 * shapes): a state is only restored into a world built the same way. */
static uint64_t structure_fingerprint(const tubedem_world *w)
{
  uint64_t h = 0xcbf29ce484222325ull;
#define TD_FP(ptr, len)                                               \
  do {                                                                \
    const unsigned char *q_ = (const unsigned char *)(ptr);           \
    for (size_t k_ = 0; k_ < (len); k_++)                             \
      h = (h ^ q_[k_]) * 0x100000001b3ull;                            \
  } while (0)
  TD_FP(w->mass, w->n_seg * sizeof *w->mass);
  TD_FP(w->radius, w->n_seg * sizeof(double));
  TD_FP(w->kdent, w->n_seg * sizeof(double));
  TD_FP(w->cdent, w->n_seg * sizeof(double));
  TD_FP(w->gmass, w->n_seg * sizeof(double));
  TD_FP(w->seg_tube, w->n_seg * sizeof(uint32_t));
  for (size_t i = 0; i < w->n_tubes; i++) {
    const td_tube *t = &w->tubes[i];
    if (!(t->generation & 1u))
      continue;
    const tubedem_joint_def *j = &t->info.joint;
    double v[8] = {j->outer_radius, j->wall, j->segment_length, j->k_trans,
                   j->c_trans,      j->k_twist, t->info.kb, t->info.cb};
    TD_FP(v, sizeof v);
    int32_t ns = j->n_springs;
    TD_FP(&ns, sizeof ns);
  }
  for (size_t e = 0; e < w->n_elements; e++) {
    const td_element *el = &w->elements[e];
    if (!(el->generation & 1u))
      continue;
    double v[5] = {el->def.radius, el->def.half_length, el->def.half_extents[0],
                   el->def.half_extents[1], el->def.half_extents[2]};
    int32_t kind = el->def.kind;
    TD_FP(&kind, sizeof kind);
    TD_FP(v, sizeof v);
  }
#undef TD_FP
  return h;
}

static void write_state(const tubedem_world *w, td_writer *wr)
{
  put(wr, td_state_magic, sizeof td_state_magic);
  put_u32(wr, TD_STATE_LAYOUT);
  /* record sizes: a blob from a build with other struct layouts is refused */
  put_u32(wr, (uint32_t)sizeof(tubedem_body_state));
  put_u32(wr, (uint32_t)sizeof(tubedem_body_force));
  put_u32(wr, (uint32_t)sizeof(tubedem_joint_output));
  put_u32(wr, (uint32_t)sizeof(td_contact));
  put_u32(wr, 0u); /* reserved */
  put_u64(wr, w->n_tubes);
  put_u64(wr, w->n_elements);
  put_u64(wr, w->n_seg);
  put_u64(wr, w->n_joint);
  put_u64(wr, w->state_bytes);
  for (size_t i = 0; i < w->n_tubes; i++) {
    put_u32(wr, w->tubes[i].generation);
    put_u64(wr, w->tubes[i].nseg);
    put_u64(wr, w->tubes[i].state_size);
  }
  for (size_t e = 0; e < w->n_elements; e++) {
    put_u32(wr, w->elements[e].generation);
    put_u32(wr, (uint32_t)w->elements[e].def.kind);
  }
  put_u64(wr, structure_fingerprint(w));
  put_f64(wr, w->time);
  put_u64(wr, w->steps);
  put_f64(wr, w->def.dt);
  put_u32(wr, (uint32_t)w->dirty);
  put_f64(wr, w->warned_dt);
  put(wr, w->seg[0], w->n_seg * sizeof *w->seg[0]);
  put(wr, w->force[0], w->n_seg * sizeof *w->force[0]);
  put(wr, w->jout[0], w->n_joint * sizeof *w->jout[0]);
  put(wr, w->jstate[0], w->state_bytes);
  for (size_t e = 0; e < w->n_elements; e++) {
    const td_element *el = &w->elements[e];
    put(wr, &el->state[0], sizeof el->state[0]);
    put(wr, el->force[0], sizeof el->force[0]);
    put(wr, el->torque[0], sizeof el->torque[0]);
  }
  put_u64(wr, w->n_contacts[0]);
  put(wr, w->contacts[0], w->n_contacts[0] * sizeof *w->contacts[0]);
}

tubedem_status tubedem_world_state_size(const tubedem_world *w, size_t *size)
{
  if (!w || !size)
    return TUBEDEM_E_INVALID;
  td_writer wr = {NULL, 0};
  write_state(w, &wr);
  *size = wr.n;
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_save_state(const tubedem_world *w, void *buf, size_t size,
                                        size_t *written)
{
  if (!w || !buf)
    return TUBEDEM_E_INVALID;
  size_t need;
  tubedem_world_state_size(w, &need);
  if (size < need)
    return TUBEDEM_E_INVALID;
  td_writer wr = {buf, 0};
  write_state(w, &wr);
  if (written)
    *written = wr.n;
  return TUBEDEM_OK;
}

typedef struct td_reader {
  const unsigned char *p;
  size_t n, at;
} td_reader;

static int get(td_reader *rd, void *dst, size_t n)
{
  if (n > rd->n - rd->at)
    return 0;
  if (n)
    memcpy(dst, rd->p + rd->at, n);
  rd->at += n;
  return 1;
}

/* Skip n bytes, checking they are there; *at receives where they start. */
static int skip(td_reader *rd, size_t n, size_t *at)
{
  if (n > rd->n - rd->at)
    return 0;
  *at = rd->at;
  rd->at += n;
  return 1;
}

static tubedem_status state_error(tubedem_world *w, tubedem_error *err, const char *fmt, ...)
    TUBEDEM_PRINTF(3, 4);
static tubedem_status state_error(tubedem_world *w, tubedem_error *err, const char *fmt, ...)
{
  char msg[TUBEDEM_ERROR_MESSAGE_SIZE];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  tubedem_error_set(err, TUBEDEM_E_PARSE, "%s", msg);
  return world_error(w, TUBEDEM_E_PARSE, "%s", msg);
}

tubedem_status tubedem_world_load_state(tubedem_world *w, const void *buf, size_t size,
                                        tubedem_error *err)
{
  if (!w) {
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "tubedem_world_load_state: world is NULL");
  }
  if (w->locked) {
    tubedem_error_set(err, TUBEDEM_E_LOCKED, "tubedem_world_load_state: the world is stepping");
    return world_error(w, TUBEDEM_E_LOCKED, "tubedem_world_load_state: the world is stepping");
  }
  if (!buf) {
    tubedem_error_set(err, TUBEDEM_E_INVALID, "tubedem_world_load_state: buffer is NULL");
    return world_error(w, TUBEDEM_E_INVALID, "tubedem_world_load_state: buffer is NULL");
  }
  /* Everything is checked before anything is written. */
  td_reader rd = {buf, size, 0};
  char magic[8];
  uint32_t layout = 0, sizes[5];
  uint64_t counts[5];
  if (!get(&rd, magic, sizeof magic) || memcmp(magic, td_state_magic, sizeof magic) != 0)
    return state_error(w, err, "world state: not a tubedem world state (bad magic)");
  if (!get(&rd, &layout, sizeof layout) || layout != TD_STATE_LAYOUT)
    return state_error(w, err, "world state: layout version %u, this library reads %u", layout,
                       TD_STATE_LAYOUT);
  if (!get(&rd, sizes, sizeof sizes))
    return state_error(w, err, "world state: truncated header");
  const uint32_t want[4] = {(uint32_t)sizeof(tubedem_body_state), (uint32_t)sizeof(tubedem_body_force),
                            (uint32_t)sizeof(tubedem_joint_output), (uint32_t)sizeof(td_contact)};
  for (int i = 0; i < 4; i++)
    if (sizes[i] != want[i])
      return state_error(w, err,
                         "world state: record size %u where this build has %u (written by an "
                         "incompatible build)",
                         sizes[i], want[i]);
  if (!get(&rd, counts, sizeof counts))
    return state_error(w, err, "world state: truncated header");
  const uint64_t have[5] = {w->n_tubes, w->n_elements, w->n_seg, w->n_joint, w->state_bytes};
  static const char *const what[5] = {"tube slots", "element slots", "segments", "joints",
                                      "joint-state bytes"};
  for (int i = 0; i < 5; i++)
    if (counts[i] != have[i])
      return state_error(w, err,
                         "world state: %llu %s, this world has %llu (restore into a world built "
                         "with the same defs)",
                         (unsigned long long)counts[i], what[i], (unsigned long long)have[i]);
  for (size_t i = 0; i < w->n_tubes; i++) {
    uint32_t gen;
    uint64_t ns, ss;
    if (!get(&rd, &gen, sizeof gen) || !get(&rd, &ns, sizeof ns) || !get(&rd, &ss, sizeof ss))
      return state_error(w, err, "world state: truncated tube table");
    const td_tube *t = &w->tubes[i];
    if (gen != t->generation || ((gen & 1u) && (ns != t->nseg || ss != t->state_size)))
      return state_error(w, err,
                         "world state: tube slot %zu differs (generation %u, %llu segments, state "
                         "%llu B; this world: %u, %zu, %zu)",
                         i, gen, (unsigned long long)ns, (unsigned long long)ss, t->generation,
                         t->nseg, t->state_size);
  }
  for (size_t e = 0; e < w->n_elements; e++) {
    uint32_t gen, kind;
    if (!get(&rd, &gen, sizeof gen) || !get(&rd, &kind, sizeof kind))
      return state_error(w, err, "world state: truncated element table");
    const td_element *el = &w->elements[e];
    if (gen != el->generation || kind != (uint32_t)el->def.kind)
      return state_error(w, err,
                         "world state: element slot %zu differs (generation %u kind %u; this "
                         "world: %u, %d)",
                         e, gen, kind, el->generation, el->def.kind);
  }
  uint64_t fp;
  if (!get(&rd, &fp, sizeof fp))
    return state_error(w, err, "world state: truncated header");
  if (fp != structure_fingerprint(w))
    return state_error(w, err,
                       "world state: the tubes' or elements' properties differ from this world's "
                       "(masses, radii, springs or shapes): restore into a world built with the "
                       "same defs");
  double time, dt, warned;
  uint64_t steps;
  uint32_t dirty;
  if (!get(&rd, &time, sizeof time) || !get(&rd, &steps, sizeof steps) || !get(&rd, &dt, sizeof dt) ||
      !get(&rd, &dirty, sizeof dirty) || !get(&rd, &warned, sizeof warned))
    return state_error(w, err, "world state: truncated header");
  if (!isfinite(time) || !(isfinite(dt) && dt > 0) || dirty > 1)
    return state_error(w, err, "world state: time %g s, dt %g s, dirty %u: not a valid state", time,
                       dt, dirty);
  size_t at_seg, at_force, at_jout, at_js, at_el, at_c;
  size_t el_rec = sizeof(tubedem_body_state) + 6 * sizeof(double);
  if (!skip(&rd, w->n_seg * sizeof *w->seg[0], &at_seg) ||
      !skip(&rd, w->n_seg * sizeof *w->force[0], &at_force) ||
      !skip(&rd, w->n_joint * sizeof *w->jout[0], &at_jout) || !skip(&rd, w->state_bytes, &at_js) ||
      !skip(&rd, w->n_elements * el_rec, &at_el))
    return state_error(w, err, "world state: truncated body data");
  uint64_t nc;
  if (!get(&rd, &nc, sizeof nc) || nc > (rd.n - rd.at) / sizeof(td_contact) ||
      !skip(&rd, (size_t)nc * sizeof(td_contact), &at_c))
    return state_error(w, err, "world state: truncated contact list");
  if (rd.at != rd.n)
    return state_error(w, err, "world state: %zu bytes after the end", rd.n - rd.at);
  /* bodies must be finite with unit quaternions: a corrupt blob that passed
   * its checksum (or none) cannot poison the world */
  for (size_t i = 0; i < w->n_seg; i++) {
    tubedem_body_state s;
    tubedem_body_force f;
    memcpy(&s, rd.p + at_seg + i * sizeof s, sizeof s);
    memcpy(&f, rd.p + at_force + i * sizeof f, sizeof f);
    if (!td_body_finite(&s, &f) || fabs(q_norm(s.rot) - 1.0) > 1e-6)
      return state_error(w, err, "world state: segment %zu is not finite or not a unit rotation", i);
  }
  for (size_t c = 0; c < nc; c++) {
    td_contact x;
    memcpy(&x, rd.p + at_c + c * sizeof x, sizeof x);
    int ok = x.rec.body_b >= 0 && (uint64_t)x.rec.body_b < w->n_seg &&
             (x.rec.body_a >= 0 ? (uint64_t)x.rec.body_a < w->n_seg
                                : (uint64_t)(-1 - (int64_t)x.rec.body_a) < w->n_elements);
    if (!ok)
      return state_error(w, err, "world state: contact %zu names bodies %d, %d that do not exist",
                         (size_t)c, x.rec.body_a, x.rec.body_b);
  }
  if (!grow(&w->alloc, (void **)&w->contacts[0], &w->cap_contacts[0], (size_t)nc,
            sizeof *w->contacts[0])) {
    tubedem_error_set(err, TUBEDEM_E_NOMEM, "world state: out of memory");
    return world_error(w, TUBEDEM_E_NOMEM, "world state: out of memory");
  }
  /* commit */
  if (w->n_seg) { /* the arrays of an empty world may be NULL */
    memcpy(w->seg[0], rd.p + at_seg, w->n_seg * sizeof *w->seg[0]);
    memcpy(w->force[0], rd.p + at_force, w->n_seg * sizeof *w->force[0]);
  }
  if (w->n_joint)
    memcpy(w->jout[0], rd.p + at_jout, w->n_joint * sizeof *w->jout[0]);
  if (w->state_bytes)
    memcpy(w->jstate[0], rd.p + at_js, w->state_bytes);
  for (size_t e = 0; e < w->n_elements; e++) {
    td_element *el = &w->elements[e];
    const unsigned char *q = rd.p + at_el + e * el_rec;
    memcpy(&el->state[0], q, sizeof el->state[0]);
    memcpy(el->force[0], q + sizeof el->state[0], sizeof el->force[0]);
    memcpy(el->torque[0], q + sizeof el->state[0] + sizeof el->force[0], sizeof el->torque[0]);
  }
  if (nc)
    memcpy(w->contacts[0], rd.p + at_c, (size_t)nc * sizeof *w->contacts[0]);
  w->n_contacts[0] = (size_t)nc;
  w->time = time;
  w->steps = steps;
  w->def.dt = dt;
  w->dirty = (int)dirty;
  w->ahead_valid = 0;
  w->warned_dt = warned;
  w->pairs_valid = 0;
  w->rc_generation++;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}
