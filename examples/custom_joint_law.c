/*
 * custom_joint_law.c - a joint law written by a user, against the installed
 * headers only.
 *
 * A "stiffening" elastic bending law with a cubic term and a linear damper:
 *
 *   m = (k1 + k3 alpha^2) beta + c dbeta/dt,   alpha = |beta|
 *
 * Its elastic part derives from the energy E = k1 alpha^2 / 2 + k3 alpha^4 / 4
 * (dE/dbeta = (k1 + k3 alpha^2) beta), so with c = 0 it does no net work
 * around any closed path; the damper's power -c |dbeta/dt|^2 is never
 * positive. The law keeps no state. tests/test_law_conformance.c puts it
 * through the same checks as the built-in laws by including this file with
 * TUBEDEM_CUSTOM_LAW_NO_MAIN defined.
 *
 * Run: ./custom_joint_law  (prints the moment at a few bending angles; exit
 * status 0 on success, 1 with a message on any failure).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <tubedem/tubedem.h>

/* The law's own parameter block; the library copies it at creation. */
typedef struct custom_law_params {
  size_t struct_size; /* sizeof(custom_law_params) */
  double k1;          /* linear bending stiffness, N m/rad, >= 0 */
  double k3;          /* cubic stiffening, N m/rad^3, >= 0 */
  double c;           /* bending damper, N m s/rad, >= 0 */
} custom_law_params;

const tubedem_joint_law_type *custom_law_type(void);
int custom_law_params_init(custom_law_params *p, size_t struct_size);

/* Defaults of the order of a copper tube's joint (Table 2 gives
 * kb N r^2 / 2 of about 160 N m/rad), stiffening by 50 % at 0.1 rad. */
int custom_law_params_init(custom_law_params *p, size_t struct_size)
{
  if (!p || struct_size < sizeof *p)
    return -1;
  memset(p, 0, sizeof *p);
  p->struct_size = sizeof *p;
  p->k1 = 160.0;
  p->k3 = 8000.0;
  p->c = 0.0;
  return 0;
}

static tubedem_status check_coef(tubedem_error *err, const char *name, double v, const char *unit)
{
  if (!isfinite(v) || v < 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "custom law: %s = %g %s: expected a finite value >= 0", name, v, unit);
  return TUBEDEM_OK;
}

