/*
 * The spring section, the kernel of every built-in joint law (laws/section.c
 * explains the model), inline: one joint (td_section_one) and the scalar
 * loop over a call's joints (td_section_evaluate). The laws' scalar path,
 * the scalar variant of simd/ and the batched variants' fallback for the
 * joints their lanes do not render all run this one definition.
 */
#ifndef TUBEDEM_KERNELS_SECTION_KERNEL_H
#define TUBEDEM_KERNELS_SECTION_KERNEL_H

#include <math.h>

#include "core/mathx.h"
#include "tubedem/joint_law.h"

/* What a built-in law adds to the round section of the linear law. */
enum { TD_SEC_OVAL = 1, TD_SEC_BUCKLE = 2 };

typedef struct sec {
  double axx, axy, ayy; /* A in the body frame */
  double xi, delta;
  double dir[2];        /* flattening direction */
} sec;

/* Ovalisation energy E(alpha) / (kb N r^2 / 2) = int_0^alpha s (1 - xi(s))^2 ds
 * with xi(s) = P sin^2(s/2). Expanding the square with sin^2(s/2) =
 * (1 - cos s)/2 and sin^4(s/2) = (3 - 4 cos s + cos 2s)/8 and integrating
 * s cos(k s) by parts gives a closed form in sin and cos of alpha. Its P
 * terms cancel to O(alpha^4) for small alpha, but they are P times smaller
 * than the leading alpha^2/2, so the absolute error stays at round-off of
 * the energy. Where xi reaches its cap of 1 (P > 1 only) the integrand has a
 * kink: Gauss-Legendre on the smooth part, and the capped part is 0.
 * sa, ca: sin and cos of alpha (the caller has them from alpha / 2). */
static inline double oval_energy_integral(double P, double alpha, double sa, double ca)
{
  if (P > 1.0) {
    static const double x[6] = {-0.9324695142031521, -0.6612093864662645, -0.2386191860831969,
                                0.2386191860831969,  0.6612093864662645,  0.9324695142031521};
    static const double w[6] = {0.1713244923791704, 0.3607615730481386, 0.4679139345726910,
                                0.4679139345726910, 0.3607615730481386, 0.1713244923791704};
    double top = alpha, s_cap = 2.0 * asin(1.0 / sqrt(P));
    if (top > s_cap)
      top = s_cap;
    double sum = 0;
    for (int k = 0; k < 6; k++) {
      double s = 0.5 * top * (1.0 + x[k]);
      double sn = sin(0.5 * s);
      double o = 1.0 - P * sn * sn;
      sum += w[k] * s * o * o;
    }
    return 0.5 * top * sum;
  }
  double s2a = 2.0 * sa * ca, c2a = 2.0 * ca * ca - 1.0;
  double k1 = ca + alpha * sa - 1.0;                  /* int_0^a s cos s ds */
  double k2 = 0.25 * c2a + 0.5 * alpha * s2a - 0.25;  /* int_0^a s cos 2s ds */
  double j1 = 0.25 * alpha * alpha - 0.5 * k1;        /* int s sin^2(s/2) */
  double j2 = (1.5 * alpha * alpha - 4.0 * k1 + k2) / 8.0; /* int s sin^4(s/2) */
  return 0.5 * alpha * alpha - 2.0 * P * j1 + P * P * j2;
}

/* Constants of one call taken when a joint first needs them: cos and sin
 * of the springs' angular pitch 2 pi / N (a flattened joint), and of Eq.
 * 11's second-phase argument (a joint past theta_b2): one library call per
 * call, not per joint, and none for a call of round sections. A law made
 * by tubedem_joint_law_create keeps the second pair (joint/joint.c) and
 * hands it in with ready2 set: after a buckle a bending test's central
 * joint is past theta_b2 at every step. */
typedef struct td_pitch {
  int ready;
  double cs, sn;
  int ready2;
  double cs2[2];
} td_pitch;

/* cos and sin of Eq. 11's x = b (theta_b2 - theta_b), held at pi (see
 * td_buckling_delta_cs), into cs[0], cs[1]. */
