/* ctest-labels: unit contact */
/*
 * Contact geometry: capsule-capsule, plane-capsule, box-capsule, against
 * configurations with known answers and against brute-force sampled minimum
 * distances computed here independently of the library.
 */
#include "test_helpers.h"

#include <stdlib.h>

#include <tubedem/contact_model.h>

/* Known configurations use numbers of order 1: a few roundings of order-1
 * coordinates. */
#define TOL_EXACT (16 * TH_EPS)

static void assert_vec_near(const double *a, const double *b, double tol)
{
  for (int i = 0; i < 3; i++)
    TH_ASSERT_NEAR(a[i], b[i], tol);
}

static int capsules(const double *a0, const double *a1, double ra, const double *b0,
                    const double *b1, double rb, double margin, tubedem_contact_geometry *g)
{
  memset(g, 0, sizeof *g);
  return tubedem_geometry_capsule_capsule(a0, a1, ra, b0, b1, rb, margin, g);
}

/* ------------------------------------------------------------------------ */
/* Capsule-capsule                                                           */
/* ------------------------------------------------------------------------ */

static void test_crossing(void **state)
{
  (void)state;
  /* A along x, B along y 15 mm above it: radii 10 mm each overlap by 5 mm
   * at the crossing, the middle of both segments. */
  double a0[3] = {-1, 0, 0}, a1[3] = {1, 0, 0}, b0[3] = {0, -1, 0.015}, b1[3] = {0, 1, 0.015};
  tubedem_contact_geometry g;
  assert_int_equal(capsules(a0, a1, 0.01, b0, b1, 0.01, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.005, TOL_EXACT * 0.02);
  double n[3] = {0, 0, 1}, pt[3] = {0, 0, 0.0075}; /* between z = 0.01 and z = 0.005 */
  assert_vec_near(g.normal, n, TOL_EXACT);
  assert_vec_near(g.point, pt, TOL_EXACT * 0.02);
  TH_ASSERT_NEAR(g.s, 0.5, TOL_EXACT);
  TH_ASSERT_NEAR(g.t, 0.5, TOL_EXACT);
}

static void test_parallel(void **state)
{
  (void)state;
  /* Side by side, 10 mm apart, overlapping over x in [0.5, 1]: every point
   * of that stretch is closest; the contact is put at its middle. */
  double a0[3] = {0, 0, 0}, a1[3] = {1, 0, 0}, b0[3] = {0.5, 0.01, 0}, b1[3] = {1.5, 0.01, 0};
  tubedem_contact_geometry g;
  assert_int_equal(capsules(a0, a1, 0.006, b0, b1, 0.006, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.002, TOL_EXACT * 0.01);
  double n[3] = {0, 1, 0}, pt[3] = {0.75, 0.005, 0};
  assert_vec_near(g.normal, n, TOL_EXACT);
  assert_vec_near(g.point, pt, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.75, TOL_EXACT);
  TH_ASSERT_NEAR(g.t, 0.25, TOL_EXACT);
  /* antiparallel B (ends swapped): the same stretch */
  assert_int_equal(capsules(a0, a1, 0.006, b1, b0, 0.006, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.s, 0.75, TOL_EXACT);
  TH_ASSERT_NEAR(g.t, 0.75, TOL_EXACT);
  assert_vec_near(g.point, pt, TOL_EXACT);
  /* coincident axes: any normal perpendicular to the axis, the full overlap */
  double c0[3] = {0.25, 0, 0}, c1[3] = {0.75, 0, 0};
  assert_int_equal(capsules(a0, a1, 0.01, c0, c1, 0.02, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.03, TOL_EXACT);
  TH_ASSERT_NEAR(th_norm(g.normal), 1.0, TOL_EXACT);
  TH_ASSERT_NEAR(g.normal[0], 0.0, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.5, TOL_EXACT);
  /* and deterministic */
  tubedem_contact_geometry g2;
  capsules(a0, a1, 0.01, c0, c1, 0.02, 0.0, &g2);
  assert_memory_equal(&g, &g2, sizeof g);
}

static void test_end_to_end(void **state)
{
  (void)state;
  double a0[3] = {0, 0, 0}, a1[3] = {1, 0, 0}, b0[3] = {1.015, 0, 0}, b1[3] = {2, 0, 0};
  tubedem_contact_geometry g;
  assert_int_equal(capsules(a0, a1, 0.01, b0, b1, 0.01, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.005, TOL_EXACT);
  double n[3] = {1, 0, 0}, pt[3] = {1.0075, 0, 0};
  assert_vec_near(g.normal, n, TOL_EXACT);
  assert_vec_near(g.point, pt, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 1.0, 0.0);
  TH_ASSERT_NEAR(g.t, 0.0, 0.0);
  /* a point capsule (a sphere) touching the side of a segment */
  double q[3] = {0.3, 0.0, 0.015};
  assert_int_equal(capsules(a0, a1, 0.01, q, q, 0.01, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.005, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.3, TOL_EXACT);
  TH_ASSERT_NEAR(g.normal[2], 1.0, TOL_EXACT);
}

static void test_far_apart(void **state)
{
  (void)state;
  double a0[3] = {0, 0, 0}, a1[3] = {1, 0, 0}, b0[3] = {0, 1, 0.5}, b1[3] = {1, 1, 0.5};
  tubedem_contact_geometry g;
  assert_int_equal(capsules(a0, a1, 0.1, b0, b1, 0.1, 0.0, &g), 0);
  /* gap sqrt(1.25) - 0.2 */
  TH_ASSERT_NEAR(g.overlap, 0.2 - sqrt(1.25), TOL_EXACT);
  /* a margin wider than the gap reports it, one narrower does not */
  assert_int_equal(capsules(a0, a1, 0.1, b0, b1, 0.1, 0.92, &g), 1);
  assert_int_equal(capsules(a0, a1, 0.1, b0, b1, 0.1, 0.91, &g), 0);
  /* NaN: no contact */
  double bad[3] = {NAN, 0, 0};
  assert_int_equal(capsules(a0, a1, 0.1, bad, b1, 0.1, 1.0, &g), 0);
  assert_int_equal(tubedem_geometry_capsule_capsule(a0, a1, 0.1, b0, b1, 0.1, 1.0, NULL), 0);
}

/* Exact closest distance of two segments by sampling both on an N x N grid.
 * The distance is 1-Lipschitz in each point, and the grid point nearest the
 * true minimiser is within half a step in s and in t, so the sampled minimum
 * exceeds the true one by at most (|da| + |db|) / (2 (N - 1)). */
enum { NB = 2000 };

static double brute_capsules(const double *a0, const double *a1, const double *b0,
                             const double *b1, double *pb)
{
  double best = INFINITY;
  for (int j = 0; j < NB; j++) {
    double t = (double)j / (NB - 1);
    for (int k = 0; k < 3; k++)
      pb[3 * j + k] = b0[k] + t * (b1[k] - b0[k]);
  }
  for (int i = 0; i < NB; i++) {
    double s = (double)i / (NB - 1), p[3];
    for (int k = 0; k < 3; k++)
      p[k] = a0[k] + s * (a1[k] - a0[k]);
    for (int j = 0; j < NB; j++) {
      double dx = pb[3 * j] - p[0], dy = pb[3 * j + 1] - p[1], dz = pb[3 * j + 2] - p[2];
      double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < best)
        best = d2;
    }
  }
  return sqrt(best);
}

static void random_pair(th_rng *rng, int i, double *a0, double *a1, double *b0, double *b1)
{
  th_random_vec(rng, 1.0, a0);
  th_random_vec(rng, 1.0, a1);
  th_random_vec(rng, 1.0, b0);
  th_random_vec(rng, 1.0, b1);
  if (i % 4 == 1) { /* parallel, with some overlap or none */
    double d[3];
    th_sub(d, a1, a0);
    th_v3_copy(b1, b0);
    th_axpy(b1, th_uniform(rng, -1.5, 1.5), d);
  } else if (i % 4 == 2) { /* a point against a segment */
    th_v3_copy(b1, b0);
  } else if (i % 8 == 3) { /* two points */
    th_v3_copy(a1, a0);
    th_v3_copy(b1, b0);
  }
}

static void test_capsules_random(void **state)
{
  (void)state;
  th_rng rng = th_rng_make(2015);
  double *pb = malloc(3 * NB * sizeof *pb);
  assert_non_null(pb);
  for (int i = 0; i < 24; i++) {
    double a0[3], a1[3], b0[3], b1[3], da[3], db[3];
    random_pair(&rng, i, a0, a1, b0, b1);
    double ra = th_uniform(&rng, 0.01, 0.5), rb = th_uniform(&rng, 0.01, 0.5);
    tubedem_contact_geometry g;
    capsules(a0, a1, ra, b0, b1, rb, INFINITY, &g);
    double dist = ra + rb - g.overlap;
    double brute = brute_capsules(a0, a1, b0, b1, pb);
    th_sub(da, a1, a0);
    th_sub(db, b1, b0);
    double slack = (th_norm(da) + th_norm(db)) / (2.0 * (NB - 1));
    /* the library's distance is the minimum: not above any sample, and
     * below the samples' minimum by no more than the grid allows; 1e-12
     * for rounding of order-1 coordinates */
    TH_ASSERT_LE(dist, brute + 1e-12);
    TH_ASSERT_LE(brute - slack - 1e-12, dist);

    /* the reported parameters, points, normal and contact point agree */
    assert_true(g.s >= 0 && g.s <= 1 && g.t >= 0 && g.t <= 1);
    double p[3], q[3], pq[3];
    th_v3_copy(p, a0);
    th_axpy(p, g.s, da);
    th_v3_copy(q, b0);
    th_axpy(q, g.t, db);
    th_sub(pq, q, p);
    TH_ASSERT_NEAR(th_norm(pq), dist, 1e-12);
    TH_ASSERT_NEAR(th_norm(g.normal), 1.0, 1e-14);
    for (int k = 0; k < 3; k++) {
      TH_ASSERT_NEAR(g.normal[k], pq[k] / th_norm(pq), 1e-12 / th_norm(pq));
      TH_ASSERT_NEAR(g.point[k], 0.5 * (p[k] + ra * g.normal[k] + q[k] - rb * g.normal[k]),
                     1e-12);
    }
  }
  free(pb);
}

/* Swapping A and B flips the normal and keeps overlap, point, and the pair
 * of parameters (swapped). Closest points of random (non-parallel) segments
 * are well conditioned; 1e-10 covers the different order of operations. */
static void test_capsules_symmetry(void **state)
{
  (void)state;
  th_rng rng = th_rng_make(77);
  for (int i = 0; i < 400; i++) {
    double a0[3], a1[3], b0[3], b1[3];
    random_pair(&rng, i, a0, a1, b0, b1);
    if (i % 8 == 3)
      continue; /* two points at the same place would be the coincident case */
    double ra = th_uniform(&rng, 0.01, 0.5), rb = th_uniform(&rng, 0.01, 0.5);
    tubedem_contact_geometry g, h;
    int c1 = capsules(a0, a1, ra, b0, b1, rb, 0.3, &g);
    int c2 = capsules(b0, b1, rb, a0, a1, ra, 0.3, &h);
    assert_int_equal(c1, c2);
    TH_ASSERT_NEAR(g.overlap, h.overlap, 1e-14);
    for (int k = 0; k < 3; k++) {
      TH_ASSERT_NEAR(g.normal[k], -h.normal[k], 1e-10);
      TH_ASSERT_NEAR(g.point[k], h.point[k], 1e-10);
    }
    TH_ASSERT_NEAR(g.s, h.t, 1e-10);
    TH_ASSERT_NEAR(g.t, h.s, 1e-10);
  }
}

/* ------------------------------------------------------------------------ */
/* Plane-capsule                                                             */
/* ------------------------------------------------------------------------ */

static void test_plane(void **state)
{
  (void)state;
  double o[3] = {0, 0, 0}, n[3] = {0, 0, 1};
  tubedem_contact_geometry g;
  /* tilted: the lower end p0 (2 cm up, radius 3 cm) touches by 1 cm */
  double p0[3] = {0, 0, 0.02}, p1[3] = {1, 0, 0.5};
  assert_int_equal(tubedem_geometry_plane_capsule(o, n, p0, p1, 0.03, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.01, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.0, 0.0);
  double pt[3] = {0, 0, -0.005}; /* between the plane z = 0 and the capsule's z = -0.01 */
  assert_vec_near(g.point, pt, TOL_EXACT);
  assert_vec_near(g.normal, n, 0.0);
  /* the other way round: p1 is the deeper end */
  assert_int_equal(tubedem_geometry_plane_capsule(o, n, p1, p0, 0.03, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.s, 1.0, 0.0);
  TH_ASSERT_NEAR(g.overlap, 0.01, TOL_EXACT);
  /* flat: contact at the centre */
  double f0[3] = {0, 0, 0.02}, f1[3] = {1, 0, 0.02};
  assert_int_equal(tubedem_geometry_plane_capsule(o, n, f0, f1, 0.03, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.s, 0.5, 0.0);
  double fc[3] = {0.5, 0, -0.005};
  assert_vec_near(g.point, fc, TOL_EXACT);
  /* above the plane: 0, unless within the margin */
  double u0[3] = {0, 0, 0.05}, u1[3] = {1, 0, 0.06};
  assert_int_equal(tubedem_geometry_plane_capsule(o, n, u0, u1, 0.03, 0.0, &g), 0);
  TH_ASSERT_NEAR(g.overlap, -0.02, TOL_EXACT);
  assert_int_equal(tubedem_geometry_plane_capsule(o, n, u0, u1, 0.03, 0.021, &g), 1);

  /* an oblique plane: heights along its normal decide */
  th_rng rng = th_rng_make(4);
  for (int i = 0; i < 100; i++) {
    double on[3], oo[3], t[3], a[3], b[3];
    th_random_unit(&rng, on);
    th_random_vec(&rng, 1.0, oo);
    double h0 = th_uniform(&rng, -0.1, 0.3), h1 = th_uniform(&rng, -0.1, 0.3);
    if (i % 10 == 0)
      h1 = h0; /* lying flat */
    double r = th_uniform(&rng, 0.01, 0.2);
    th_random_vec(&rng, 1.0, t);
    th_axpy(t, -th_dot(t, on), on);
    th_v3_copy(a, oo);
    th_axpy(a, h0, on);
    th_v3_copy(b, oo);
    th_axpy(b, h1, on);
    th_axpy(b, 1.0, t);
    th_random_vec(&rng, 0.5, t);
    th_axpy(t, -th_dot(t, on), on);
    th_axpy(a, 1.0, t);
    th_axpy(b, 1.0, t);
    tubedem_geometry_plane_capsule(oo, on, a, b, r, INFINITY, &g);
    /* 1e-14: rounding of the order-1 positions built above */
    TH_ASSERT_NEAR(g.overlap, r - fmin(h0, h1), 1e-14);
    double s = h0 == h1 ? 0.5 : (h0 < h1 ? 0.0 : 1.0);
    TH_ASSERT_NEAR(g.s, s, 0.0);
    double c[3];
    th_v3_copy(c, a);
    th_axpy(c, s, b);
    th_axpy(c, -s, a);
    th_axpy(c, -0.5 * (fmin(h0, h1) + r), on);
    assert_vec_near(g.point, c, 1e-14);
    assert_vec_near(g.normal, on, 1e-15);
  }
}

/* ------------------------------------------------------------------------ */
/* Box-capsule                                                               */
/* ------------------------------------------------------------------------ */

static const double Q_ID[4] = {1, 0, 0, 0};
static const double HALF[3] = {1.0, 0.5, 0.25};
static const double ORIGIN[3] = {0, 0, 0};

/* Signed distance from world point x to the box (centre c, rotation q, half
 * extents h): written here from the box's definition, independently of the
 * library. */
static double test_box_sdf(const double *c, const double *q, const double *h, const double *x)
{
  double rel[3], l[3];
  th_sub(rel, x, c);
  th_q_unrotate(l, q, rel);
  double out2 = 0, in = -INFINITY;
  for (int i = 0; i < 3; i++) {
    double e = fabs(l[i]) - h[i];
    out2 += e > 0 ? e * e : 0;
    in = fmax(in, e);
  }
  return sqrt(out2) + fmin(in, 0.0);
}

static void test_box_face(void **state)
{
  (void)state;
  tubedem_contact_geometry g;
  /* lying on the top face (z = 0.25), axis 5 cm above it, radius 10 cm */
  double p0[3] = {-0.5, 0, 0.3}, p1[3] = {0.5, 0, 0.3};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, p0, p1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.05, TOL_EXACT);
  double n[3] = {0, 0, 1}, pt[3] = {0, 0, 0.225}; /* between z = 0.25 and z = 0.2 */
  assert_vec_near(g.normal, n, TOL_EXACT);
  assert_vec_near(g.point, pt, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.5, TOL_EXACT);
  /* half over the edge x = 1: supported over u in [0, 0.5], centre 0.25 */
  double q0[3] = {0.5, 0, 0.3}, q1[3] = {1.5, 0, 0.3};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, q0, q1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.s, 0.25, TOL_EXACT);
  TH_ASSERT_NEAR(g.overlap, 0.05, TOL_EXACT);
  assert_vec_near(g.normal, n, TOL_EXACT);
  /* tilted on the face: the lower end */
  double t0[3] = {-0.5, 0.1, 0.3}, t1[3] = {0.5, 0.1, 0.4};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, t0, t1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.s, 0.0, TOL_EXACT);
  TH_ASSERT_NEAR(g.overlap, 0.05, TOL_EXACT);
}

static void test_box_edge_corner(void **state)
{
  (void)state;
  tubedem_contact_geometry g;
  /* along y past the edge x = 1, z = 0.25, offset (a, a) diagonally: distance
   * a sqrt(2), normal (1, 0, 1)/sqrt(2), and the whole axis over the edge */
  double a = 0.05;
  double p0[3] = {1 + a, -0.2, 0.25 + a}, p1[3] = {1 + a, 0.2, 0.25 + a};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, p0, p1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.1 - a * sqrt(2.0), TOL_EXACT);
  double n[3] = {sqrt(0.5), 0, sqrt(0.5)};
  assert_vec_near(g.normal, n, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.5, TOL_EXACT);
  /* pointing away from the corner (1, 0.5, 0.25) along the diagonal */
  double c0[3] = {1 + a, 0.5 + a, 0.25 + a}, c1[3] = {1.5, 1.0, 0.75};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, c0, c1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.1 - a * sqrt(3.0), TOL_EXACT);
  double nc[3] = {1 / sqrt(3.0), 1 / sqrt(3.0), 1 / sqrt(3.0)};
  assert_vec_near(g.normal, nc, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.0, TOL_EXACT);
  double pc[3];
  for (int i = 0; i < 3; i++) /* between the corner and the capsule's surface */
    pc[i] = 0.5 * ((i == 0 ? 1.0 : (i == 1 ? 0.5 : 0.25)) + c0[i] - 0.1 * nc[i]);
  assert_vec_near(g.point, pc, TOL_EXACT);
  /* clear of the corner */
  double f0[3] = {1.2, 0.7, 0.45}, f1[3] = {2, 2, 2};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, f0, f1, 0.1, 0.0, &g), 0);
  TH_ASSERT_NEAR(g.overlap, 0.1 - sqrt(0.12), TOL_EXACT);
}

static void test_box_through(void **state)
{
  (void)state;
  tubedem_contact_geometry g;
  /* along x through the centre: deepest, 0.25 below the z faces (nearer
   * than the y faces at 0.5), over |x| <= 0.75; the middle of that stretch,
   * leaving through a z face (+z or -z: the axis lies on the tie) */
  double p0[3] = {-2, 0, 0}, p1[3] = {2, 0, 0};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, p0, p1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.35, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.5, TOL_EXACT);
  TH_ASSERT_NEAR(fabs(g.normal[2]), 1.0, TOL_EXACT);
  double pt[3] = {0, 0, 0.5 * (0.25 - 0.1) * g.normal[2]};
  assert_vec_near(g.point, pt, TOL_EXACT);
  /* through, off centre in y: the +y face at 0.5 - 0.4 = 0.1 is nearest */
  double q0[3] = {-2, 0.4, 0}, q1[3] = {2, 0.4, 0};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, q0, q1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.2, TOL_EXACT);
  double ny[3] = {0, 1, 0};
  assert_vec_near(g.normal, ny, TOL_EXACT);
  /* diagonally through the whole box, corner to corner: deepest at the centre */
  double d0[3] = {-2, -1, -0.5}, d1[3] = {2, 1, 0.5};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, d0, d1, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.35, TOL_EXACT);
  TH_ASSERT_NEAR(g.s, 0.5, TOL_EXACT);
}