static tubedem_status custom_check(const void *params, const tubedem_joint_def *def,
                                   tubedem_error *err)
{
  const custom_law_params *p = params;
  tubedem_status s;
  if (!p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "custom law: params is NULL");
  if (p->struct_size < sizeof *p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "custom law: params struct_size = %zu: expected >= %zu",
                             p->struct_size, sizeof *p);
  if ((s = check_coef(err, "k1", p->k1, "N m/rad")) != TUBEDEM_OK ||
      (s = check_coef(err, "k3", p->k3, "N m/rad^3")) != TUBEDEM_OK ||
      (s = check_coef(err, "c", p->c, "N m s/rad")) != TUBEDEM_OK)
    return s;
  /* The law has no springs of its own: any valid def will do. */
  if (def && (s = tubedem_joint_def_check(def, err)) != TUBEDEM_OK)
    return s;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

static void custom_evaluate(const void *params, const tubedem_joint_def *def, size_t count,
                            const tubedem_joint_kinematics *kin, const void *state_in,
                            void *state_out, tubedem_joint_output *out)
{
  const custom_law_params *p = params;
  (void)state_in;
  (void)state_out;
  for (size_t i = 0; i < count; i++) {
    const tubedem_joint_kinematics *k = &kin[i];
    double a = k->alpha;
    double stiff = p->k1 + p->k3 * a * a;
    double m[3] = {stiff * k->bend[0] + p->c * k->bend_rate[0],
                   stiff * k->bend[1] + p->c * k->bend_rate[1], 0.0};
    tubedem_joint_apply_moment(k, m, &out[i]);
    out[i].alpha = a;
    out[i].theta = 0.5 * a;
    out[i].d_max = 2.0 * def->outer_radius * sin(0.5 * a); /* Eq. 2 */
    out[i].energy += 0.5 * p->k1 * a * a + 0.25 * p->k3 * a * a * a * a;
  }
}

/* The tangent stiffness along beta is k1 + 3 k3 alpha^2 (across it k1 +
 * k3 alpha^2), largest at alpha = pi, the most a rotation vector reaches. */
static void custom_bound(const void *params, const tubedem_joint_def *def, double *k_rot,
                         double *c_rot)
{
  const custom_law_params *p = params;
  const double pi = 3.14159265358979323846;
  (void)def;
  *k_rot = p->k1 + 3.0 * p->k3 * pi * pi;
  *c_rot = p->c;
}

static const tubedem_joint_law_type custom_type = {
    .struct_size = sizeof(tubedem_joint_law_type),
    .abi_version = TUBEDEM_JOINT_LAW_ABI,
    .name = "stiffening",
    .params_size = sizeof(custom_law_params),
    .state_size = 0,
    .check = custom_check,
    .init_state = NULL,
    .evaluate = custom_evaluate,
    .destroy = NULL,
    .stiffness_bound = custom_bound,
    .springs = NULL,
};

const tubedem_joint_law_type *custom_law_type(void) { return &custom_type; }

#ifndef TUBEDEM_CUSTOM_LAW_NO_MAIN

/* A joint with A at rest at the origin and B bent about body x by alpha. */
static void bent_joint(tubedem_joint_input *in, double alpha)
{
  memset(in, 0, sizeof *in);
  in->rot_a[0] = 1.0;
  in->rot_b[0] = cos(0.5 * alpha);
  in->rot_b[1] = sin(0.5 * alpha);
}

int main(void)
{
  custom_law_params params;
  tubedem_joint_def def;
  tubedem_joint_law *law = NULL;
  tubedem_error err;
  tubedem_status s;

  if (custom_law_params_init(&params, sizeof params) != 0 ||
      tubedem_joint_def_init(&def, sizeof def) != TUBEDEM_OK) {
    fprintf(stderr, "custom_joint_law: initialising the parameters failed\n");
    return 1;
  }
  s = tubedem_joint_law_create(custom_law_type(), &params, NULL, &law, &err);
  if (s != TUBEDEM_OK) {
    fprintf(stderr, "custom_joint_law: tubedem_joint_law_create: %s\n", err.message);
    return 1;
  }
  s = tubedem_joint_law_check_def(law, &def, &err);
  if (s != TUBEDEM_OK) {
    fprintf(stderr, "custom_joint_law: tubedem_joint_law_check_def: %s\n", err.message);
    tubedem_joint_law_destroy(law);
    return 1;
  }

  /* A law must refuse bad parameters with a message that names them. */
  custom_law_params bad = params;
  tubedem_joint_law *never = NULL;
  bad.k3 = -1.0;
  if (tubedem_joint_law_create(custom_law_type(), &bad, NULL, &never, &err) != TUBEDEM_E_INVALID ||
      never != NULL || strstr(err.message, "k3") == NULL) {
    fprintf(stderr, "custom_joint_law: a negative k3 was not refused as expected\n");
    tubedem_joint_law_destroy(never);
    tubedem_joint_law_destroy(law);
    return 1;
  }

  printf("law '%s': m = (k1 + k3 alpha^2) beta, k1 = %g N m/rad, k3 = %g N m/rad^3\n",
         tubedem_joint_law_get_name(law), params.k1, params.k3);
  printf("%10s %12s %14s %14s %12s\n", "alpha_deg", "theta_deg", "moment_Nm", "linear_Nm",
         "energy_J");
  const double deg = 3.14159265358979323846 / 180.0;
  const double angles_deg[] = {0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0};
  int rc = 0;
  for (size_t i = 0; i < sizeof angles_deg / sizeof angles_deg[0]; i++) {
    double alpha = angles_deg[i] * deg;
    tubedem_joint_input in;
    tubedem_joint_output out;
    bent_joint(&in, alpha);
    s = tubedem_joint_evaluate(law, &def, 1, &in, NULL, NULL, &out);
    if (s != TUBEDEM_OK) {
      fprintf(stderr, "custom_joint_law: tubedem_joint_evaluate at %g deg: %s\n", angles_deg[i],
              tubedem_status_string(s));
      rc = 1;
      break;
    }
    /* The kernel must hand back the moment of the formula above. */
    double want = (params.k1 + params.k3 * alpha * alpha) * alpha;
    if (fabs(out.bend_moment - want) > 1e-12 * (want + 1.0)) {
      fprintf(stderr, "custom_joint_law: moment %.17g N m at %g deg, expected %.17g\n",
              out.bend_moment, angles_deg[i], want);
      rc = 1;
      break;
    }
    printf("%10.3f %12.4f %14.6g %14.6g %12.6g\n", angles_deg[i], out.theta / deg,
           out.bend_moment, params.k1 * alpha, out.energy);
  }
  tubedem_joint_law_destroy(law);
  return rc;
}

#endif /* TUBEDEM_CUSTOM_LAW_NO_MAIN */