static inline void td_buckling_phase2_cs(const tubedem_bending_params *p, double cs[2])
{
  double x = p->b * (p->theta_b2 - p->theta_b);
  if (x > TD_PI)
    x = TD_PI; /* then a2 = 0 and the second phase stays at 2 r */
  cs[0] = cos(x);
  cs[1] = sin(x);
}

/* tubedem_buckling_delta for theta not NaN, with td_buckling_phase2_cs's
 * values in cs. */
static inline double td_buckling_delta_cs(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                          double theta, const double cs[2])
{
  double r = def->outer_radius;
  double cap = 2.0 * r - 2.0 * def->wall;
  double d;
  if (!(theta > p->theta_b)) {
    d = 0.0;
  } else if (theta <= p->theta_b2) {
    /* Eq. 10, its argument held at pi once reached (delta = 2 r > D - 2t):
     * the flattening never shrinks with bending, and the slope is 0 there,
     * so the curve stays C1 (docs/model.md) */
    double x = p->b * (theta - p->theta_b);
    d = r * (1.0 - cos(x < TD_PI ? x : TD_PI));
  } else {
    double d_b2 = r * (1.0 - cs[0]);
    double slope = r * p->b * cs[1];                                      /* d delta / d theta */
    double a2 = (p->theta_b2 + p->b2) * (p->theta_b2 + p->b2) / p->b2 * slope; /* Eq. 13 */
    double c2 = d_b2 - a2 * p->theta_b2 / (p->theta_b2 + p->b2);          /* Eq. 14 */
    d = a2 * theta / (theta + p->b2) + c2;                                /* Eq. 11 */
  }
  return d < cap ? d : cap;
}

/* A call's lazy constants, with Eq. 11's given when cs2 is not NULL. */
static inline td_pitch td_pitch_start(const double *cs2)
{
  td_pitch q = {0, 0.0, 0.0, 0, {0.0, 0.0}};
  if (cs2) {
    q.ready2 = 1;
    q.cs2[0] = cs2[0];
    q.cs2[1] = cs2[1];
  }
  return q;
}

static inline const double *buckle_need(td_pitch *q, const tubedem_bending_params *p)
{
  if (!q->ready2) {
    td_buckling_phase2_cs(p, q->cs2);
    q->ready2 = 1;
  }
  return q->cs2;
}

static inline void pitch_need(td_pitch *q, const tubedem_joint_def *def)
{
  if (q->ready)
    return;
  const double step = 2.0 * TD_PI / def->n_springs;
  q->cs = cos(step);
  q->sn = sin(step);
  q->ready = 1;
}

/*
 * A of a flattened section without moving its springs one by one. Spring i
 * at p_i on the circle goes by ovalisation to q_i = M p_i, M = (1 - xi) c c^T
 * + (1 + xi) e e^T (c the compressed direction, e = z x c); the chord at
 * r - delta across the flattening direction f then moves it by -e_i f, where
 * e_i = max(q_i . f - chord, 0) = max(p_i . M f - chord, 0). The circle's
 * sums are those of the round section, sum p_i = 0 and sum p_i p_i^T =
 * (N r^2 / 2) I (N >= 3 evenly spaced), so with E1 = sum e_i, E2 = sum e_i^2
 * and w = M sum e_i p_i,
 *   sum q' q'^T = M (N r^2 / 2) M - w f^T - f w^T + E2 f f^T,
 * less N m m^T about the centroid m = -E1 f / N; A is that turned by z x.
 * Per spring one dot product and four sums, not the ovalisation, the cut
 * and five sums of moving it. With N a multiple of 4 (the buckling laws'
 * rule) the springs are walked a quarter turn and turned by 90 degrees
 * (exact: swaps and signs), four per step: a quarter of the walk's chain
 * of dependent multiplications, which had bounded the loop.
 */