/* The same configurations moved and turned together give the same overlap
 * and parameter, and the normal turned with them. */
static void test_box_rigid_motion(void **state)
{
  (void)state;
  th_rng rng = th_rng_make(31);
  const double cfg[][6] = {{-0.5, 0, 0.3, 0.5, 0, 0.3},       {1.05, -0.2, 0.3, 1.05, 0.2, 0.3},
                           {1.05, 0.55, 0.3, 1.5, 1.0, 0.75}, {-2, 0.4, 0, 2, 0.4, 0},
                           {0.3, 0.1, 0.05, 1.7, -0.6, 0.25}}; /* last: inside, off the z = 0 tie */
  for (size_t i = 0; i < sizeof cfg / sizeof cfg[0]; i++) {
    double q[4], c[3], p0[3], p1[3], w0[3], w1[3], nw[3];
    th_random_rotation(&rng, q);
    th_random_vec(&rng, 3.0, c);
    th_v3_copy(p0, cfg[i]);
    th_v3_copy(p1, cfg[i] + 3);
    th_q_rotate(w0, q, p0);
    th_add(w0, w0, c);
    th_q_rotate(w1, q, p1);
    th_add(w1, w1, c);
    tubedem_contact_geometry g, h;
    int a = tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, p0, p1, 0.1, 0.0, &g);
    int b = tubedem_geometry_box_capsule(c, q, HALF, w0, w1, 0.1, 0.0, &h);
    assert_int_equal(a, b);
    /* rounding of order-1 coordinates through a rotation and back */
    TH_ASSERT_NEAR(g.overlap, h.overlap, 1e-14);
    TH_ASSERT_NEAR(g.s, h.s, 1e-12);
    th_q_rotate(nw, q, g.normal);
    assert_vec_near(h.normal, nw, 1e-12);
  }
}

