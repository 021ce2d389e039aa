/*
 * tests/mini_pile.h - a small pile of crossing tubes that touch within a few
 * hundred steps (tube-tube contacts from both sides, plane contacts, joints
 * bent past the buckling threshold), shared by the thread and checkpoint
 * tests. Header-only, static functions.
 */
#ifndef TUBEDEM_TEST_MINI_PILE_H
#define TUBEDEM_TEST_MINI_PILE_H

#include <stdlib.h>

#include "test_helpers.h"

typedef struct mini_pile {
  tubedem_world *world;
  tubedem_joint_law *law;
  tubedem_contact_model *contact;
  tubedem_tube_id tubes[16];
  int n_tubes;
} mini_pile;

/* A tube of the pile's material and law: diameter D, wall D / 10, length
 * len, kb from E I, damping ratio 0.1; its pose and velocity left zero. */
static inline void mini_pile_tube_def(const mini_pile *p, double D, double len, tubedem_tube_def *td)
{
  TH_ASSERT_OK(tubedem_tube_def_init(td, sizeof *td));
  td->outer_diameter = D;
  td->wall = 0.1 * D;
  td->length = len;
  td->youngs_modulus = 1e9;
  td->poisson = 0.3;
  td->density = 1000;
  td->law = p->law;
  td->flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
  td->damping_ratio = 0.1;
}

/* Three layers of four tubes, crossing layer to layer, the upper layers
 * thrown down; the middle tube of the top layer starts bent past theta_b so
 * that its joints carry plastic memory. threads and skin go to the world
 * def. */
static inline void mini_pile_make(mini_pile *p, int threads, double skin)
{
  memset(p, 0, sizeof *p);
  tubedem_bending_params bp;
  TH_ASSERT_OK(tubedem_bending_params_init(&bp, sizeof bp));
  TH_ASSERT_OK(tubedem_joint_law_create(tubedem_joint_law_type_combined(), &bp, NULL, &p->law, NULL));
  tubedem_contact_params cp;
  TH_ASSERT_OK(tubedem_contact_params_init(&cp, sizeof cp));
  cp.k_n = 1e6;
  cp.gamma_t = 0.5;
  TH_ASSERT_OK(tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &p->contact,
                                            NULL));
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  wd.tube_contact = p->contact;
  wd.threads = threads;
  wd.contact_skin = skin;
  tubedem_error err;
  if (tubedem_world_create(&wd, &p->world, &err) != TUBEDEM_OK)
    fail_msg("world_create: %s", err.message);
  tubedem_element_def ed;
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.contact = p->contact;
  TH_ASSERT_OK(tubedem_world_add_element(p->world, &ed, NULL)); /* floor z = 0 */
  const double h = 0.70710678118654752440;
  ed.rotation[0] = h, ed.rotation[2] = h; /* wall x = 0, normal +x */
  TH_ASSERT_OK(tubedem_world_add_element(p->world, &ed, NULL));
  const double D = 0.008;
  for (int layer = 0; layer < 3; layer++)
    for (int k = 0; k < 4; k++) {
      tubedem_tube_def td;
      mini_pile_tube_def(p, D * (1.0 - 0.1 * k), 0.16, &td);
      double z = 0.5 * D + 0.0002 + layer * (D + 0.0002);
      double off = 0.02 + 0.035 * k;
      if (layer % 2 == 0) {
        td.axis[0] = 1, td.axis[1] = 0;
        td.origin[0] = 0.005, td.origin[1] = off;
      } else {
        td.axis[0] = 0, td.axis[1] = 1;
        td.origin[0] = off, td.origin[1] = 0.0;
      }
      td.axis[2] = 0;
      td.origin[2] = z;
      td.velocity[2] = -0.4 * layer;
      td.velocity[0] = 0.05 * (k - 1.5);
      TH_ASSERT_OK(tubedem_world_add_tube(p->world, &td, &p->tubes[p->n_tubes]));
      p->n_tubes++;
    }
  /* bend the top layer's second tube (along x) in the x-z plane: segment i
   * turned by a_i about y, placed end to end, so that the joints start
   * closed and bent past theta_b (1.21 deg; here theta = 1.7 deg) */
  tubedem_tube_id id = p->tubes[9];
  tubedem_body_state s[7];
  TH_ASSERT_OK(tubedem_tube_get_segments(p->world, id, s, 7));
  const double S = 0.16 / 7;
  double end[3] = {s[0].pos[0] - 0.5 * S, s[0].pos[1], s[0].pos[2]};
  for (int i = 0; i < 7; i++) {
    double a = 0.06 * (i - 3);
    double q[4] = {cos(0.5 * a), 0, sin(0.5 * a), 0}, r[4];
    th_q_mul(r, q, s[i].rot);
    memcpy(s[i].rot, r, sizeof r);
    double d[3] = {cos(a), 0, -sin(a)};
    for (int c = 0; c < 3; c++) {
      s[i].pos[c] = end[c] + 0.5 * S * d[c];
      end[c] = s[i].pos[c] + 0.5 * S * d[c];
    }
    s[i].pos[2] += 0.004; /* clear of the layer below */
  }
  TH_ASSERT_OK(tubedem_tube_set_segments(p->world, id, s, 7));
  double crit;
  TH_ASSERT_OK(tubedem_world_get_critical_dt(p->world, &crit));
  TH_ASSERT_OK(tubedem_world_set_dt(p->world, 0.8 * crit));
}

static inline void mini_pile_free(mini_pile *p)
{
  tubedem_world_destroy(p->world);
  tubedem_contact_model_destroy(p->contact);
  tubedem_joint_law_destroy(p->law);
}

/* The world's state blob (malloc'ed; *size its length). */
static inline unsigned char *mini_pile_state(const tubedem_world *w, size_t *size)
{
  TH_ASSERT_OK(tubedem_world_get_state_size(w, size));
  unsigned char *b = malloc(*size);
  assert_non_null(b);
  size_t written = 0;
  TH_ASSERT_OK(tubedem_world_save_state(w, b, *size, &written));
  assert_int_equal(written, *size);
  return b;
}

/* Contacts of the last step between two segments (not elements). */
static inline size_t mini_pile_tube_contacts(const tubedem_world *w)
{
  size_t n = tubedem_world_get_contact_count(w), c = 0;
  tubedem_contact_record *r = malloc((n ? n : 1) * sizeof *r);
  assert_non_null(r);
  TH_ASSERT_OK(tubedem_world_get_contacts(w, r, n));
  for (size_t i = 0; i < n; i++)
    c += r[i].a.kind == TUBEDEM_BODY_SEGMENT;
  free(r);
  return c;
}

/* Three threads on CI's two cores, or two on a loaded machine, spend
 * their time spinning at the step's barriers under OpenMP's default wait
 * policy (seconds per test instead of a fraction). Results do not depend on
 * the policy, so the test re-runs itself with a passive one unless the
 * caller chose. Needs _POSIX_C_SOURCE 200809L and <unistd.h>. */
static inline void mini_pile_passive_wait(char **argv)
{
  if (getenv("OMP_WAIT_POLICY"))
    return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) == 0)
    execv("/proc/self/exe", argv);
  /* exec failed: go on with the default policy, only slower */
}

#endif
