/* Internal 3-vector and quaternion helpers. Quaternions are (w, x, y, z). */
#ifndef TUBEDEM_MATHX_H
#define TUBEDEM_MATHX_H

#include <math.h>

#define TD_PI 3.14159265358979323846

/* fmax and fmin as C99 defines them (NaN loses to a number), inline: without
 * -ffinite-math-only GCC calls libm for them. Of two equal values (+0 and
 * -0) the second, as glibc's x86-64 fmax and fmin (maxsd, minsd) give. */
static inline double td_fmax(double a, double b) { return a > b || isnan(b) ? a : b; }
static inline double td_fmin(double a, double b) { return a < b || isnan(b) ? a : b; }
static inline void v3_set(double *r, double x, double y, double z) { r[0] = x; r[1] = y; r[2] = z; }
static inline void v3_copy(double *r, const double *a) { r[0] = a[0]; r[1] = a[1]; r[2] = a[2]; }
static inline double v3_dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double v3_norm(const double *a) { return sqrt(v3_dot(a, a)); }
static inline void v3_add(double *r, const double *a, const double *b)
{
  r[0] = a[0] + b[0]; r[1] = a[1] + b[1]; r[2] = a[2] + b[2];
}
static inline void v3_sub(double *r, const double *a, const double *b)
{
  r[0] = a[0] - b[0]; r[1] = a[1] - b[1]; r[2] = a[2] - b[2];
}
static inline void v3_scale(double *r, const double *a, double s) { r[0] = a[0] * s; r[1] = a[1] * s; r[2] = a[2] * s; }
/* r += s * a */
static inline void v3_axpy(double *r, double s, const double *a) { r[0] += s * a[0]; r[1] += s * a[1]; r[2] += s * a[2]; }
static inline void v3_cross(double *r, const double *a, const double *b)
{
  double x = a[1] * b[2] - a[2] * b[1];
  double y = a[2] * b[0] - a[0] * b[2];
  double z = a[0] * b[1] - a[1] * b[0];
  r[0] = x; r[1] = y; r[2] = z;
}
static inline int v3_finite(const double *a) { return isfinite(a[0]) && isfinite(a[1]) && isfinite(a[2]); }

/* r = a * b (Hamilton product) */
static inline void q_mul(double *r, const double *a, const double *b)
{
  double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  r[0] = w; r[1] = x; r[2] = y; r[3] = z;
}
static inline void q_conj(double *r, const double *a) { r[0] = a[0]; r[1] = -a[1]; r[2] = -a[2]; r[3] = -a[3]; }
static inline double q_norm(const double *q) { return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]); }
static inline void q_normalize(double *q)
{
  double n = q_norm(q);
  double inv = 1.0 / n;
  q[0] *= inv; q[1] *= inv; q[2] *= inv; q[3] *= inv;
}

/* Normalise a quaternion that is unit up to accumulated round-off (the
 * integrator's orientation after one step). With e = |q|^2 - 1,
 * 1/sqrt(1 + e) = 1 - e/2 + 3 e^2/8 - ...; for |e| < 1e-6 the first omitted
 * term is below 3.2e-19, far under round-off, and the series replaces a
 * sqrt and a division. Anything further from unit takes the exact path. */
static inline void q_normalize_near_unit(double *q)
{
  double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  double e = n2 - 1.0; /* exact near 1 (Sterbenz) */
  double inv = fabs(e) < 1e-6 ? 1.0 - e * (0.5 - 0.375 * e) : 1.0 / sqrt(n2);
  q[0] *= inv; q[1] *= inv; q[2] *= inv; q[3] *= inv;
}

