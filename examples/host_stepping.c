/*
 * host_stepping: a host simulator that owns its bodies and its time loop,
 * and asks tubedem only for forces (host.h).
 *
 * A copper tube (Table 1), bent into an arc and released without damping,
 * swings freely under its joint springs; the host integrates it with
 * tubedem's kick and drift (it could use any integrator). The same scene
 * is then run by a tubedem world, and the two are compared: with the same
 * integrator and the same order of calls they agree to the last bit.
 *
 *   host_stepping [--steps N]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <tubedem/tubedem.h>

enum { NSEG = 7 };

/* An arc of total bend `angle`: segment i turned about body y by a share
 * of it, centres placed so that consecutive disks meet. */
static void bent_states(const tubedem_tube_def *def, double angle, tubedem_body_state *s)
{
  double S = def->length / def->n_segments;
  double x = 0, z = 0;
  for (int i = 0; i < def->n_segments; i++) {
    double a = -0.5 * angle + angle * (i + 0.5) / def->n_segments; /* tilt of segment i */
    /* body z along (cos a, 0, sin a): rotate e_z about y by (pi/2 - a) */
    double h = 0.5 * (0.5 * 3.14159265358979323846 - a);
    memset(&s[i], 0, sizeof s[i]);
    s[i].rot[0] = cos(h);
    s[i].rot[2] = sin(h);
    s[i].pos[0] = x + 0.5 * S * cos(a);
    s[i].pos[2] = z + 0.5 * S * sin(a);
    x += S * cos(a);
    z += S * sin(a);
  }
}

int main(int argc, char **argv)
{
  long steps = 20000;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help")) {
      printf("usage: host_stepping [--steps N]\n");
      return 0;
    } else if (!strcmp(argv[i], "--steps") && i + 1 < argc) {
      char *end;
      steps = strtol(argv[++i], &end, 10);
      if (*end || steps < 1) {
        fprintf(stderr, "host_stepping: --steps '%s': expected a positive integer\n", argv[i]);
        return 2;
      }
    } else {
      fprintf(stderr, "host_stepping: unknown option '%s'\n", argv[i]);
      return 2;
    }
  }

  tubedem_error err;
  tubedem_bending_params bp;
  tubedem_bending_params_init(&bp, sizeof bp);
  tubedem_joint_law *law = NULL;
  if (tubedem_joint_law_create(tubedem_joint_law_type_linear(), &bp, NULL, &law, &err)) {
    fprintf(stderr, "host_stepping: %s\n", err.message);
    return 1;
  }
  tubedem_tube_def td;
  tubedem_tube_def_init(&td, sizeof td);
  td.law = law;
  td.n_segments = NSEG;
  tubedem_tube_info info;
  if (tubedem_tube_derive(&td, &info, &err)) {
    fprintf(stderr, "host_stepping: %s\n", err.message);
    return 1;
  }
  const double dt = 1e-6, g[3] = {0, 0, -9.81};

  /* --- the scene in a world (run after the host loop) --------------------------------------- */
  tubedem_world_def wd;
  tubedem_world_def_init(&wd, sizeof wd);
  wd.dt = dt;
  tubedem_world *w = NULL;
  tubedem_tube_id id;
  tubedem_body_state ws[NSEG];
  bent_states(&td, 0.05, ws);
  if (tubedem_world_create(&wd, &w, &err) || tubedem_world_add_tube(w, &td, &id) ||
      tubedem_tube_set_segments(w, id, ws, NSEG)) {
    fprintf(stderr, "host_stepping: world: %s\n", w ? tubedem_world_last_error(w) : err.message);
    tubedem_world_destroy(w);
    tubedem_joint_law_destroy(law);
    return 1;
  }
  /* the world's copy of the start (quaternions normalised) is the host's start too */
  tubedem_tube_get_segments(w, id, ws, NSEG);
  /* --- the host's own loop ------------------------------------------- */
  tubedem_body_state seg[NSEG];
  tubedem_body_force f[NSEG];
  tubedem_joint_input jin[NSEG - 1];
  tubedem_joint_output jout[NSEG - 1];
  tubedem_body_mass m = {info.segment_mass, info.inertia_axial, info.inertia_transverse};
  memcpy(seg, ws, sizeof seg);
  /* the linear law has no state: state pointers may be NULL */
#define HOST_FORCES()                                                                       \
  do {                                                                                      \
    for (int i = 0; i < NSEG; i++) {                                                        \
      for (int k = 0; k < 3; k++) {                                                         \
        f[i].force[k] = g[k] * info.gravity_mass;                                           \
        f[i].torque[k] = 0;                                                                 \
      }                                                                                     \
    }                                                                                       \
    if (tubedem_tube_joint_forces(&info, NSEG, seg, NULL, NULL, jin, jout, f) != TUBEDEM_OK) { \
      fprintf(stderr, "host_stepping: joint forces failed\n");                              \
      { tubedem_world_destroy(w); tubedem_joint_law_destroy(law); return 1; }                                                                             \
    }                                                                                       \
  } while (0)
  HOST_FORCES();
  double e0 = 0;
  for (int i = 0; i < NSEG; i++)
    e0 += tubedem_body_kinetic_energy(&seg[i], &m) - info.gravity_mass * g[2] * seg[i].pos[2];
  for (int j = 0; j < NSEG - 1; j++)
    e0 += jout[j].energy;
  for (long n = 0; n < steps; n++) {
    for (int i = 0; i < NSEG; i++) {
      tubedem_body_kick(&seg[i], &f[i], &m, 0.5 * dt);
      tubedem_body_drift(&seg[i], &m, dt);
    }
    HOST_FORCES();
    for (int i = 0; i < NSEG; i++)
      tubedem_body_kick(&seg[i], &f[i], &m, 0.5 * dt);
  }
  double e1 = 0;
  for (int i = 0; i < NSEG; i++)
    e1 += tubedem_body_kinetic_energy(&seg[i], &m) - info.gravity_mass * g[2] * seg[i].pos[2];
  for (int j = 0; j < NSEG - 1; j++)
    e1 += jout[j].energy;

  if (tubedem_world_step(w, (uint64_t)steps) || tubedem_tube_get_segments(w, id, ws, NSEG)) {
    fprintf(stderr, "host_stepping: world: %s\n", tubedem_world_last_error(w));
    tubedem_world_destroy(w);
    tubedem_joint_law_destroy(law);
    return 1;
  }
  double maxdiff = 0;
  for (int i = 0; i < NSEG; i++)
    for (int k = 0; k < 3; k++)
      maxdiff = fmax(maxdiff, fabs(ws[i].pos[k] - seg[i].pos[k]));

  printf("host loop: %ld steps of %g s; end height of the tube's middle %.9f m\n", steps, dt,
         seg[NSEG / 2].pos[2]);
  printf("energy: start %.9e J, end %.9e J, relative change %.2e\n", e0, e1, fabs(e1 - e0) / fabs(e0));
  printf("world loop vs host loop: max position difference %.3e m\n", maxdiff);
  tubedem_world_destroy(w);
  tubedem_joint_law_destroy(law);
  return maxdiff == 0.0 ? 0 : 1;
}
