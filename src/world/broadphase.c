/*
 * The broad phase of tube-tube contacts: a Verlet list of the segment
 * pairs within a skin (world_private.h's td_broadphase), rebuilt when some
 * segment has moved by 0.45 skin, from a uniform grid of cells as wide as
 * the largest bounding sphere plus the skin, hashed into buckets (counting
 * sort). Each segment looks at the 27 cells around its own and keeps the
 * j > i whose capsules come within the skin, sorted by j: O(N) for a pile
 * of bounded density, and the pairs come out sorted by (a, b) without a
 * global sort. The list only decides which pairs are tested, so neither it
 * nor when it was built changes any force. The pairs' contacts are
 * evaluated in forces.c.
 */
#include <string.h>

#include "core/mathx.h"
#include "kernels/body.h"
#include "simd/simd.h"
#include "world/parallel.h"
#include "world/world_private.h"

static uint32_t cell_hash(int32_t x, int32_t y, int32_t z, uint32_t mask)
{
  uint32_t h = (uint32_t)x * 73856093u ^ (uint32_t)y * 19349663u ^ (uint32_t)z * 83492791u;
  return h & mask;
}

static double bounding_radius(const tubedem_world *w, size_t i)
{
  return 0.5 * w->tubes[w->seg_tube[i]].info.segment_length + w->radius[i];
}