static inline void td_flat_moments(int centroid, int n, double r, double xi, double c0, double c1, double f0,
                                   double f1, double chord, td_pitch *pt, const tubedem_joint_def *def,
                                   double *axx, double *axy, double *ayy)
{
  pitch_need(pt, def);
  const double cs = pt->cs, sn = pt->sn;
  const double ox = 1.0 - xi, oe = 1.0 + xi;
  const double m00 = ox * c0 * c0 + oe * c1 * c1, m01 = (ox - oe) * c0 * c1, m11 = ox * c1 * c1 + oe * c0 * c0;
  const double h0 = m00 * f0 + m01 * f1, h1 = m01 * f0 + m11 * f1;
  double ux = 1.0, uy = 0.0, e1 = 0.0, e2 = 0.0, g0 = 0.0, g1 = 0.0;
  if (n % 4 == 0) {
    for (int i = 0; i < n / 4; i++) {
      /* springs at (px, py) and turned by 90, 180 and 270 degrees */
      const double px = r * ux, py = r * uy;
      const double a = px * h0 + py * h1, b = px * h1 - py * h0;
      const double da = a - chord, db = b - chord, dc = -a - chord, dd = -b - chord;
      const double ea = da > 0.0 ? da : 0.0, eb = db > 0.0 ? db : 0.0;
      const double ec = dc > 0.0 ? dc : 0.0, ed = dd > 0.0 ? dd : 0.0;
      e1 += (ea + ec) + (eb + ed);
      e2 += (ea * ea + ec * ec) + (eb * eb + ed * ed);
      g0 += px * (ea - ec) + py * (ed - eb);
      g1 += py * (ea - ec) + px * (eb - ed);
      const double nx = ux * cs - uy * sn;
      uy = ux * sn + uy * cs;
      ux = nx;
    }
  } else {
    for (int i = 0; i < n; i++) {
      const double px = r * ux, py = r * uy;
      const double d = px * h0 + py * h1 - chord;
      const double e = d > 0.0 ? d : 0.0;
      e1 += e;
      e2 += e * e;
      g0 += e * px;
      g1 += e * py;
      const double nx = ux * cs - uy * sn;
      uy = ux * sn + uy * cs;
      ux = nx;
    }
  }
  const double w0 = m00 * g0 + m01 * g1, w1 = m01 * g0 + m11 * g1;
  const double k = centroid ? e2 - e1 * e1 / n : e2;
  /* the round part (as section_build's symmetric section), then the cut's */
  const double half = 0.5 * n * r * r;
  const double ie = half * ox * ox, ic = half * oe * oe;
  const double ex = -c1, ey = c0;
  const double rf0 = -f1, rf1 = f0, rw0 = -w1, rw1 = w0; /* z x f, z x w */
  *axx = (ie * ex * ex + ic * c0 * c0) - 2.0 * rw0 * rf0 + k * rf0 * rf0;
  *axy = (ie * ex * ey + ic * c0 * c1) - (rw0 * rf1 + rf0 * rw1) + k * rf0 * rf1;
  *ayy = (ie * ey * ey + ic * c1 * c1) - 2.0 * rw1 * rf1 + k * rf1 * rf1;
}