/* Row-major rotation matrix of a unit quaternion (body to world). */
static inline void q_to_mat(double *m, const double *q)
{
  double w = q[0], x = q[1], y = q[2], z = q[3];
  m[0] = 1 - 2 * (y * y + z * z); m[1] = 2 * (x * y - w * z);     m[2] = 2 * (x * z + w * y);
  m[3] = 2 * (x * y + w * z);     m[4] = 1 - 2 * (x * x + z * z); m[5] = 2 * (y * z - w * x);
  m[6] = 2 * (x * z - w * y);     m[7] = 2 * (y * z + w * x);     m[8] = 1 - 2 * (x * x + y * y);
}
static inline void m3_mul_v(double *r, const double *m, const double *v)
{
  double x = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
  double y = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
  double z = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
  r[0] = x; r[1] = y; r[2] = z;
}
static inline void m3t_mul_v(double *r, const double *m, const double *v)
{
  double x = m[0] * v[0] + m[3] * v[1] + m[6] * v[2];
  double y = m[1] * v[0] + m[4] * v[1] + m[7] * v[2];
  double z = m[2] * v[0] + m[5] * v[1] + m[8] * v[2];
  r[0] = x; r[1] = y; r[2] = z;
}
static inline void m3_mul(double *r, const double *a, const double *b)
{
  double t[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      t[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  for (int k = 0; k < 9; k++) r[k] = t[k];
}
/* Rotate v by unit quaternion q: r = q v q^* */
static inline void q_rotate(double *r, const double *q, const double *v)
{
  double m[9];
  q_to_mat(m, q);
  m3_mul_v(r, m, v);
}

/* atan(u) / u for u^2 = u2 < 0.09: its alternating series to u^30 by
 * Estrin's scheme (depth 4). */
static inline double td_atan_ratio_mid(double u2)
{
  const double u4 = u2 * u2, u8 = u4 * u4, u16 = u8 * u8;
  const double p0 = 1.0 - u2 * (1.0 / 3.0), p1 = 1.0 / 5.0 - u2 * (1.0 / 7.0);
  const double p2 = 1.0 / 9.0 - u2 * (1.0 / 11.0), p3 = 1.0 / 13.0 - u2 * (1.0 / 15.0);
  const double p4 = 1.0 / 17.0 - u2 * (1.0 / 19.0), p5 = 1.0 / 21.0 - u2 * (1.0 / 23.0);
  const double p6 = 1.0 / 25.0 - u2 * (1.0 / 27.0), p7 = 1.0 / 29.0 - u2 * (1.0 / 31.0);
  return ((p0 + u4 * p1) + u8 * (p2 + u4 * p3)) + u16 * ((p4 + u4 * p5) + u8 * (p6 + u4 * p7));
}

/* Rotation vector of a unit quaternion, taking the short way (|phi| <= pi). */
static inline void q_log(double *phi, const double *q)
{
  double w = q[0], x = q[1], y = q[2], z = q[3];
  if (w < 0) { w = -w; x = -x; y = -y; z = -z; }
  double s2 = x * x + y * y + z * z;
  /* k = 2 atan2(s, w) / s. For s < 0.05 w (angles below 0.1 rad, most
   * joints and every step's rotation) the series of atan(u)/u in u^2 =
   * s^2/w^2, to u^14: the first omitted term is below 1e-21, so it is exact
   * to round-off, keeps full relative precision for tiny rotations, and
   * costs one division instead of atan2. */
  double k;
  if (s2 < 2.5e-3 * w * w) {
    double iw = 1.0 / w, u2 = s2 * iw * iw;
    /* Estrin's scheme: the same degree-7 polynomial in u2, evaluated as a
     * tree of depth 3 instead of Horner's chain of 7 multiply-adds (this
     * sits on every joint's critical path). */
    double u4 = u2 * u2, u8 = u4 * u4;
    double p01 = 1.0 - u2 * (1.0 / 3.0), p23 = 1.0 / 5.0 - u2 * (1.0 / 7.0);
    double p45 = 1.0 / 9.0 - u2 * (1.0 / 11.0), p67 = 1.0 / 13.0 - u2 * (1.0 / 15.0);
    k = 2.0 * iw * ((p01 + u4 * p23) + u8 * (p45 + u4 * p67));
  } else if (s2 < 0.09 * w * w) {
    /* to 0.58 rad (a joint after the buckle of a bending test, for most of
     * its curve): the same series to u^30, the first omitted term below
     * 6e-19 */
    k = 2.0 * (1.0 / w) * td_atan_ratio_mid(s2 * (1.0 / w) * (1.0 / w));
  } else {
    double s = sqrt(s2);
    k = 2.0 * atan2(s, w) / s;
  }
  phi[0] = k * x; phi[1] = k * y; phi[2] = k * z;
}

/* sin and cos of |x| < 0.5 by their Taylor series, nested (Horner). */
static inline void td_sincos_mid(double x, double *s, double *c)
{
  const double x2 = x * x;
  *s = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0) * (1.0 - x2 * (1.0 / 110.0) * (1.0 - x2 * (1.0 / 156.0) * (1.0 - x2 * (1.0 / 210.0))))))));
  *c = 1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0) * (1.0 - x2 * (1.0 / 90.0) * (1.0 - x2 * (1.0 / 132.0) * (1.0 - x2 * (1.0 / 182.0) * (1.0 - x2 * (1.0 / 240.0))))))));
}

