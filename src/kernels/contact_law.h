/*
 * The built-in contact laws' kernel ("linear" and "hertz": three springs in
 * series, a dashpot, Werner-Haff friction; contact/laws.c explains the
 * model), inline: the laws' evaluate (contact/laws.c), the scalar variant
 * of simd/ and its reference for simd/contact_lanes.inl use this one definition.
 */
#ifndef TUBEDEM_KERNELS_CONTACT_LAW_H
#define TUBEDEM_KERNELS_CONTACT_LAW_H

#include "core/mathx.h"
#include "tubedem/contact_model.h"

enum td_normal_law { TD_LAW_LINEAR, TD_LAW_HERTZ };

/* The elastic state of the series chain at overlap d > 0. */
typedef struct td_normal {
  double force;  /* common force of the chain, N */
  double k_eff;  /* tangent stiffness of the chain, N/m */
  double dent;   /* overlap taken by the dent springs, m */
  double energy; /* elastic energy of the chain, J */
} td_normal;

/* Compliance of the two dent springs in series, 1/k_dent_a + 1/k_dent_b
 * (INFINITY, a rigid body, adds 0). */
static inline double dent_compliance(const tubedem_contact_params *p, const tubedem_contact_input *in)
{
  if (!p->denting)
    return 0.0;
  return 1.0 / in->k_dent_a + 1.0 / in->k_dent_b;
}

/*
 * Hertz's effective radius for the pair. For two spheres 1/R* = 1/Ra + 1/Rb;
 * for two cylinders crossed at an angle the contact is elliptical and its
 * load-approach law keeps the form F = (4/3) E* sqrt(R_e) d^(3/2) with
 * R_e = sqrt(R' R''), the geometric mean of the principal relative radii
 * (Johnson, Contact Mechanics, Sec. 4.2). Crossed at right angles, R' = Ra
 * and R'' = Rb, so R_e = sqrt(Ra Rb). We take that: tube-tube contacts are
 * crossed cylinders, the input carries no crossing angle, and the harmonic
 * rule would halve R_e for two equal tubes (equal crossed cylinders are
 * exactly a sphere of radius R on a flat, R_e = R, which sqrt(Ra Rb) gives
 * and 1/Ra + 1/Rb does not). Against a flat (one radius INFINITY) the
 * geometric mean diverges: a cylinder's side on a flat is a line contact,
 * outside the point-contact law. We then use the curved body's radius alone
 * (the sphere-on-flat limit), which keeps the force finite and is exact for
 * a capsule's hemispherical end. Two flats have no Hertz contact: R* is
 * INFINITY and the kernel reports a non-finite force.
 */
static inline double hertz_radius(double ra, double rb)
{
  int fa = isfinite(ra), fb = isfinite(rb);
  if (fa && fb)
    return sqrt(ra * rb);
  if (fa)
    return ra;
  if (fb)
    return rb;
  return INFINITY;
}

/*
 * The contact spring's share d_c = u^2 of the overlap under Hertz's law in
 * series with the dent compliance s: u^2 + s K u^3 = d, K = (4/3) E* sqrt(R*).
 * Solving for u = sqrt(d_c) rather than d_c turns the equation into a cubic
 * that is smooth at 0 (d_c^(3/2) has an infinite second derivative there),
 * increasing and convex on u >= 0. Newton's method started from an upper
 * bound of the root then descends monotonically onto it, quadratically near
 * it; the bracket [lo, hi] catches a step spoiled by rounding and bisects
 * instead, and the iteration count is bounded.
 */
static inline double hertz_share_sqrt(double d, double s, double kh)
{
  /* Both u^2 <= d and s K u^3 <= d at the root: the smaller bound is the
   * tighter start. */
  double hi = fmin(sqrt(d), cbrt(d / (s * kh)));
  double lo = 0.0;
  double u = hi;
  for (int it = 0; it < 100; it++) {
    double g = u * u * (1.0 + s * kh * u) - d;
    if (g == 0.0)
      break;
    if (g < 0.0)
      lo = u;
    else
      hi = u;
    double dg = u * (2.0 + 3.0 * s * kh * u);
    double un = dg > 0.0 ? u - g / dg : 0.5 * (lo + hi);
    if (!(un > lo && un < hi))
      un = 0.5 * (lo + hi);
    /* 4 ulps: below that the residual is rounding, and Newton's quadratic
     * convergence means the previous step was already that close. */
    if (fabs(un - u) <= 4.0 * 2.220446049250313e-16 * un) {
      u = un;
      break;
    }
    u = un;
  }
  return u;
}

