/*
 * Contact geometry between a capsule (a tube segment: the points within r of
 * a segment) and another capsule, a plane or a solid box.
 *
 * Every function fills *g whether or not it reports a contact (the overlap
 * then tells how far apart the shapes are), and returns 1 when
 * overlap > -margin. NaN anywhere gives a NaN overlap and so a 0 return.
 *
 * Where the closest points are not unique (parallel capsules, a capsule
 * lying flat on a plane or a face) the contact is put at the middle of the
 * set of closest points, not at one of its ends: a single contact force at
 * an end of a supported length would put a torque on the segment that the
 * true, distributed contact does not.
 */
#include <float.h>

#include "core/mathx.h"
#include "kernels/capsule.h"
#include "tubedem/contact_model.h"

int tubedem_geometry_capsule_capsule(const double a0[3], const double a1[3], double ra,
                                     const double b0[3], const double b1[3], double rb,
                                     double margin, tubedem_contact_geometry *g)
{
  if (!a0 || !a1 || !b0 || !b1 || !g)
    return 0;
  return td_capsule_capsule(a0, a1, ra, b0, b1, rb, margin, g);
}

int tubedem_geometry_plane_capsule(const double origin[3], const double normal[3],
                                   const double p0[3], const double p1[3], double r,
                                   double margin, tubedem_contact_geometry *g)
{
  if (!origin || !normal || !p0 || !p1 || !g)
    return 0;
  double n[3], e0[3], e1[3], axis[3];
  double len = v3_norm(normal);
  if (!(len > 0.0))
    return 0;
  /* The header asks for a unit normal; normalising costs nothing and keeps
   * heights in metres if a caller's is slightly off. */
  v3_scale(n, normal, 1.0 / len);
  v3_sub(e0, p0, origin);
  v3_sub(e1, p1, origin);
  v3_sub(axis, p1, p0);
  double h0 = v3_dot(e0, n), h1 = v3_dot(e1, n);
  /* Heights are linear along the axis, so the deepest point is an end, or
   * the whole axis when it lies level; "level" within the rounding of the
   * two dot products. */
  double tol = 16.0 * DBL_EPSILON * (v3_norm(e0) + v3_norm(e1));
  double s, h;
  if (fabs(h0 - h1) <= tol) {
    s = 0.5;
    h = 0.5 * (h0 + h1);
  } else if (h0 < h1) {
    s = 0.0;
    h = h0;
  } else {
    s = 1.0;
    h = h1;
  }
  double c[3];
  v3_copy(c, p0);
  v3_axpy(c, s, axis);
  /* Midway between the plane point c - h n and the capsule's c - r n. */
  v3_copy(g->point, c);
  v3_axpy(g->point, -0.5 * (h + r), n);
  v3_copy(g->normal, n);
  g->overlap = r - h;
  g->s = s;
  g->t = s; /* one segment: both parameters name its point */
  return g->overlap > -margin;
}

/* Signed distance from x to the box [-h, h] (box frame): the Euclidean
 * distance outside, minus the depth below the nearest face inside. */
static double box_sdf(const double *h, const double *x)
{
  double out2 = 0.0, inside = -INFINITY;
  for (int i = 0; i < 3; i++) {
    double q = fabs(x[i]) - h[i];
    if (q > 0.0)
      out2 += q * q;
    if (q > inside)
      inside = q;
  }
  return sqrt(out2) + (inside < 0.0 ? inside : 0.0);
}

static double box_sdf_at(const double *h, const double *p, const double *d, double u)
{
  double x[3] = {p[0] + u * d[0], p[1] + u * d[1], p[2] + u * d[2]};
  return box_sdf(h, x);
}

enum { TD_BOX_MAX_CANDIDATES = 64 };

/*
 * Parameter values u in [0, 1] among which the minimiser of the box's
 * signed distance along the segment p + u d is sure to be found.
 *
 * The signed distance to a convex set is convex (a supremum of affine
 * functions: n.x minus the support function, over unit n), so along the
 * segment it is convex in u. It is also piecewise simple: where each
 * coordinate is below, within or above its slab, it is the square root of a
 * sum of squares of affine functions (outside) or the largest of the
 * affine |x_i| - h_i (inside). A convex function's minimum over [0, 1] lies
 * at an end, at a breakpoint between pieces, or at a stationary point of a
 * piece, so it is enough to take all of those: the ends, where a coordinate
 * crosses -h_i, 0 or h_i, where two of the |x_i| - h_i cross, and the
 * stationary point of every sum of squares. A candidate that falls outside
 * its own piece costs one evaluation and cannot win, since every candidate
 * is scored with the true signed distance. The method is exact up to
 * rounding; no iteration, no tolerance on u.
 */
