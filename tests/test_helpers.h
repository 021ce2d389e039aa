/*
 * tests/test_helpers.h - small shared helpers for the cmocka tests.
 *
 * Header-only: every function is static inline, so a test that uses only a
 * few of them compiles warning-free. The helpers are written independently of
 * the library's internal math (src/core/mathx.h), so that a test compares the
 * library against a second implementation rather than against itself.
 *
 * Contents:
 *   - TH_ASSERT_NEAR / TH_ASSERT_REL: tolerance asserts that print both values;
 *   - a fixed-seed LCG (th_rng) with uniform numbers, unit vectors, rotations;
 *   - 3-vectors, quaternions (w, x, y, z), exp/log, rotation matrices, the left
 *     Jacobian of SO(3);
 *   - building a tubedem_joint_input for a given relative rotation and offset,
 *     and applying a rigid motion (pose and velocity field) to it;
 *   - central and one-sided finite differences of a scalar function;
 *   - tube dimensions (Table 1) and fitted parameters (Table 2) of the paper.
 */
#ifndef TUBEDEM_TEST_HELPERS_H
#define TUBEDEM_TEST_HELPERS_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include <tubedem/tubedem.h>

#define TH_PI 3.14159265358979323846
#define TH_DEG (TH_PI / 180.0)
#define TH_EPS 2.220446049250313e-16

/* ------------------------------------------------------------------------ */
/* Asserts                                                                   */
/* ------------------------------------------------------------------------ */