static inline void section_build(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                          const double cdir[2], double alpha, double delta, const double fdir[2],
                          double xi, td_pitch *pt, sec *s, double *xy)
{
  const int n = def->n_springs;
  const double r = def->outer_radius;
  s->xi = xi;
  s->delta = delta;
  s->dir[0] = fdir[0];
  s->dir[1] = fdir[1];
  (void)alpha;
  if (!((features & TD_SEC_BUCKLE) && delta > 0) && !xy) {
    /* symmetric section: A = I_e e e^T + I_c c c^T, e the bending axis */
    double half = 0.5 * n * r * r;
    double ie = half * (1.0 - xi) * (1.0 - xi); /* about the bending axis: y shrinks */
    double ic = half * (1.0 + xi) * (1.0 + xi); /* about the compressed direction */
    double ex = -cdir[1], ey = cdir[0];          /* e = z x c */
    s->axx = ie * ex * ex + ic * cdir[0] * cdir[0];
    s->axy = ie * ex * ey + ic * cdir[0] * cdir[1];
    s->ayy = ie * ey * ey + ic * cdir[1] * cdir[1];
    return;
  }
  if (!xy && n >= 3) {
    /* (its circle sums hold for N >= 3; one or two springs are walked) */
    td_flat_moments(p->pivot == TUBEDEM_PIVOT_CENTROID, n, r, xi, cdir[0], cdir[1], fdir[0], fdir[1],
                    r - delta, pt, def, &s->axx, &s->axy, &s->ayy);
    return;
  }
  /* Walk the circle by rotation so that one sincos serves all N springs. */
  pitch_need(pt, def);
  const double cs = pt->cs, sn = pt->sn;
  const double chord = r - delta;
  const int flatten = (features & TD_SEC_BUCKLE) && delta > 0;
  double ux = 1.0, uy = 0.0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (int i = 0; i < n; i++) {
    double px = r * ux, py = r * uy;
    /* ovalise along the current compressed direction c: (e, c) coordinates */
    double yc = px * cdir[0] + py * cdir[1];
    double xe = -px * cdir[1] + py * cdir[0];
    yc *= (1.0 - xi);
    xe *= (1.0 + xi);
    px = yc * cdir[0] - xe * cdir[1];
    py = yc * cdir[1] + xe * cdir[0];
    if (flatten) {
      double yf = px * fdir[0] + py * fdir[1];
      if (yf > chord) {
        px -= (yf - chord) * fdir[0];
        py -= (yf - chord) * fdir[1];
      }
    }
    if (xy) {
      xy[2 * i] = px;
      xy[2 * i + 1] = py;
    }
    sx += px;
    sy += py;
    sxx += px * px;
    sxy += px * py;
    syy += py * py;
    double nx = ux * cs - uy * sn;
    uy = ux * sn + uy * cs;
    ux = nx;
  }
  if (p->pivot == TUBEDEM_PIVOT_CENTROID) {
    double mx = sx / n, my = sy / n;
    sxx -= n * mx * mx;
    sxy -= n * mx * my;
    syy -= n * my * my;
  }
  /* z x q = (-q_y, q_x) */
  s->axx = syy;
  s->axy = -sxy;
  s->ayy = sxx;
}

/* xi and the flattening for this evaluation; updates the plastic memory. */
/* The per-call constant of Eq. 6: xi = xi_coef d_max^2, capped at 1 (as
 * tubedem_ovalisation_xi, with the division hoisted out of the loop). */
static inline double xi_coefficient(double p_ov, const tubedem_joint_def *def)
{
  double r = def->outer_radius, s = def->segment_length;
  return p_ov * r * r / (s * s);
}

/* xi and the flattening for this evaluation; updates the plastic memory.
 * *sa, *ca: sin and cos of alpha, by the double angle from theta's. */
static inline void section_state(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                          double xi_coef, td_pitch *pt, const tubedem_joint_kinematics *k,
                          const tubedem_buckling_state *st_in, tubedem_buckling_state *st_out,
                          double *xi, double *d_max, double *sa, double *ca)
{
  double theta = 0.5 * k->alpha;
  double st, ct;
  td_sincos(theta, &st, &ct);
  *sa = 2.0 * st * ct;
  *ca = 1.0 - 2.0 * st * st;
  *d_max = 2.0 * def->outer_radius * st; /* Eq. 2 */
  if (features & TD_SEC_OVAL) {
    double x = xi_coef * *d_max * *d_max;
    *xi = x >= 1.0 ? 1.0 : x; /* NaN stays NaN */
  } else {
    *xi = 0.0;
  }
  if (features & TD_SEC_BUCKLE) {
    tubedem_buckling_state s = *st_in; /* st_out may be st_in */
    /* Eq. 10 gives 0 up to theta_b (and a NaN theta keeps the state either
     * way): most joints, most of the time, skip the call. */
    double want = theta > p->theta_b ? td_buckling_delta_cs(p, def, theta, buckle_need(pt, p)) : 0.0;
    if (want > s.delta) {
      s.delta = want;
      s.dir[0] = k->compress_dir[0];
      s.dir[1] = k->compress_dir[1];
    }
    /* field by field: the caller reads them back at once, and a struct
     * copy's 16-byte loads of 8-byte stores would stall on forwarding */
    st_out->delta = s.delta;
    st_out->dir[0] = s.dir[0];
    st_out->dir[1] = s.dir[1];
  }
}

/* Per-call constants of a def and parameter block. */
typedef struct td_section_consts {
  double half;    /* N r^2 / 2 */
  double P;       /* Eq. 6's xi at d = D, the ovalisation energy's parameter */
  double xi_coef; /* xi = xi_coef d_max^2 */
} td_section_consts;

