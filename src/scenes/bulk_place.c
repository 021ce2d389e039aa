/*
 * The bulk scene's tubes (bulk.h): drawn from the def's seed by a generator
 * of our own (SplitMix64), placed in layers of slots so that no two
 * capsules meet whatever the draws, and added to the world in Morton order
 * of their centres.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/check.h"
#include "scenes/bulk_private.h"
#include "tubedem/host.h"

/* The generator: SplitMix64 (Steele, Lea and Flood 2014), whose output is a
 * fixed function of the seed on every platform. */

typedef struct rng {
  uint64_t s;
} rng;

static uint64_t rng_next(rng *r)
{
  uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* Uniform in [0, 1) with 53 random bits. */
static double rng_unit(rng *r) { return (double)(rng_next(r) >> 11) * 0x1.0p-53; }

static double rng_range(rng *r, double lo, double hi) { return lo + (hi - lo) * rng_unit(r); }

/* Unbiased enough for shuffling: n is far below 2^32. */
static size_t rng_below(rng *r, size_t n) { return (size_t)(rng_unit(r) * (double)n); }

/* A tube drawn by tubedem_i_bulk_place, before it goes into the world. */
typedef struct td_placed {
  tubedem_tube_def def;
  uint64_t key; /* Morton code of the centre's (x, y) cell */
  double z;
  size_t index; /* draw order: the last tie-break, so the sort is total */
} td_placed;

/* Interleave the bits of x and y (x in the even bits). */
static uint64_t morton2(uint32_t x, uint32_t y)
{
  uint64_t k = 0;
  for (int i = 0; i < 32; i++)
    k |= (uint64_t)((x >> i) & 1u) << (2 * i) | (uint64_t)((y >> i) & 1u) << (2 * i + 1);
  return k;
}

static int placed_cmp(const void *pa, const void *pb)
{
  const td_placed *a = pa, *b = pb;
  if (a->key != b->key)
    return a->key < b->key ? -1 : 1;
  if (a->z != b->z)
    return a->z < b->z ? -1 : 1;
  return a->index < b->index ? -1 : (a->index > b->index);
}

/* Place the tubes: layers of slots, each slot a rectangle that holds one
 * tube's footprint whatever its draw, so that no two capsules can meet. */
tubedem_status tubedem_i_bulk_place(tubedem_bulk *b, tubedem_error *err)
{
  const tubedem_bulk_def *d = &b->def;
  const double side = b->box_side;
  const double pitch = d->diameter_max + BULK_GAP;         /* row and layer pitch */
  const double slot_len = d->length_max + d->diameter_max + BULK_GAP;
  const double room = side - 2.0 * BULK_GAP;
  /* counts from doubles, checked before the casts: a box of a million
   * slots a row is far past any pile (and past the Morton key's 32 bits of
   * cells below) */
  const double rows_d = floor(room / pitch), slots_d = floor(room / slot_len);
  const double cells_d = side / (0.25 * (d->length_min + d->length_max));
  if (!(rows_d <= 1e6 && slots_d <= 1e6 && cells_d < 4294967295.0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "box_side = %g m: %g rows of %g slots, %g curve cells across: expected "
                             "at most 1e6 rows and slots and 2^32 cells (a box of tube sizes)",
                             side, rows_d, slots_d, cells_d);
  size_t n_rows = rows_d >= 1 ? (size_t)rows_d : 0, n_slots = slots_d >= 1 ? (size_t)slots_d : 0;
  if (n_rows < 1 || n_slots < 1)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "box_side = %g m: too small for one tube slot of %g x %g m", side,
                             slot_len, pitch);
  size_t per_layer = n_rows * n_slots;
  size_t *order = tubedem_i_alloc(&b->alloc, per_layer * sizeof *order);
  td_placed *all = tubedem_i_alloc(&b->alloc, (size_t)d->n_tubes * sizeof *all);
  if (!order || !all) {
    tubedem_i_free(&b->alloc, order, per_layer * sizeof *order);
    tubedem_i_free(&b->alloc, all, (size_t)d->n_tubes * sizeof *all);
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "bulk: out of memory");
  }
  /* curve cells of half a tube length */
  const double cell = 0.25 * (d->length_min + d->length_max);
  /* slots centred in the box */
  const double x0 = 0.5 * (side - (double)n_slots * slot_len);
  const double y0 = 0.5 * (side - (double)n_rows * pitch);
  rng r = {d->seed};
  tubedem_status s = TUBEDEM_OK;
  double top = 0;
  size_t placed = 0;
  int layer = 0;
  while (placed < (size_t)d->n_tubes && s == TUBEDEM_OK) {
    for (size_t i = 0; i < per_layer; i++)
      order[i] = i;
    /* a shuffled slot order, so that a partial last layer is spread out */
    for (size_t i = per_layer; i > 1; i--) {
      size_t j = rng_below(&r, i);
      size_t t = order[i - 1];
      order[i - 1] = order[j];
      order[j] = t;
    }
    const double z = BULK_GAP + 0.5 * d->diameter_max + layer * pitch;
    for (size_t k = 0; k < per_layer && placed < (size_t)d->n_tubes; k++, placed++) {
      size_t row = order[k] / n_slots, slot = order[k] % n_slots;
      double L = rng_range(&r, d->length_min, d->length_max);
      double D = rng_range(&r, d->diameter_min, d->diameter_max);
      double rad = 0.5 * D;
      /* yaw that keeps the footprint (L/2 |sin|+ r across) inside the row */
      double across = 0.5 * (pitch - BULK_GAP);
      double smax = (across - rad) / (0.5 * L);
      if (smax > 1.0)
        smax = 1.0;
      double yaw = rng_range(&r, -1.0, 1.0) * asin(smax > 0 ? smax : 0.0);
      double half_along = 0.5 * L * fabs(cos(yaw)) + rad;
      double half_across = 0.5 * L * fabs(sin(yaw)) + rad;
      double free_along = 0.5 * (slot_len - BULK_GAP) - half_along;
      double free_across = across - half_across;
      if (free_along < 0)
        free_along = 0;
      if (free_across < 0)
        free_across = 0;
      double u = x0 + ((double)slot + 0.5) * slot_len + rng_range(&r, -free_along, free_along);
      double v = y0 + ((double)row + 0.5) * pitch + rng_range(&r, -free_across, free_across);
      double ax = cos(yaw), ay = sin(yaw);
      tubedem_tube_def td;
      tubedem_tube_def_init(&td, sizeof td);
      td.outer_diameter = D;
      td.wall = d->wall_fraction * D;
      td.length = L;
      td.n_segments = d->n_segments;
      td.n_springs = d->n_springs;
      td.youngs_modulus = d->youngs_modulus;
      td.poisson = d->poisson;
      td.density = d->density;
      td.inertia_scale = d->inertia_scale;
      td.law = b->law;
      td.flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
      td.damping_ratio = d->damping_ratio;
      double c[3];
      if (layer % 2 == 0) {
        td.axis[0] = ax, td.axis[1] = ay;
        c[0] = u, c[1] = v;
      } else {
        td.axis[0] = ay, td.axis[1] = ax;
        c[0] = v, c[1] = u;
      }
      td.axis[2] = 0;
      c[2] = z;
      for (int i = 0; i < 3; i++)
        td.origin[i] = c[i] - 0.5 * L * td.axis[i];
      td_placed *pl = &all[placed];
      pl->def = td;
      pl->key = morton2((uint32_t)floor(c[0] / cell), (uint32_t)floor(c[1] / cell));
      pl->z = z;
      pl->index = placed;
      if (z + rad > top)
        top = z + rad;
    }
    layer++;
  }
  tubedem_i_free(&b->alloc, order, per_layer * sizeof *order);
  /* Into the world in space-filling-curve order of the tubes' centres
   * (then by height), not in the order drawn: tubes that will touch get
   * nearby segment indices, so a step's contacts read nearby memory. At
   * N = 10^4 the drawn order (slots shuffled within a layer) spreads a
   * contact's two segments over tens of MB. The scene is the same either
   * way; only the numbering changes. */
  qsort(all, placed, sizeof *all, placed_cmp);
  for (size_t k = 0; k < placed && s == TUBEDEM_OK; k++) {
    s = tubedem_world_add_tube(b->world, &all[k].def, NULL);
    if (s != TUBEDEM_OK) {
      s = td_bulk_world_fail(b->world, s, err, "adding a tube");
      break;
    }
    tubedem_tube_info ti;
    tubedem_tube_derive(&all[k].def, &ti, NULL);
    b->total_mass += ti.gravity_mass * ti.n_segments;
  }
  tubedem_i_free(&b->alloc, all, (size_t)d->n_tubes * sizeof *all);
  b->layers = layer;
  b->initial_top = top;
  return s;
}

