/*
 * Capsule-capsule contact geometry (tubedem_geometry_capsule_capsule,
 * contact/geometry.c, whose header comment states the conventions), inline:
 * the public function, the scalar variant of simd/ and the capsule batch's
 * fallback (simd/capsule_lanes.inl) run this one definition.
 */
#ifndef TUBEDEM_KERNELS_CAPSULE_H
#define TUBEDEM_KERNELS_CAPSULE_H

#include "core/mathx.h"
#include "tubedem/contact_model.h"

static inline double td_clamp01(double x)
{
  /* written so that NaN passes through */
  if (x < 0.0)
    return 0.0;
  if (x > 1.0)
    return 1.0;
  return x;
}

/* A unit vector perpendicular to axis (any, but always the same one for the
 * same axis): crossed with the coordinate axis it is least aligned with. */
static inline void td_any_perpendicular(double *n, const double *axis)
{
  double ax = fabs(axis[0]), ay = fabs(axis[1]), az = fabs(axis[2]);
  double e[3] = {0, 0, 0};
  if (ax <= ay && ax <= az)
    e[0] = 1;
  else if (ay <= az)
    e[1] = 1;
  else
    e[2] = 1;
  v3_cross(n, axis, e);
  double l = v3_norm(n);
  if (l > 0.0) {
    v3_scale(n, n, 1.0 / l);
  } else {
    v3_set(n, 0, 0, 1);
  }
}

/*
 * Parameters s, t of the closest points of segments a0 + s da and
 * b0 + t db, s, t in [0, 1]. The squared distance is a convex quadratic in
 * (s, t); its minimum over the square is found by solving for s on the
 * infinite lines, clamping, taking the t closest to that point, and if t had
 * to be clamped, the s closest to the clamped end. For (near-)parallel
 * segments every s over the overlap of the two projections is a minimiser,
 * and the middle of that overlap is taken.
 */
static inline void td_closest_segment_params(const double *a0, const double *da, const double *b0,
                                   const double *db, double *s_out, double *t_out)
{
  double r[3];
  v3_sub(r, a0, b0);
  double a = v3_dot(da, da), e = v3_dot(db, db);
  double b = v3_dot(da, db), c = v3_dot(da, r), f = v3_dot(db, r);
  /* A segment shorter than 1e-14 of the scene is a point: its direction is
   * rounding noise. */
  double tiny = 1e-28 * (a + e + v3_dot(r, r));
  /* The three reciprocals do not depend on one another, so their divisions
   * run side by side instead of one after another along s -> t -> s; the
   * unused ones (a point segment, parallel axes) are never read. */
  const double denom = a * e - b * b; /* |da x db|^2 */
  const double ia = 1.0 / a, ie = 1.0 / e, id = 1.0 / denom;
  double s, t;
  if (a <= tiny && e <= tiny) {
    s = t = 0.0;
  } else if (a <= tiny) {
    s = 0.0;
    t = td_clamp01(f * ie);
  } else if (e <= tiny) {
    t = 0.0;
    s = td_clamp01(-c * ia);
  } else {
    /* sin^2 of the angle below 1e-12: the line solution's s is then
     * dominated by rounding, while the distance barely depends on s. */
    if (denom <= 1e-12 * a * e) {
      double sb0 = -c * ia, sb1 = (b - c) * ia; /* projections of b0, b1 on A */
      double lo = td_fmax(0.0, td_fmin(sb0, sb1)), hi = td_fmin(1.0, td_fmax(sb0, sb1));
      s = (lo <= hi) ? 0.5 * (lo + hi) : td_clamp01(sb0);
    } else {
      s = td_clamp01((b * f - c * e) * id);
    }
    t = (b * s + f) * ie;
    if (t < 0.0) {
      t = 0.0;
      s = td_clamp01(-c * ia);
    } else if (t > 1.0) {
      t = 1.0;
      s = td_clamp01((b - c) * ia);
    }
  }
  *s_out = s;
  *t_out = t;
}

static inline int td_capsule_capsule(const double *a0, const double *a1, double ra, const double *b0,
                                     const double *b1, double rb, double margin,
                                     tubedem_contact_geometry *g)
{
  double da[3], db[3], s, t;
  v3_sub(da, a1, a0);
  v3_sub(db, b1, b0);
  td_closest_segment_params(a0, da, b0, db, &s, &t);
  double p[3], q[3], diff[3], n[3];
  v3_copy(p, a0);
  v3_axpy(p, s, da);
  v3_copy(q, b0);
  v3_axpy(q, t, db);
  v3_sub(diff, q, p);
  double d2 = v3_dot(diff, diff), dist = sqrt(d2);
  /* Below rounding of the scene the direction of diff means nothing (the
   * axes meet or coincide): any normal perpendicular to the axis is as good
   * and the choice must not flicker with noise. The scene's scale is
   * max(|da|, |db|, ra + rb); compared squared, so no square roots. */
  double rs = ra + rb;
  double scale2 = td_fmax(td_fmax(v3_dot(da, da), v3_dot(db, db)), rs * rs);
  if (d2 > 1e-28 * scale2) {
    /* 1/dist = dist / d2: the division runs beside the sqrt (1/d2 is
     * finite unless d2 is subnormal, and then 1/dist is taken) */
    v3_scale(n, diff, d2 > 1e-300 ? dist * (1.0 / d2) : 1.0 / dist);
  } else if (v3_dot(da, da) > 0.0) {
    td_any_perpendicular(n, da);
  } else if (v3_dot(db, db) > 0.0) {
    td_any_perpendicular(n, db);
  } else {
    v3_set(n, 0, 0, 1);
  }
  /* Midway between A's surface point p + ra n and B's q - rb n. */
  for (int i = 0; i < 3; i++)
    g->point[i] = 0.5 * (p[i] + q[i]) + 0.5 * (ra - rb) * n[i];
  v3_copy(g->normal, n);
  g->overlap = ra + rb - dist;
  g->s = s;
  g->t = t;
  return g->overlap > -margin;
}

#endif