static inline void td_section_prepare(const tubedem_bending_params *p, const tubedem_joint_def *def,
                                      td_section_consts *c)
{
  c->half = 0.5 * def->n_springs * def->outer_radius * def->outer_radius;
  c->P = p->p_ov * def->outer_radius * def->outer_radius * 4.0 * def->outer_radius * def->outer_radius /
         (def->segment_length * def->segment_length);
  c->xi_coef = xi_coefficient(p->p_ov, def);
}

/* Joint k: adds its moment, torques and energy to *o and writes its state
 * (features & TD_SEC_BUCKLE: state_in, state_out are its
 * tubedem_buckling_state; else unused). */
static inline void td_section_one(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                                  const td_section_consts *sc, const tubedem_joint_kinematics *k,
                                  const void *state_in, void *state_out, tubedem_joint_output *o,
                                  td_pitch *pt)
{
  const double half = sc->half, P = sc->P, xi_coef = sc->xi_coef;
  const tubedem_buckling_state none = {0.0, {1.0, 0.0}};
  const tubedem_buckling_state *si =
      (features & TD_SEC_BUCKLE) ? (const tubedem_buckling_state *)state_in : &none;
  tubedem_buckling_state none_out = none;
  tubedem_buckling_state *so =
      (features & TD_SEC_BUCKLE) ? (tubedem_buckling_state *)state_out : &none_out;
  double xi, d_max, sa, ca;
  section_state(p, def, features, xi_coef, pt, k, si, so, &xi, &d_max, &sa, &ca);

  sec s;
  section_build(p, def, features, k->compress_dir, k->alpha, so->delta, so->dir, xi, pt, &s, NULL);
  const double *b = k->bend, *bd = k->bend_rate;
  double ab0 = s.axx * b[0] + s.axy * b[1], ab1 = s.axy * b[0] + s.ayy * b[1];
  double ad0 = s.axx * bd[0] + s.axy * bd[1], ad1 = s.axy * bd[0] + s.ayy * bd[1];
  /* tubedem_joint_apply_moment for m = (m0, m1, 0): the zero column skipped */
  const double m0 = p->kb * ab0 + p->cb * ad0, m1 = p->kb * ab1 + p->cb * ad1;
  const double *tm = k->torque_map;
  for (int r = 0; r < 3; r++) {
    double t = tm[3 * r] * m0 + tm[3 * r + 1] * m1;
    o->torque_b[r] -= t;
    o->torque_a[r] += t;
  }
  o->moment[0] += m0;
  o->moment[1] += m1;

  if ((features & TD_SEC_BUCKLE) && so->delta > 0)
    o->energy += 0.5 * p->kb * (b[0] * ab0 + b[1] * ab1); /* secant: springs as they sit */
  else if ((features & TD_SEC_OVAL) && P > 0)
    o->energy += p->kb * half * oval_energy_integral(P, k->alpha, sa, ca);
  else
    o->energy += 0.5 * p->kb * half * k->alpha * k->alpha;
  o->alpha = k->alpha;
  o->theta = 0.5 * k->alpha;
  o->d_max = d_max;
  o->xi = xi;
  o->delta = so->delta;
}

/* count joints, one after another (what the batched variants of
 * simd/section_lanes.inl stand for: their reference and fallback), with
 * Eq. 11's constants cs2 given (td_buckling_phase2_cs) or NULL. */
static inline void td_section_evaluate(const tubedem_bending_params *p, const double *cs2,
                                       const tubedem_joint_def *def, int features, size_t count,
                                       const tubedem_joint_kinematics *kin, const void *state_in,
                                       void *state_out, tubedem_joint_output *out)
{
  td_section_consts c;
  td_section_prepare(p, def, &c);
  td_pitch pt = td_pitch_start(cs2);
  const size_t ss = (features & TD_SEC_BUCKLE) ? sizeof(tubedem_buckling_state) : 0;
  for (size_t i = 0; i < count; i++)
    td_section_one(p, def, features, &c, &kin[i], ss ? (const char *)state_in + i * ss : NULL,
                   ss ? (char *)state_out + i * ss : NULL, &out[i], &pt);
}

#endif
