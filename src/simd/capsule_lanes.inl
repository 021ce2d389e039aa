/*
 * Lane template (batches.inl): td_capsule_capsule (kernels/capsule.h),
 * margin 0, for TD_W segment pairs at once. Rendered: two segments of non-zero length, not parallel
 * (sin^2 of their angle above 1e-12), whose closest points are apart by more
 * than rounding. Anything else (point segments, parallel axes, touching
 * axes, NaN) goes back to the scalar function. tests/test_batch.c compares
 * bit for bit.
 */
#include <stdint.h>

#include "kernels/capsule.h"
#include "tubedem/contact_model.h"

static inline td_vd vclamp01(td_vd x) { return vsel(x < 0.0, vsplat(0.0), vsel(x > 1.0, vsplat(1.0), x)); }
static inline td_vd vmax(td_vd x, td_vd y) { return vsel(x > y, x, y); } /* fmax without NaN */

#define TD_CG(field, i) (offsetof(tubedem_contact_geometry, field) / sizeof(double) + (i))
enum { TD_CGS = sizeof(tubedem_contact_geometry) / sizeof(double) };

/* TD_W pairs: lane l's ends from ea[l] and eb[l], its geometry to g[l].
 * Returns the lanes the scalar function must redo, as bits. */
static unsigned capsule_lanes(const double *const *ea, const double *const *eb, const double *pra,
                              const double *prb, tubedem_contact_geometry *g)
{
  const td_vd ra = vld(pra, 1), rb = vld(prb, 1);
  double *pg = (double *)g;
  td_vd a0[3], da[3], b0[3], db[3], r[3];
  for (int i = 0; i < 3; i++) {
    a0[i] = vldp(ea, (size_t)i);
    da[i] = vldp(ea, (size_t)i + 3) - a0[i];
    b0[i] = vldp(eb, (size_t)i);
    db[i] = vldp(eb, (size_t)i + 3) - b0[i];
    r[i] = a0[i] - b0[i];
  }
  /* closest_segment_params, the non-parallel branch */
  const td_vd a = da[0] * da[0] + da[1] * da[1] + da[2] * da[2];
  const td_vd e = db[0] * db[0] + db[1] * db[1] + db[2] * db[2];
  const td_vd b = da[0] * db[0] + da[1] * db[1] + da[2] * db[2];
  const td_vd c = da[0] * r[0] + da[1] * r[1] + da[2] * r[2];
  const td_vd f = db[0] * r[0] + db[1] * r[1] + db[2] * r[2];
  const td_vd tiny = 1e-28 * (a + e + (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]));
  const td_vd denom = a * e - b * b;
  const td_vd ia = 1.0 / a, ie = 1.0 / e, id = 1.0 / denom;
  td_vm ok = (a > tiny) & (e > tiny) & (denom > 1e-12 * a * e);
  td_vd s = vclamp01((b * f - c * e) * id);
  td_vd t = (b * s + f) * ie;
  const td_vm lo = t < 0.0, hi = t > 1.0;
  s = vsel(lo, vclamp01(-c * ia), vsel(hi, vclamp01((b - c) * ia), s));
  t = vsel(lo, vsplat(0.0), vsel(hi, vsplat(1.0), t));

  td_vd p[3], q[3], diff[3];
  for (int i = 0; i < 3; i++) {
    p[i] = a0[i] + s * da[i];
    q[i] = b0[i] + t * db[i];
    diff[i] = q[i] - p[i];
  }
  const td_vd d2 = diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2];
  const td_vd dist = vsqrt(d2);
  const td_vd rs = ra + rb;
  ok &= d2 > 1e-28 * vmax(vmax(a, e), rs * rs);
  const td_vd k = vsel(d2 > 1e-300, dist * (1.0 / d2), 1.0 / dist);
  const td_vd hr = 0.5 * (ra - rb);
  /* by rows, as section_finish_any stores */
  _Static_assert(TD_CGS == 9, "contact geometry: 9 doubles");
  td_vd row[TD_CGS];
  for (int i = 0; i < 3; i++) {
    const td_vd n = diff[i] * k;
    row[TD_CG(point, i)] = 0.5 * (p[i] + q[i]) + hr * n;
    row[TD_CG(normal, i)] = n;
  }
  row[TD_CG(overlap, 0)] = ra + rb - dist;
  row[TD_CG(s, 0)] = s;
  row[TD_CG(t, 0)] = t;
  vst_row(pg, TD_CGS, row, TD_CGS);
  return vmask_clear(ok);
}

/* The pairs ab[0..] of one batch (TD_ROW's rows): their ends gathered, the
 * lanes, and the lanes handed back done by the scalar function, once per
 * row (a tail's repeats are the same pair). */
static void capsule_pairs_one(const double *ends, const double *rad, const uint32_t *ab,
                              tubedem_contact_geometry *g)
{
  const double *ea[TD_W], *eb[TD_W];
  double ra[TD_W], rb[TD_W];
#define TD_PAIR(l)                                                                                 \
  {                                                                                                \
    uint32_t a = ab[2 * TD_ROW(l)], b = ab[2 * TD_ROW(l) + 1];                                     \
    ea[l] = &ends[6 * (size_t)a];                                                                  \
    eb[l] = &ends[6 * (size_t)b];                                                                  \
    ra[l] = rad[a];                                                                                \
    rb[l] = rad[b];                                                                                \
  }
  TD_EACH(TD_PAIR)
#undef TD_PAIR
  unsigned redo = capsule_lanes(ea, eb, ra, rb, g) & td_first_lanes();
  for (int l = 0; redo; l++, redo >>= 1)
    if (redo & 1u)
      td_capsule_capsule(ea[l], ea[l] + 3, ra[l], eb[l], eb[l] + 3, rb[l], 0.0, &g[TD_ROW(l)]);
}

/* Batches as kick_drift_batch's. */
static void capsule_pairs_batch(const double *ends, const double *rad, const uint32_t *ab, size_t n,
                                tubedem_contact_geometry *g)
{
  if (n < TD_W) {
    TD_TAIL_OR_NARROWER(n)->capsule_pairs(ends, rad, ab, n, g);
    return;
  }
  for (size_t i = 0;; i += TD_W) {
    if (i + TD_W > n)
      i = n - TD_W;
    capsule_pairs_one(ends, rad, &ab[2 * i], &g[i]);
    if (i + TD_W == n)
      break;
  }
  vleave();
}