/* Bucket of a cell: its index in the dense grid, or its hash. */
static uint32_t cell_bucket(const tubedem_world *w, int32_t x, int32_t y, int32_t z)
{
  if (w->bp.dense_n[0] == 0)
    return cell_hash(x, y, z, (uint32_t)(w->bp.n_buckets - 1));
  return (uint32_t)(x - w->bp.dense_lo[0]) +
         w->bp.dense_n[0] * ((uint32_t)(y - w->bp.dense_lo[1]) + w->bp.dense_n[1] * (uint32_t)(z - w->bp.dense_lo[2]));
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
  if (!td_tl_grow(w, (void **)&tl->cand, &tl->cap_cand, *nc + 1, sizeof *tl->cand))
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
  const uint32_t *start = w->bp.bucket_start;
  const td_item *items = w->bp.bucket_items;
  const int dense = w->bp.dense_n[0] != 0;
  const double reach_pad = w->def.contact_margin + w->bp.skin;
  const td_simd_ops *simd = tubedem_i_simd();
  size_t lo, hi;
  td_share(w->n_seg, t, nt, &lo, &hi);
  for (size_t i = lo; i < hi && tl->status == TUBEDEM_OK; i++) {
    const int32_t *ci = &w->bp.cell[3 * i];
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
      if (!td_tl_grow(w, (void **)&tl->pairs, &tl->cap_pairs, tl->n_pairs + 1, sizeof *tl->pairs)) {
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
tubedem_status tubedem_i_broadphase_rebuild(tubedem_world *w)
{
  size_t n = w->n_seg;
  const tubedem_body_state *seg = w->seg[1];
  w->bp.n_pairs = 0;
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
  w->bp.skin = w->def.contact_skin > 0 ? w->def.contact_skin : 0.5 * rmin;
  double h = 2.0 * rmax + w->def.contact_margin + w->bp.skin;
  double inv = 1.0 / h;
  int32_t clo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, chi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
  for (size_t i = 0; i < n; i++)
    for (int k = 0; k < 3; k++) {
      double c = floor(seg[i].pos[k] * inv);
      if (c > 1e9) c = 1e9;
      if (!(c >= -1e9)) c = -1e9; /* NaN too: the step fails later, cleanly */
      int32_t ic = (int32_t)c;
      w->bp.cell[3 * i + k] = ic;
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
      w->bp.dense_lo[k] = clo[k] - 1;
      w->bp.dense_n[k] = (uint32_t)(chi[k] - clo[k] + 3);
    }
    nb = (size_t)cells;
  } else {
    w->bp.dense_n[0] = w->bp.dense_n[1] = w->bp.dense_n[2] = 0;
    nb = 1;
    while (nb < 2 * n)
      nb *= 2;
  }
  /* +2: a dense row scan reads start[b + 3] for the last x cell */
  if (nb + 2 > w->bp.cap_buckets) {
    uint32_t *p = tubedem_i_alloc(&w->alloc, (nb + 3) * sizeof *p);
    if (!p)
      return TUBEDEM_E_NOMEM;
    tubedem_i_free(&w->alloc, w->bp.bucket_start, (w->bp.cap_buckets + 1) * sizeof(uint32_t));
    w->bp.bucket_start = p;
    w->bp.cap_buckets = nb + 2;
  }
  if (!tubedem_i_grow(&w->alloc, (void **)&w->bp.bucket_items, &w->bp.cap_items, n, sizeof *w->bp.bucket_items))
    return TUBEDEM_E_NOMEM;
  w->bp.n_buckets = nb;
  uint32_t *start = w->bp.bucket_start;
  td_item *items = w->bp.bucket_items;
  memset(start, 0, (nb + 3) * sizeof *start);
  for (size_t i = 0; i < n; i++)
    start[cell_bucket(w, w->bp.cell[3 * i], w->bp.cell[3 * i + 1], w->bp.cell[3 * i + 2]) + 1]++;
  for (size_t b = 0; b < nb + 2; b++)
    start[b + 1] += start[b];
  for (size_t i = 0; i < n; i++) {
    uint32_t b = cell_bucket(w, w->bp.cell[3 * i], w->bp.cell[3 * i + 1], w->bp.cell[3 * i + 2]);
    td_item *it = &items[start[b]++];
    v3_copy(it->pos, seg[i].pos);
    it->reach = bounding_radius(w, i);
    it->cell[0] = w->bp.cell[3 * i];
    it->cell[1] = w->bp.cell[3 * i + 1];
    it->cell[2] = w->bp.cell[3 * i + 2];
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
  td_run_parallel(w, build_pairs_part);
  size_t total = 0;
  for (int t = 0; t < nt; t++) {
    if (w->tl[t].status != TUBEDEM_OK)
      return w->tl[t].status;
    total += w->tl[t].n_pairs;
  }
  if (!tubedem_i_grow(&w->alloc, (void **)&w->bp.pairs, &w->bp.cap_pairs, total, sizeof *w->bp.pairs))
    return TUBEDEM_E_NOMEM;
  for (int t = 0; t < nt; t++) {
    if (w->tl[t].n_pairs)
      memcpy(&w->bp.pairs[w->bp.n_pairs], w->tl[t].pairs, w->tl[t].n_pairs * sizeof *w->bp.pairs);
    w->bp.n_pairs += w->tl[t].n_pairs;
  }
  /* each segment's pairs, in pair order (a counting sort by segment) */
  if (!tubedem_i_grow(&w->alloc, (void **)&w->bp.pslot, &w->bp.cap_pslot, w->bp.n_pairs, sizeof *w->bp.pslot) ||
      !tubedem_i_grow(&w->alloc, (void **)&w->bp.seg_pairs_start, &w->bp.cap_spstart, n + 1, sizeof(uint32_t)) ||
      !tubedem_i_grow(&w->alloc, (void **)&w->bp.seg_pairs, &w->bp.cap_sp, 2 * w->bp.n_pairs, sizeof(uint32_t)))
    return TUBEDEM_E_NOMEM;
  uint32_t *sps = w->bp.seg_pairs_start;
  memset(sps, 0, (n + 1) * sizeof *sps);
  for (size_t p = 0; p < w->bp.n_pairs; p++) {
    sps[w->bp.pairs[p].a + 1]++;
    sps[w->bp.pairs[p].b + 1]++;
  }
  for (size_t i = 0; i < n; i++)
    sps[i + 1] += sps[i];
  for (size_t p = 0; p < w->bp.n_pairs; p++) {
    w->bp.seg_pairs[sps[w->bp.pairs[p].a]++] = (uint32_t)p;
    w->bp.seg_pairs[sps[w->bp.pairs[p].b]++] = (uint32_t)p;
  }
  for (size_t i = n; i > 0; i--)
    sps[i] = sps[i - 1];
  sps[0] = 0;
  /* where every segment was, to tell when the list may miss a contact */
  for (size_t i = 0; i < n; i++) {
    v3_copy(&w->bp.ref[6 * i], seg[i].pos);
    td_axis_of(seg[i].rot, &w->bp.ref[6 * i + 3]);
  }
  w->bp.valid = 1;
  w->bp.n_builds++;
  return TUBEDEM_OK;
}