/* Random boxes and segments against the sampled minimum of the signed
 * distance (1-Lipschitz: the sampled minimum is above the true one by at
 * most |d| / (2 (N - 1))). */
enum { NS = 200001 };

static void test_box_random(void **state)
{
  (void)state;
  th_rng rng = th_rng_make(1986);
  int inside = 0, outside = 0;
  for (int i = 0; i < 150; i++) {
    double c[3], q[4], h[3], p0[3], p1[3], d[3];
    th_random_vec(&rng, 1.0, c);
    th_random_rotation(&rng, q);
    for (int k = 0; k < 3; k++)
      h[k] = th_uniform(&rng, 0.05, 1.0);
    th_random_vec(&rng, 1.5, p0);
    th_random_vec(&rng, 1.5, p1);
    th_add(p0, p0, c);
    th_add(p1, p1, c);
    if (i % 5 == 0) /* a face-parallel segment, for plateaus of the distance */
    {
      double l0[3], l1[3];
      th_v3_set(l0, th_uniform(&rng, -2, 2), th_uniform(&rng, -1, 1), h[2] + 0.01 * (i % 3));
      th_v3_set(l1, th_uniform(&rng, -2, 2), th_uniform(&rng, -1, 1), l0[2]);
      th_q_rotate(p0, q, l0);
      th_add(p0, p0, c);
      th_q_rotate(p1, q, l1);
      th_add(p1, p1, c);
    }
    double r = th_uniform(&rng, 0.02, 0.3);
    th_sub(d, p1, p0);
    tubedem_contact_geometry g;
    tubedem_geometry_box_capsule(c, q, h, p0, p1, r, INFINITY, &g);
    double sd = r - g.overlap;
    double brute = INFINITY;
    for (int j = 0; j < NS; j++) {
      double x[3], u = (double)j / (NS - 1);
      th_v3_copy(x, p0);
      th_axpy(x, u, d);
      brute = fmin(brute, test_box_sdf(c, q, h, x));
    }
    double slack = th_norm(d) / (2.0 * (NS - 1));
    /* 1e-12: rounding of order-1 coordinates through the rotation */
    TH_ASSERT_LE(sd, brute + 1e-12);
    TH_ASSERT_LE(brute - slack - 1e-12, sd);

    /* the reported parameter is where that distance is, the contact's
     * box-side point is on the box's surface, the normal is the outward
     * direction of the distance, and the point is midway */
    assert_true(g.s >= 0 && g.s <= 1);
    double x[3], sp[3], xe[3];
    th_v3_copy(x, p0);
    th_axpy(x, g.s, d);
    TH_ASSERT_NEAR(test_box_sdf(c, q, h, x), sd, 1e-12);
    th_v3_copy(sp, x);
    th_axpy(sp, -sd, g.normal);
    TH_ASSERT_NEAR(test_box_sdf(c, q, h, sp), 0.0, 1e-12);
    TH_ASSERT_NEAR(th_norm(g.normal), 1.0, 1e-14);
    /* moving by e along the normal moves the distance by e (rounding of
     * order-1 distances: 1e-15 / e = 1e-9 relative) */
    double e = 1e-6;
    th_v3_copy(xe, x);
    th_axpy(xe, e, g.normal);
    TH_ASSERT_NEAR(test_box_sdf(c, q, h, xe) - test_box_sdf(c, q, h, x), e, 1e-8 * e + 1e-14);
    for (int k = 0; k < 3; k++)
      TH_ASSERT_NEAR(g.point[k], 0.5 * (sp[k] + x[k] - r * g.normal[k]), 1e-12);
    inside += sd < 0;
    outside += sd > 0;
  }
  /* both regimes were met */
  assert_true(inside > 10);
  assert_true(outside > 10);
}

