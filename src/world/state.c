/*
 * The world's dynamic state as a self-describing blob (world.h,
 * tubedem_world_save_state / _load_state; checkpoint.h puts it in a file):
 * its layout, the fingerprint of what the defs determine, and a load that
 * checks everything before it changes anything.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/fnv1a.h"
#include "core/mathx.h"
#include "kernels/body.h"
#include "world/world_private.h"

/* Layout version of the state blob; bumped when what it holds changes. */
#define TD_STATE_LAYOUT 1u
static const char td_state_magic[8] = {'T', 'D', 'W', 'S', 'T', 'A', 'T', 'E'};

/* A contact in the blob, as layout 1 has it: body a as a signed segment
 * index, or -1 - the element's slot; body b's segment index; point,
 * normal, force, overlap and energy. Written field by field, not as the
 * record in memory (which names a body by kind and index), so that blobs
 * and checkpoint files keep their bytes across the change of the record. */
enum { TD_STATE_CONTACT_BYTES = 2 * sizeof(int32_t) + 11 * sizeof(double) };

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
  uint64_t h = TD_FNV1A64_BASIS;
#define TD_FP(ptr, len) (h = td_fnv1a64(h, (ptr), (len)))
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
  put_u32(wr, (uint32_t)TD_STATE_CONTACT_BYTES);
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
  for (size_t i = 0; i < w->n_contacts[0]; i++) {
    const td_contact *c = &w->contacts[0][i];
    const int32_t a = c->rec.a.kind == TUBEDEM_BODY_ELEMENT ? -1 - (int32_t)c->rec.a.index
                                                            : (int32_t)c->rec.a.index;
    put(wr, &a, sizeof a);
    put_u32(wr, c->rec.b.index);
    put(wr, c->rec.point, sizeof c->rec.point);
    put(wr, c->rec.normal, sizeof c->rec.normal);
    put(wr, c->rec.force, sizeof c->rec.force);
    put_f64(wr, c->rec.overlap);
    put_f64(wr, c->energy);
  }
}

/* Contact i of a blob's list (checked to be there) as the world keeps it. */
/* 1 when the n doubles at p (unaligned) are all finite. */
static int doubles_finite(const unsigned char *p, size_t n)
{
  for (size_t i = 0; i < n; i++) {
    double v;
    memcpy(&v, p + i * sizeof v, sizeof v);
    if (!isfinite(v))
      return 0;
  }
  return 1;
}

static td_contact read_contact(const unsigned char *list, size_t i)
{
  const unsigned char *q = list + i * TD_STATE_CONTACT_BYTES;
  int32_t a, b;
  td_contact c;
  memcpy(&a, q, sizeof a);
  memcpy(&b, q + 4, sizeof b);
  c.rec.a.kind = a < 0 ? TUBEDEM_BODY_ELEMENT : TUBEDEM_BODY_SEGMENT;
  c.rec.a.index = a < 0 ? (uint32_t)(-1 - (int64_t)a) : (uint32_t)a;
  c.rec.b.kind = TUBEDEM_BODY_SEGMENT;
  c.rec.b.index = (uint32_t)b;
  q += 8;
  memcpy(c.rec.point, q, sizeof c.rec.point);
  memcpy(c.rec.normal, q + 24, sizeof c.rec.normal);
  memcpy(c.rec.force, q + 48, sizeof c.rec.force);
  memcpy(&c.rec.overlap, q + 72, sizeof c.rec.overlap);
  memcpy(&c.energy, q + 80, sizeof c.energy);
  return c;
}

tubedem_status tubedem_world_get_state_size(const tubedem_world *w, size_t *size)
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
  tubedem_world_get_state_size(w, &need);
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
  return tubedem_i_world_error(w, TUBEDEM_E_PARSE, "%s", msg);
}

tubedem_status tubedem_world_load_state(tubedem_world *w, const void *buf, size_t size,
                                        tubedem_error *err)
{
  if (!w) {
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "tubedem_world_load_state: world is NULL");
  }
  if (w->locked) {
    tubedem_error_set(err, TUBEDEM_E_LOCKED, "tubedem_world_load_state: the world is stepping");
    return tubedem_i_world_error(w, TUBEDEM_E_LOCKED, "tubedem_world_load_state: the world is stepping");
  }
  if (!buf) {
    tubedem_error_set(err, TUBEDEM_E_INVALID, "tubedem_world_load_state: buffer is NULL");
    return tubedem_i_world_error(w, TUBEDEM_E_INVALID, "tubedem_world_load_state: buffer is NULL");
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
                            (uint32_t)sizeof(tubedem_joint_output), (uint32_t)TD_STATE_CONTACT_BYTES};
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
  if (!get(&rd, &nc, sizeof nc) || nc > (rd.n - rd.at) / TD_STATE_CONTACT_BYTES ||
      !skip(&rd, (size_t)nc * TD_STATE_CONTACT_BYTES, &at_c))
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
    if (!td_body_sane(&s, &f) || fabs(q_norm(s.rot) - 1.0) > 1e-6)
      return state_error(w, err,
                         "world state: segment %zu is not finite, beyond world.h's limits of "
                         "speed, spin or position, or not a unit rotation",
                         i);
  }
  /* and so must every other number the world would compute with: joint
   * outputs (forces carried into the next kick), machine elements, contacts */
  if (!doubles_finite(rd.p + at_jout, w->n_joint * (sizeof(tubedem_joint_output) / sizeof(double))))
    return state_error(w, err, "world state: a joint output is not finite");
  for (size_t e = 0; e < w->n_elements; e++)
    if (!doubles_finite(rd.p + at_el + e * el_rec, el_rec / sizeof(double)))
      return state_error(w, err, "world state: machine element %zu is not finite", e);
  for (size_t c = 0; c < nc; c++)
    if (!doubles_finite(rd.p + at_c + c * TD_STATE_CONTACT_BYTES + 2 * sizeof(int32_t), 11))
      return state_error(w, err, "world state: contact %zu is not finite", c);
  for (size_t c = 0; c < nc; c++) {
    int32_t a, b;
    memcpy(&a, rd.p + at_c + c * TD_STATE_CONTACT_BYTES, sizeof a);
    memcpy(&b, rd.p + at_c + c * TD_STATE_CONTACT_BYTES + 4, sizeof b);
    int ok = b >= 0 && (uint64_t)b < w->n_seg &&
             (a >= 0 ? (uint64_t)a < w->n_seg : (uint64_t)(-1 - (int64_t)a) < w->n_elements);
    if (!ok)
      return state_error(w, err, "world state: contact %zu names bodies %d, %d that do not exist",
                         (size_t)c, a, b);
  }
  if (!tubedem_i_grow(&w->alloc, (void **)&w->contacts[0], &w->cap_contacts[0], (size_t)nc,
            sizeof *w->contacts[0])) {
    tubedem_error_set(err, TUBEDEM_E_NOMEM, "world state: out of memory");
    return tubedem_i_world_error(w, TUBEDEM_E_NOMEM, "world state: out of memory");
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
  for (size_t c = 0; c < nc; c++)
    w->contacts[0][c] = read_contact(rd.p + at_c, c);
  w->n_contacts[0] = (size_t)nc;
  w->time = time;
  w->steps = steps;
  w->def.dt = dt;
  w->dirty = (int)dirty;
  w->ahead.valid = 0;
  w->warned_dt = warned;
  w->bp.valid = 0;
  w->rc.generation++;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}