static int box_candidates(const double *h, const double *p, const double *d, double *u)
{
  int n = 0;
  u[n++] = 0.0;
  u[n++] = 1.0;
  for (int i = 0; i < 3; i++) {
    if (d[i] == 0.0)
      continue;
    u[n++] = (h[i] - p[i]) / d[i];
    u[n++] = (-h[i] - p[i]) / d[i];
    u[n++] = -p[i] / d[i];
  }
  /* s_i x_i - h_i = s_j x_j - h_j, signs s = +-1 */
  for (int i = 0; i < 3; i++)
    for (int j = i + 1; j < 3; j++)
      for (int si = -1; si <= 1; si += 2)
        for (int sj = -1; sj <= 1; sj += 2) {
          double den = si * d[i] - sj * d[j];
          if (den != 0.0)
            u[n++] = (h[i] - h[j] - si * p[i] + sj * p[j]) / den;
        }
  /* Stationary point of sum over a set S of (s_i x_i - h_i)^2; each axis is
   * out of S, above (s = +1) or below (s = -1): 3^3 - 1 sets. */
  for (int code = 1; code < 27; code++) {
    double num = 0.0, den = 0.0;
    int c = code;
    for (int i = 0; i < 3; i++, c /= 3) {
      int digit = c % 3;
      if (digit == 0)
        continue;
      double si = digit == 1 ? 1.0 : -1.0;
      num += (si * h[i] - p[i]) * d[i];
      den += d[i] * d[i];
    }
    if (den > 0.0)
      u[n++] = num / den;
  }
  for (int k = 0; k < n; k++)
    u[k] = td_clamp01(u[k]);
  return n;
}

int tubedem_geometry_box_capsule(const double centre[3], const double rot[4],
                                 const double half[3], const double p0[3], const double p1[3],
                                 double r, double margin, tubedem_contact_geometry *g)
{
  if (!centre || !rot || !half || !p0 || !p1 || !g)
    return 0;
  double q[4] = {rot[0], rot[1], rot[2], rot[3]};
  double qn = q_norm(q);
  if (!(qn > 0.0))
    return 0;
  q_normalize(q);
  double m[9], rel[3], axis[3], p[3], d[3];
  q_to_mat(m, q);
  v3_sub(rel, p0, centre);
  v3_sub(axis, p1, p0);
  m3t_mul_v(p, m, rel);
  m3t_mul_v(d, m, axis);

  double cand[TD_BOX_MAX_CANDIDATES], val[TD_BOX_MAX_CANDIDATES];
  int nc = box_candidates(half, p, d, cand);
  double best = INFINITY;
  for (int k = 0; k < nc; k++) {
    val[k] = box_sdf_at(half, p, d, cand[k]);
    if (val[k] < best)
      best = val[k];
  }
  /* The set of minimisers is an interval (convexity) whose ends are
   * candidates (a piece is constant only as a whole); its middle is taken.
   * "Minimal" within rounding of the coordinates. */
  double tol = 16.0 * DBL_EPSILON * (half[0] + half[1] + half[2] + v3_norm(p) + v3_norm(d));
  double ulo = INFINITY, uhi = -INFINITY;
  for (int k = 0; k < nc; k++)
    if (val[k] <= best + tol) {
      ulo = td_fmin(ulo, cand[k]);
      uhi = td_fmax(uhi, cand[k]);
    }
  double u = (ulo <= uhi) ? 0.5 * (ulo + uhi) : NAN; /* NAN: no finite candidate */

  double x[3], b[3], nl[3];
  for (int i = 0; i < 3; i++)
    x[i] = p[i] + u * d[i];
  double out2 = 0.0;
  for (int i = 0; i < 3; i++) {
    b[i] = x[i] > half[i] ? half[i] : (x[i] < -half[i] ? -half[i] : x[i]);
    out2 += (x[i] - b[i]) * (x[i] - b[i]);
  }
  double sd;
  if (out2 > 0.0) {
    sd = sqrt(out2);
    for (int i = 0; i < 3; i++)
      nl[i] = (x[i] - b[i]) / sd;
  } else {
    /* The axis point is in the box (or on its surface): it leaves through
     * the nearest face; ties go to the first axis so the choice is stable. */
    int k = 0;
    double qk = fabs(x[0]) - half[0];
    for (int i = 1; i < 3; i++) {
      double qi = fabs(x[i]) - half[i];
      if (qi > qk) {
        qk = qi;
        k = i;
      }
    }
    double sign = x[k] < 0.0 ? -1.0 : 1.0;
    v3_set(nl, 0, 0, 0);
    nl[k] = sign;
    b[k] = sign * half[k];
    sd = qk;
  }
  double n[3], bw[3], xw[3];
  m3_mul_v(n, m, nl);
  m3_mul_v(bw, m, b);
  v3_add(bw, bw, centre);
  v3_copy(xw, p0);
  v3_axpy(xw, u, axis);
  /* Midway between the box's surface point bw and the capsule's xw - r n. */
  for (int i = 0; i < 3; i++)
    g->point[i] = 0.5 * (bw[i] + xw[i] - r * n[i]);
  v3_copy(g->normal, n);
  g->overlap = r - sd;
  g->s = u;
  g->t = u; /* one segment: both parameters name its point */
  return g->overlap > -margin;
}