static inline void normal_elastic(const tubedem_contact_params *p, enum td_normal_law law,
                           const tubedem_contact_input *in, double d, td_normal *r)
{
  double s = dent_compliance(p, in);
  if (law == TD_LAW_LINEAR) {
    double k = 1.0 / (1.0 / p->k_n + s);
    r->force = k * d;
    r->k_eff = k;
    /* F s rather than d - F/k_n: no cancellation when the dents take
     * nearly all of the overlap. */
    r->dent = isinf(s) ? d : r->force * s;
    r->energy = 0.5 * k * d * d;
    return;
  }
  double kh = (4.0 / 3.0) * p->youngs_modulus * sqrt(hertz_radius(in->radius_a, in->radius_b));
  double u;
  if (s == 0.0)
    u = sqrt(d);
  else if (isinf(s))
    u = 0.0; /* a dent spring of stiffness 0 takes everything */
  else if (s > 0.0)
    u = hertz_share_sqrt(d, s, kh);
  else
    u = NAN; /* a NaN or negative dent stiffness: no meaning, reported as such */
  /* rigid bodies: the contact takes the whole overlap, exactly */
  double dc = s == 0.0 ? d : u * u;
  double f = kh * dc * u;
  double kc = 1.5 * kh * u; /* dF/dd_c */
  r->force = f;
  r->k_eff = 1.0 / (1.0 / kc + s);
  r->dent = isinf(s) ? d : d - dc;
  /* Hertz's spring stores the integral of K x^(3/2), (2/5) K d_c^(5/2). */
  r->energy = 0.4 * kh * dc * dc * u + (s > 0.0 && !isinf(s) ? 0.5 * f * f * s : 0.0);
}

/* Ratio of a dent spring's deformation rate to the chain's, k_eff / k_dent. */
static inline double rate_share(double k_eff, double k_dent)
{
  return k_dent > 0.0 ? k_eff / k_dent : 0.0;
}

/*
 * The dent dampers c_dent sit in parallel with the dent springs, so in
 * series with the rest of the chain. Resolving that chain exactly needs the
 * position of its inner nodes as a state, which a stateless contact does not
 * have. We take the split the springs impose (each spring deforms at
 * k_eff / k_i of the overlap rate) and charge each dent damper the power it
 * would then dissipate, c_i (k_eff / k_i)^2 v_n^2: an extra dashpot of that
 * coefficient on v_n. It is >= 0, so it never adds energy; it vanishes for a
 * rigid body (k_i = INFINITY) and with denting off; and it is the exact
 * series result when the dampers are light against the springs, the regime
 * of the paper's radial spring-dampers.
 */
static inline double dent_damping(const tubedem_contact_params *p, const tubedem_contact_input *in,
                           double k_eff)
{
  if (!p->denting)
    return 0.0;
  double ra = rate_share(k_eff, in->k_dent_a), rb = rate_share(k_eff, in->k_dent_b);
  return in->c_dent_a * ra * ra + in->c_dent_b * rb * rb;
}

/* Dashpot coefficient at tangent stiffness k_eff. Reduced mass with
 * INFINITY for a kinematic body (1/INFINITY = 0, leaving the other mass);
 * two kinematic bodies have no dynamics to damp, so no ratio dashpot. */
static inline double dashpot(const tubedem_contact_params *p, const tubedem_contact_input *in,
                      double k_eff)
{
  double inv_m = 1.0 / in->mass_a + 1.0 / in->mass_b;
  double c = 0.0;
  if (inv_m != 0.0)
    c = 2.0 * p->damping_ratio * sqrt(k_eff / inv_m);
  return c + dent_damping(p, in, k_eff);
}

static inline void td_contact_law_one(const tubedem_contact_params *p, enum td_normal_law law,
                        const tubedem_contact_input *in, tubedem_contact_output *out)
{
  /* Every field written here, one by one: a local output copied out as a
   * struct would be read back with 16-byte loads of values just stored 8
   * bytes at a time, which the store buffer cannot forward. */
  double d = in->overlap;
  if (d <= 0.0) { /* apart or touching: no force (NaN goes on, see top) */
    for (int i = 0; i < 3; i++)
      out->force[i] = 0.0;
    out->normal_force = out->tangential_force = out->dent = out->energy = 0.0;
    out->sliding = 0;
    return;
  }
  td_normal el;
  normal_elastic(p, law, in, d, &el);
  const double *n = in->normal;
  double vn = v3_dot(in->rel_vel, n); /* < 0 approaching */
  double fn = el.force - dashpot(p, in, el.k_eff) * vn;
  if (fn < 0.0)
    fn = 0.0;

  double vt[3], force[3] = {0.0, 0.0, 0.0};
  v3_copy(vt, in->rel_vel);
  v3_axpy(vt, -vn, n);
  double w = v3_norm(vt);
  double ft = 0.0;
  int sliding = 0;
  if (w != 0.0) {
    double visc = p->gamma_t * w, cap = p->friction * fn;
    if (visc > cap) {
      ft = cap;
      sliding = 1;
    } else {
      ft = visc;
    }
    v3_axpy(force, -ft / w, vt);
  }
  v3_axpy(force, fn, n);
  for (int i = 0; i < 3; i++)
    out->force[i] = force[i];
  out->normal_force = fn;
  out->tangential_force = ft;
  out->dent = el.dent;
  out->energy = el.energy;
  out->sliding = sliding;
}

#endif
