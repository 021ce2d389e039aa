/*
 * Contacts of tube segments with machine elements, once per force
 * evaluation: the element cache (what the reach test and the geometry read
 * of each element), which elements each segment can reach (kernels/reach.h,
 * batched, 64 elements a mask), the masks kept per tube between steps
 * (world_private.h's td_reach_cache), the geometry of each pair that can
 * touch (cylinders batched as capsule pairs), the contact law for each run
 * of contacts with one model, and each contact's forces and record.
 */
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "kernels/body.h"
#include "simd/simd.h"
#include "world/parallel.h"
#include "world/world_private.h"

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

/* (world_private.h) Which elements each of tube tb's segments can reach,
 * up to 64 at a time for all of its segments in one batched call (simd.h's
 * element_reach; a test and a branch per segment and element mispredicted
 * often), then the contacts of the set bits, segment by segment and in
 * element order. */
tubedem_status tubedem_i_tube_element_contacts(tubedem_world *w, td_tl *tl, const td_tube *tb)
{
  const size_t ns = tb->nseg;
  const tubedem_body_state *seg = &w->seg[1][tb->seg0];
  const double sreach = 0.5 * tb->info.segment_length + w->radius[tb->seg0];
  td_echunk c;
  c.n = c.ncyl = 0;
  /* the masks kept (tubedem_i_reach_cache_prepare), valid while no segment
   * centre has moved rc.skin / 2: every segment-element pair they leave out
   * was more than rc.skin beyond reach when taken, and since then the
   * segment has moved less than half of that and the element less than
   * the other half (its references hold it within rc.skin / 4 of one
   * point), so the same contacts are found */
  const size_t ti = (size_t)(tb - w->tubes);
  double *ref = &w->rc.ref[3 * tb->seg0];
  int keep = w->rc.gen[ti] == w->rc.generation;
  const double lim = 0.2 * w->rc.skin * w->rc.skin; /* 0.25, less room for rounding */
  for (size_t i = 0; i < ns && keep; i++) {
    double d[3];
    v3_sub(d, seg[i].pos, &ref[3 * i]);
    keep = v3_dot(d, d) < lim; /* NaN: taken afresh */
  }
  if (!keep) {
    for (size_t base = 0; base < w->n_elements; base += 64) {
      size_t m = w->n_elements - base < 64 ? w->n_elements - base : 64;
      tubedem_i_simd()->element_reach(&w->elem_cache[TD_EC * base], m, seg, ns, sreach + w->rc.skin,
                                      &w->rc.mask[(base / 64) * w->n_seg + tb->seg0]);
    }
    for (size_t i = 0; i < ns; i++)
      v3_copy(&ref[3 * i], seg[i].pos);
    w->rc.gen[ti] = w->rc.generation;
  }
  for (size_t base = 0; base < w->n_elements; base += 64) {
    const uint64_t *mask = &w->rc.mask[(base / 64) * w->n_seg + tb->seg0];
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
    if (!td_tl_grow(w, (void **)&tl->ein, &tl->cap_ein, n + 1, sizeof *tl->ein) ||
        !td_tl_grow(w, (void **)&tl->eout, &tl->cap_eout, n + 1, sizeof *tl->eout) ||
        !td_tl_grow(w, (void **)&tl->epend, &tl->cap_epend, 2 * (n + 1), sizeof *tl->epend))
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
  if (!td_tl_grow(w, (void **)&tl->hits, &tl->cap_hits, tl->n_hits + n, sizeof *tl->hits))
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
    h->c.rec.a.kind = TUBEDEM_BODY_ELEMENT;
    h->c.rec.a.index = ei;
    h->c.rec.b.kind = TUBEDEM_BODY_SEGMENT;
    h->c.rec.b.index = k;
    v3_copy(h->c.rec.point, in->point);
    v3_copy(h->c.rec.normal, in->normal);
    v3_copy(h->c.rec.force, out->force);
    h->c.rec.overlap = in->overlap;
    h->c.energy = out->energy;
  }
  return TUBEDEM_OK;
}

/* (world_private.h) Element normals (planes), bounding radii, a
 * cylinder's axis ends and the reach test's fields, once per evaluation. */
tubedem_status tubedem_i_element_cache_fill(tubedem_world *w)
{
  if (!tubedem_i_grow(&w->alloc, (void **)&w->elem_cache, &w->cap_elem_cache, TD_EC * w->n_elements + TD_EC,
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
  return TUBEDEM_OK;
}

/*
 * (world_private.h) The element reach masks' references, once per force
 * evaluation (one thread, after the element cache). Any element moved by
 * rc.skin / 4 or more since its reference, or turned by any amount, or a
 * change in the numbers of segments, tubes or elements, starts a new
 * generation: every tube takes its masks afresh
 * (tubedem_i_tube_element_contacts). The skin is a quarter of the smallest
 * segment radius: a tube then keeps its masks while its segments and the
 * elements together have moved less than that (in a bending test a few
 * hundred thousand steps).
 */
tubedem_status tubedem_i_reach_cache_prepare(tubedem_world *w)
{
  if (w->n_elements == 0)
    return TUBEDEM_OK;
  int fresh = w->rc.nseg != w->n_seg || w->rc.ne != w->n_elements || w->rc.ntubes != w->n_tubes;
  if (fresh) {
    const size_t nblk = (w->n_elements + 63) / 64;
    if (!tubedem_i_grow_zeroed(&w->alloc, (void **)&w->rc.mask, &w->rc.cap_mask, nblk * w->n_seg, sizeof(uint64_t)) ||
        !tubedem_i_grow_zeroed(&w->alloc, (void **)&w->rc.ref, &w->rc.cap_ref, 3 * w->n_seg, sizeof(double)) ||
        !tubedem_i_grow_zeroed(&w->alloc, (void **)&w->rc.gen, &w->rc.cap_gen, w->n_tubes, sizeof(uint64_t)) ||
        !tubedem_i_grow_zeroed(&w->alloc, (void **)&w->rc.eref, &w->rc.cap_eref, 7 * w->n_elements, sizeof(double))) {
      w->rc.nseg = w->rc.ne = w->rc.ntubes = 0; /* tried again next time */
      return TUBEDEM_E_NOMEM;
    }
  } else {
    /* a quarter of the skin: two evaluations of one generation then see
     * an element less than half the skin apart, and a tube's segments move
     * less than the other half (tubedem_i_tube_element_contacts) */
    const double lim = 0.05 * w->rc.skin * w->rc.skin; /* 0.0625 less room for rounding */
    for (size_t ei = 0; ei < w->n_elements && !fresh; ei++) {
      const tubedem_body_state *es = &w->elements[ei].state[1];
      const double *r = &w->rc.eref[7 * ei];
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
    w->rc.skin = 0.25 * rmin;
    for (size_t ei = 0; ei < w->n_elements; ei++) {
      v3_copy(&w->rc.eref[7 * ei], w->elements[ei].state[1].pos);
      memcpy(&w->rc.eref[7 * ei + 3], w->elements[ei].state[1].rot, 4 * sizeof(double));
    }
    w->rc.nseg = w->n_seg;
    w->rc.ne = w->n_elements;
    w->rc.ntubes = w->n_tubes;
    w->rc.generation++;
  } else if (!w->rc.on) {
    w->rc.generation++; /* tests: every tube takes its masks afresh */
  }
  return TUBEDEM_OK;
}