/* |a - b| <= tol (absolute). NaN fails. */
#define TH_ASSERT_NEAR(a, b, tol)                                                          \
  do {                                                                                     \
    double th_a_ = (a), th_b_ = (b), th_t_ = (tol);                                        \
    if (!(fabs(th_a_ - th_b_) <= th_t_))                                                   \
      fail_msg("%s:%d: %s = %.17g vs %s = %.17g: |diff| = %.3g > tol %.3g", __FILE__,      \
               __LINE__, #a, th_a_, #b, th_b_, fabs(th_a_ - th_b_), th_t_);                \
  } while (0)

/* |a - b| <= rel * |b| (relative to the expected value b). NaN fails. */
#define TH_ASSERT_REL(a, b, rel)                                                           \
  do {                                                                                     \
    double th_a_ = (a), th_b_ = (b), th_r_ = (rel);                                        \
    if (!(fabs(th_a_ - th_b_) <= th_r_ * fabs(th_b_)))                                     \
      fail_msg("%s:%d: %s = %.17g vs %s = %.17g: rel diff = %.3g > tol %.3g", __FILE__,    \
               __LINE__, #a, th_a_, #b, th_b_, fabs(th_a_ - th_b_) / fabs(th_b_), th_r_);  \
  } while (0)

/* a <= b */
#define TH_ASSERT_LE(a, b)                                                                 \
  do {                                                                                     \
    double th_a_ = (a), th_b_ = (b);                                                       \
    if (!(th_a_ <= th_b_))                                                                 \
      fail_msg("%s:%d: expected %s = %.17g <= %s = %.17g", __FILE__, __LINE__, #a, th_a_,  \
               #b, th_b_);                                                                 \
  } while (0)

#define TH_ASSERT_OK(expr)                                                                 \
  do {                                                                                     \
    tubedem_status th_s_ = (expr);                                                         \
    if (th_s_ != TUBEDEM_OK)                                                               \
      fail_msg("%s:%d: %s returned %d (%s)", __FILE__, __LINE__, #expr, (int)th_s_,        \
               tubedem_status_string(th_s_));                                              \
  } while (0)

/* ------------------------------------------------------------------------ */
/* Fixed-seed random numbers (Knuth's MMIX LCG, top 53 bits)                 */
/* ------------------------------------------------------------------------ */

typedef struct th_rng {
  uint64_t s;
} th_rng;

static inline th_rng th_rng_make(uint64_t seed)
{
  th_rng r;
  r.s = seed * 2862933555777941757ull + 3037000493ull;
  return r;
}

/* uniform in [0, 1) */
static inline double th_rand(th_rng *r)
{
  r->s = r->s * 6364136223846793005ull + 1442695040888963407ull;
  return (double)(r->s >> 11) * (1.0 / 9007199254740992.0);
}

static inline double th_uniform(th_rng *r, double lo, double hi)
{
  return lo + (hi - lo) * th_rand(r);
}

/* ------------------------------------------------------------------------ */
/* 3-vectors                                                                 */
/* ------------------------------------------------------------------------ */

static inline void th_v3_set(double *r, double x, double y, double z)
{
  r[0] = x;
  r[1] = y;
  r[2] = z;
}
static inline void th_v3_copy(double *r, const double *a) { th_v3_set(r, a[0], a[1], a[2]); }
static inline double th_dot(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline double th_norm(const double *a) { return sqrt(th_dot(a, a)); }
static inline void th_add(double *r, const double *a, const double *b)
{
  th_v3_set(r, a[0] + b[0], a[1] + b[1], a[2] + b[2]);
}
static inline void th_sub(double *r, const double *a, const double *b)
{
  th_v3_set(r, a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}
static inline void th_scale(double *r, const double *a, double s)
{
  th_v3_set(r, s * a[0], s * a[1], s * a[2]);
}
/* r += s a */
static inline void th_axpy(double *r, double s, const double *a)
{
  th_v3_set(r, r[0] + s * a[0], r[1] + s * a[1], r[2] + s * a[2]);
}
static inline void th_cross(double *r, const double *a, const double *b)
{
  double x = a[1] * b[2] - a[2] * b[1];
  double y = a[2] * b[0] - a[0] * b[2];
  double z = a[0] * b[1] - a[1] * b[0];
  th_v3_set(r, x, y, z);
}
/* |a - b| */
static inline double th_dist(const double *a, const double *b)
{
  double d[3];
  th_sub(d, a, b);
  return th_norm(d);
}

/* ------------------------------------------------------------------------ */
/* Quaternions (w, x, y, z), unit, body to world                            */
/* ------------------------------------------------------------------------ */

static inline void th_q_set(double *q, double w, double x, double y, double z)
{
  q[0] = w;
  q[1] = x;
  q[2] = y;
  q[3] = z;
}
static inline void th_q_copy(double *r, const double *q) { th_q_set(r, q[0], q[1], q[2], q[3]); }
static inline void th_q_identity(double *q) { th_q_set(q, 1, 0, 0, 0); }
static inline void th_q_conj(double *r, const double *q) { th_q_set(r, q[0], -q[1], -q[2], -q[3]); }

/* r = a b (Hamilton) */
static inline void th_q_mul(double *r, const double *a, const double *b)
{
  double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  double y = a[0] * b[2] + a[2] * b[0] + a[3] * b[1] - a[1] * b[3];
  double z = a[0] * b[3] + a[3] * b[0] + a[1] * b[2] - a[2] * b[1];
  th_q_set(r, w, x, y, z);
}

/* Exp: the unit quaternion of rotation vector v (angle |v| about v/|v|). */
static inline void th_q_from_rotvec(double *q, const double *v)
{
  double a = th_norm(v);
  if (a == 0) {
    th_q_identity(q);
    return;
  }
  double s = sin(0.5 * a) / a;
  th_q_set(q, cos(0.5 * a), s * v[0], s * v[1], s * v[2]);
}

/* Log: the rotation vector of a unit quaternion, short way (|v| <= pi). */
static inline void th_q_to_rotvec(double *v, const double *q)
{
  double w = q[0], x = q[1], y = q[2], z = q[3];
  if (w < 0) {
    w = -w;
    x = -x;
    y = -y;
    z = -z;
  }
  double s = sqrt(x * x + y * y + z * z);
  double k = s > 0 ? 2.0 * atan2(s, w) / s : 2.0;
  th_v3_set(v, k * x, k * y, k * z);
}

/* Row-major rotation matrix (body to world). */
static inline void th_q_to_mat(double *m, const double *q)
{
  double w = q[0], x = q[1], y = q[2], z = q[3];
  m[0] = 1 - 2 * (y * y + z * z);
  m[1] = 2 * (x * y - w * z);
  m[2] = 2 * (x * z + w * y);
  m[3] = 2 * (x * y + w * z);
  m[4] = 1 - 2 * (x * x + z * z);
  m[5] = 2 * (y * z - w * x);
  m[6] = 2 * (x * z - w * y);
  m[7] = 2 * (y * z + w * x);
  m[8] = 1 - 2 * (x * x + y * y);
}

static inline void th_m3_mul_v(double *r, const double *m, const double *v)
{
  double x = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
  double y = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
  double z = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
  th_v3_set(r, x, y, z);
}
static inline void th_m3t_mul_v(double *r, const double *m, const double *v)
{
  double x = m[0] * v[0] + m[3] * v[1] + m[6] * v[2];
  double y = m[1] * v[0] + m[4] * v[1] + m[7] * v[2];
  double z = m[2] * v[0] + m[5] * v[1] + m[8] * v[2];
  th_v3_set(r, x, y, z);
}

/* r = R(q) v (body to world), r = R(q)^T v (world to body) */
static inline void th_q_rotate(double *r, const double *q, const double *v)
{
  double m[9];
  th_q_to_mat(m, q);
  th_m3_mul_v(r, m, v);
}
static inline void th_q_unrotate(double *r, const double *q, const double *v)
{
  double m[9];
  th_q_to_mat(m, q);
  th_m3t_mul_v(r, m, v);
}

/* q <- Exp(dtheta) q: q turned by the small world-frame rotation vector dtheta */
static inline void th_q_turn_world(double *q, const double *dtheta)
{
  double e[4], r[4];
  th_q_from_rotvec(e, dtheta);
  th_q_mul(r, e, q);
  th_q_copy(q, r);
}

/*
 * Left Jacobian of SO(3), row-major: Exp(phi + d) = Exp(J_l(phi) d) Exp(phi) to
 * first order; J_l = I + (1 - cos a)/a^2 K + (a - sin a)/a^3 K^2, K = [phi]x.
 * Used to give body B the world angular velocity R_a J_l(phi) dphi/dt of a
 * prescribed relative rotation phi(t) (A at rest).
 */
static inline void th_left_jacobian(double *j, const double *phi)
{
  double a2 = th_dot(phi, phi), a = sqrt(a2);
  double c1, c2;
  if (a < 1e-4) { /* series: errors below a^4/720 ~ 1e-19 */
    c1 = 0.5 - a2 / 24.0;
    c2 = 1.0 / 6.0 - a2 / 120.0;
  } else {
    c1 = (1.0 - cos(a)) / a2;
    c2 = (a - sin(a)) / (a2 * a);
  }
  double k[9] = {0, -phi[2], phi[1], phi[2], 0, -phi[0], -phi[1], phi[0], 0};
  double k2[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      k2[3 * r + c] = k[3 * r] * k[c] + k[3 * r + 1] * k[3 + c] + k[3 * r + 2] * k[6 + c];
  for (int i = 0; i < 9; i++)
    j[i] = (i % 4 == 0 ? 1.0 : 0.0) + c1 * k[i] + c2 * k2[i];
}

/* ------------------------------------------------------------------------ */
/* Random directions and rotations                                           */
/* ------------------------------------------------------------------------ */

static inline void th_random_unit(th_rng *r, double *u)
{
  double z = th_uniform(r, -1, 1), p = th_uniform(r, 0, 2 * TH_PI);
  double s = sqrt(1 - z * z);
  th_v3_set(u, s * cos(p), s * sin(p), z);
}

/* A uniformly distributed rotation (Shoemake's method). */
static inline void th_random_rotation(th_rng *r, double *q)
{
  double u1 = th_rand(r), u2 = th_rand(r), u3 = th_rand(r);
  double a = sqrt(1 - u1), b = sqrt(u1);
  th_q_set(q, a * sin(2 * TH_PI * u2), a * cos(2 * TH_PI * u2), b * sin(2 * TH_PI * u3),
           b * cos(2 * TH_PI * u3));
}

/* A rotation vector with a random direction and angle uniform in [0, max_angle]. */
static inline void th_random_rotvec(th_rng *r, double max_angle, double *v)
{
  double u[3];
  th_random_unit(r, u);
  th_scale(v, u, th_uniform(r, 0, max_angle));
}

static inline void th_random_vec(th_rng *r, double mag, double *v)
{
  th_v3_set(v, th_uniform(r, -mag, mag), th_uniform(r, -mag, mag), th_uniform(r, -mag, mag));
}

/* ------------------------------------------------------------------------ */
/* Joint inputs                                                              */
/* ------------------------------------------------------------------------ */

/*
 * A joint at rest: disk A at pos_a with orientation q_a; disk B turned by the
 * relative rotation phi (A's body frame: q_b = q_a Exp(phi)) and displaced
 * by u_body (A's body frame: pos_b = pos_a + R_a u_body). u_body may be NULL
 * (coincident disk centres). All velocities zero.
 */
static inline void th_joint_input(tubedem_joint_input *in, const double *q_a, const double *pos_a,
                                  const double *phi, const double *u_body)
{
  double e[4], u[3] = {0, 0, 0};
  memset(in, 0, sizeof *in);
  th_q_copy(in->rot_a, q_a);
  th_v3_copy(in->pos_a, pos_a);
  th_q_from_rotvec(e, phi);
  th_q_mul(in->rot_b, q_a, e);
  if (u_body)
    th_q_rotate(u, q_a, u_body);
  th_add(in->pos_b, pos_a, u);
}

/* A joint with A at the origin, identity orientation, disks coincident. */
static inline void th_joint_input_simple(tubedem_joint_input *in, const double *phi)
{
  double q[4], o[3] = {0, 0, 0};
  th_q_identity(q);
  th_joint_input(in, q, o, phi, NULL);
}

/* Set the velocities of both disks to the rigid velocity field
 * v(x) = v0 + omega x x (about the world origin), omega on both. */
static inline void th_joint_rigid_velocity(tubedem_joint_input *in, const double *v0,
                                           const double *omega)
{
  double w[3];
  th_cross(w, omega, in->pos_a);
  th_add(in->vel_a, v0, w);
  th_cross(w, omega, in->pos_b);
  th_add(in->vel_b, v0, w);
  th_v3_copy(in->omega_a, omega);
  th_v3_copy(in->omega_b, omega);
}

/* Move the whole joint rigidly: x -> Q x + T, q -> Q q, and velocities and
 * angular velocities rotated by Q (the time derivative of the moved state). */
static inline void th_joint_rigid_transform(tubedem_joint_input *out, const tubedem_joint_input *in,
                                            const double *q_world, const double *t)
{
  double tmp[4];
  *out = *in;
  th_q_rotate(out->pos_a, q_world, in->pos_a);
  th_axpy(out->pos_a, 1.0, t);
  th_q_rotate(out->pos_b, q_world, in->pos_b);
  th_axpy(out->pos_b, 1.0, t);
  th_q_mul(tmp, q_world, in->rot_a);
  th_q_copy(out->rot_a, tmp);
  th_q_mul(tmp, q_world, in->rot_b);
  th_q_copy(out->rot_b, tmp);
  th_q_rotate(out->vel_a, q_world, in->vel_a);
  th_q_rotate(out->vel_b, q_world, in->vel_b);
  th_q_rotate(out->omega_a, q_world, in->omega_a);
  th_q_rotate(out->omega_b, q_world, in->omega_b);
}

/* ------------------------------------------------------------------------ */
/* Finite differences                                                        */
/* ------------------------------------------------------------------------ */

typedef double (*th_scalar_fn)(double x, void *ctx);

/* (f(x + h) - f(x - h)) / 2h: truncation h^2 f'''/6, round-off ~ eps |f| / h */
static inline double th_fd_central(th_scalar_fn f, void *ctx, double x, double h)
{
  return (f(x + h, ctx) - f(x - h, ctx)) / (2.0 * h);
}

/* (f(x + h) - f(x)) / h for h > 0 (forward) or h < 0 (backward):
 * truncation |h| f''/2, round-off ~ 2 eps |f| / |h| */
static inline double th_fd_one_sided(th_scalar_fn f, void *ctx, double x, double h)
{
  return (f(x + h, ctx) - f(x, ctx)) / h;
}

/* ------------------------------------------------------------------------ */
/* Laws, defs and the paper's tables                                         */
/* ------------------------------------------------------------------------ */

/* Create a law or fail the test. */
static inline tubedem_joint_law *th_law_make(const tubedem_joint_law_type *type, const void *params)
{
  tubedem_joint_law *law = NULL;
  tubedem_error err;
  tubedem_status s = tubedem_joint_law_create(type, params, NULL, &law, &err);
  if (s != TUBEDEM_OK)
    fail_msg("tubedem_joint_law_create(%s): %s", type ? type->name : "NULL", err.message);
  return law;
}

/* The linear contact model with default parameters, or fail the test. */
static inline tubedem_contact_model *th_contact_linear_default(void)
{
  tubedem_contact_params cp;
  tubedem_contact_model *cm = NULL;
  tubedem_error err;
  if (tubedem_contact_params_init(&cp, sizeof cp) != TUBEDEM_OK)
    fail_msg("tubedem_contact_params_init failed");
  if (tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &cm, &err) !=
      TUBEDEM_OK)
    fail_msg("linear contact model with default parameters: %s", err.message);
  return cm;
}

static inline tubedem_bending_params th_params_default(void)
{
  tubedem_bending_params p;
  if (tubedem_bending_params_init(&p, sizeof p) != TUBEDEM_OK)
    fail_msg("tubedem_bending_params_init failed");
  return p;
}

/* A joint def for a tube of outer diameter D, wall t, segment length S. */
static inline tubedem_joint_def th_def_tube(double D, double t, double S, int n_springs)
{
  tubedem_joint_def d;
  if (tubedem_joint_def_init(&d, sizeof d) != TUBEDEM_OK)
    fail_msg("tubedem_joint_def_init failed");
  d.outer_radius = 0.5 * D;
  d.wall = t;
  d.segment_length = S;
  d.n_springs = n_springs;
  return d;
}

/*
 * Table 1 tubes and Table 2 fitted parameters (model.md), seven segments, 20
 * springs, S = span / 7. Angles as in the paper, in degrees; b and b2 as
 * printed (b in rad/rad, b2 in rad: the library's reading).
 */
typedef struct th_table2 {
  const char *label;
  double D, t, span;               /* m */
  double kb, p_ov, theta_b_deg, b; /* N/m, 1/m^2, deg, - */
  double theta_b2_deg, b2;         /* deg, rad */
} th_table2;

enum { TH_TABLE2_COUNT = 10 };

static inline const th_table2 *th_table2_sets(void)
{
  static const th_table2 sets[TH_TABLE2_COUNT] = {
      {"Cu L=200 D/t=12.9", 8.24e-3, 0.64e-3, 0.2, 0.945e6, 0.0029, 1.21, 112.4, 2.13, 0.0176},
      {"Cu L=200 D/t=13.4", 10.16e-3, 0.76e-3, 0.2, 1.34e6, 0.0025, 1.22, 117.9, 1.97, 0.0143},
      {"Cu L=200 D/t=17.4", 15.05e-3, 0.86e-3, 0.2, 1.592e6, 0.0024, 1.22, 144.3, 2.05, 0.0130},
      {"Cu L=300 D/t=12.9", 8.24e-3, 0.64e-3, 0.3, 0.666e6, 0.0031, 2.64, 82.4, 3.31, 0.0166},
      {"Cu L=300 D/t=13.4", 10.16e-3, 0.76e-3, 0.3, 1.20e6, 0.0022, 1.53, 123.8, 2.87, 0.0151},
      {"Cu L=300 D/t=17.4", 15.05e-3, 0.86e-3, 0.3, 1.34e6, 0.0023, 1.23, 144.8, 2.73, 0.0132},
      {"PVC L=200 D/t=10.7", 16e-3, 1.49e-3, 0.2, 0.242e6, 0.0032, 0.55, 107.3, 1.06, 0.0320},
      {"PVC L=200 D/t=12.3", 20e-3, 1.62e-3, 0.2, 0.295e6, 0.0028, 0.49, 119.8, 0.98, 0.0249},
      {"PVC L=300 D/t=10.7", 16e-3, 1.49e-3, 0.3, 0.241e6, 0.0031, 0.65, 123.8, 0.97, 0.0339},
      {"PVC L=300 D/t=12.3", 20e-3, 1.62e-3, 0.3, 0.249e6, 0.0030, 0.85, 130.4, 1.02, 0.0294},
  };
  return sets;
}

static inline tubedem_bending_params th_table2_params(const th_table2 *s)
{
  tubedem_bending_params p = th_params_default();
  p.kb = s->kb;
  p.p_ov = s->p_ov;
  p.theta_b = s->theta_b_deg * TH_DEG;
  p.b = s->b;
  p.theta_b2 = s->theta_b2_deg * TH_DEG;
  p.b2 = s->b2;
  return p;
}

static inline tubedem_joint_def th_table2_def(const th_table2 *s, int n_springs)
{
  return th_def_tube(s->D, s->t, s->span / 7.0, n_springs);
}

/* Evaluate one joint or fail the test. */
static inline tubedem_joint_output th_eval1(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                            const tubedem_joint_input *in, const void *state_in,
                                            void *state_out)
{
  tubedem_joint_output out;
  tubedem_status s = tubedem_joint_evaluate(law, def, 1, in, state_in, state_out, &out);
  if (s != TUBEDEM_OK)
    fail_msg("tubedem_joint_evaluate: %s", tubedem_status_string(s));
  return out;
}

/*
 * A tube of n segments of length S bent into a circular arc in the x-z
 * plane: segment i tilted by (i - (n - 1)/2) step about y, so consecutive
 * segments meet at their disks with a relative angle `step`; at rest.
 */
static inline void th_arc_states(tubedem_body_state *s, int n, double S, double step)
{
  double x = 0, z = 0;
  for (int i = 0; i < n; i++) {
    double a = (i - 0.5 * (n - 1)) * step;
    double h = 0.5 * (0.5 * TH_PI - a); /* body z along (cos a, 0, sin a) */
    memset(&s[i], 0, sizeof s[i]);
    th_q_set(s[i].rot, cos(h), 0, sin(h), 0);
    s[i].pos[0] = x + 0.5 * S * cos(a);
    s[i].pos[2] = z + 0.5 * S * sin(a);
    x += S * cos(a);
    z += S * sin(a);
  }
}

#endif /* TUBEDEM_TEST_HELPERS_H */