/* sin and cos of x. Below |x| = 0.1 (bending angles, one step's rotation)
 * Taylor series whose first omitted terms are below 1e-22 relative: exact
 * to round-off and several times cheaper than the library's; below 0.5
 * longer ones (td_sincos_mid); beyond, the library's. */
static inline void td_sincos(double x, double *s, double *c)
{
  if (fabs(x) < 0.01) {
    /* the usual joint half-angle: with x^2 < 1e-4 the first omitted terms
     * (x^8/9! of sin, x^8/8! of cos, relative) are below 3e-21 */
    double x2 = x * x;
    *s = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0))));
    *c = 1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0)));
  } else if (fabs(x) < 0.1) {
    double x2 = x * x;
    *s = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0) * (1.0 - x2 * (1.0 / 110.0) * (1.0 - x2 * (1.0 / 156.0)))))));
    *c = 1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0) * (1.0 - x2 * (1.0 / 90.0) * (1.0 - x2 * (1.0 / 132.0) * (1.0 - x2 * (1.0 / 182.0)))))));
  } else if (fabs(x) < 0.5) {
    /* joints bent by up to 1 rad (after a buckle): to x^15 and x^16, the
     * first omitted terms below 5e-20 relative */
    td_sincos_mid(x, s, c);
  } else {
    *s = sin(x);
    *c = cos(x);
  }
}

/* Unit quaternion of a rotation by angle a = sqrt(a2): (c, s * axis * a),
 * i.e. c = cos(a/2) and s = sin(a/2) / a. */
static inline void q_exp_coeffs(double a2, double *s_out, double *c_out)
{
  double s, c;
  if (a2 < 1e-8) {
    /* a < 1e-4, one step's rotation of a body turning below 100 rad/s at
     * dt = 1e-6 s: with h2 = a^2/4 < 2.5e-9 the first omitted terms,
     * h2^2/120 of sin and h2^2/24 of cos, are below 3e-19 relative, so the
     * first-order series are exact to round-off */
    double h2 = 0.25 * a2;
    s = 0.5 * (1.0 - h2 * (1.0 / 6.0));
    c = 1.0 - 0.5 * h2;
  } else if (a2 < 1e-4) {
    /* a < 0.01, the usual size of one step's rotation: Taylor series whose
     * first omitted terms are below 1e-23, i.e. exact to round-off, and much
     * cheaper than sin and cos */
    double h2 = 0.25 * a2;
    s = 0.5 * (1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0))));
    c = 1.0 - 0.5 * h2 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0) * (1.0 - h2 * (1.0 / 56.0))));
  } else {
    double a = sqrt(a2), h = 0.5 * a;
    s = sin(h) / a;
    c = cos(h);
  }
  *s_out = s;
  *c_out = c;
}

/* Unit quaternion of rotation vector phi. */
static inline void q_exp(double *q, const double *phi)
{
  double s, c;
  q_exp_coeffs(v3_dot(phi, phi), &s, &c);
  q[0] = c; q[1] = s * phi[0]; q[2] = s * phi[1]; q[3] = s * phi[2];
}

#endif