static void test_box_degenerate(void **state)
{
  (void)state;
  tubedem_contact_geometry g;
  /* a point capsule (sphere) over the face */
  double p[3] = {0.2, 0.1, 0.3};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, p, p, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.05, TOL_EXACT);
  /* a rotation given unnormalised is used normalised */
  double q2[4] = {2, 0, 0, 0};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, q2, HALF, p, p, 0.1, 0.0, &g), 1);
  TH_ASSERT_NEAR(g.overlap, 0.05, TOL_EXACT);
  double qz[4] = {0, 0, 0, 0}, bad[3] = {NAN, 0, 0};
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, qz, HALF, p, p, 0.1, 1.0, &g), 0);
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, bad, p, 0.1, 1.0, &g), 0);
  assert_int_equal(tubedem_geometry_box_capsule(ORIGIN, Q_ID, HALF, p, p, 0.1, 1.0, NULL), 0);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_crossing),          cmocka_unit_test(test_parallel),
      cmocka_unit_test(test_end_to_end),        cmocka_unit_test(test_far_apart),
      cmocka_unit_test(test_capsules_random),   cmocka_unit_test(test_capsules_symmetry),
      cmocka_unit_test(test_plane),             cmocka_unit_test(test_box_face),
      cmocka_unit_test(test_box_edge_corner),   cmocka_unit_test(test_box_through),
      cmocka_unit_test(test_box_rigid_motion),  cmocka_unit_test(test_box_random),
      cmocka_unit_test(test_box_degenerate),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
