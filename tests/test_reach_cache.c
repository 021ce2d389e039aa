/* ctest-link: static */
/*
 * The element reach masks kept per tube between steps (world.c,
 * reach_cache_prepare and tube_element_contacts): a world keeping them and
 * one taking them afresh at every force evaluation give the same bits
 * through a cylinder pressed down into a small pile (its contacts start and
 * grow while the masks are kept), a pose set, segments moved, an element
 * removed and one added, a state restored and two threads. The masks only
 * decide which pairs get the geometry test, so a stale mask shows as a
 * missing contact and different bits. Tried: without the segments' check,
 * without the elements' check, or without the skin, it fails.
 */
#define _POSIX_C_SOURCE 200809L
#include <unistd.h>

#include "mini_pile.h"
#include "world/world_internal.h"

typedef struct pair {
  mini_pile a, b; /* a keeps its masks, b does not */
} pair;

static void both_ok(pair *p, tubedem_status sa, tubedem_status sb)
{
  if (sa != TUBEDEM_OK)
    fail_msg("masks kept: %s", tubedem_world_last_error(p->a.world));
  if (sb != TUBEDEM_OK)
    fail_msg("masks afresh: %s", tubedem_world_last_error(p->b.world));
}

static void step_both(pair *p, uint64_t n)
{
  both_ok(p, tubedem_world_step(p->a.world, n), tubedem_world_step(p->b.world, n));
}

static void assert_same(pair *p, const char *after)
{
  size_t na, nb;
  unsigned char *x = mini_pile_state(p->a.world, &na);
  unsigned char *y = mini_pile_state(p->b.world, &nb);
  if (na != nb || memcmp(x, y, na) != 0)
    fail_msg("after %s: the world keeping its reach masks differs from the one taking them afresh", after);
  free(x);
  free(y);
}

/* Two copies of the small pile, the second taking its masks afresh. */
static void pair_make(pair *p)
{
  mini_pile_make(&p->a, 1, 0.0);
  mini_pile_make(&p->b, 1, 0.0);
  tubedem_i_world_set_reach_cache(p->b.world, 0);
}

/* the vertical force on element e of world w */
static double element_fz(tubedem_world *w, tubedem_element_id e)
{
  double f[3], t[3];
  TH_ASSERT_OK(tubedem_element_get_force(w, e, f, t));
  return f[2];
}

static void test_same_bits_through_changes(void **st)
{
  (void)st;
  pair p;
  pair_make(&p);

  step_both(&p, 300);
  assert_same(&p, "300 steps");

  /* a rod across the pile, pressed down at 1 m/s: some 3 um a step, so
   * each set of masks is kept for dozens of steps while contacts start */
  tubedem_element_def ed;
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.kind = TUBEDEM_ELEMENT_CYLINDER;
  ed.contact = p.a.contact;
  ed.radius = 0.012;
  ed.half_length = 0.1;
  const double h = 0.70710678118654752440;
  ed.rotation[0] = h, ed.rotation[1] = -h; /* axis along y */
  ed.position[0] = 0.07, ed.position[1] = 0.07, ed.position[2] = 0.046;
  ed.velocity[2] = -1.0;
  tubedem_element_id rod_a, rod_b;
  TH_ASSERT_OK(tubedem_world_add_element(p.a.world, &ed, &rod_a));
  ed.contact = p.b.contact;
  TH_ASSERT_OK(tubedem_world_add_element(p.b.world, &ed, &rod_b));
  int pressed = 0;
  for (int k = 0; k < 30; k++) {
    step_both(&p, 100);
    pressed += element_fz(p.a.world, rod_a) != 0.0;
  }
  assert_same(&p, "a rod pressed down");
  assert_true(pressed > 5); /* the rod touched tubes for much of the run */

  /* the rod set a little aside (a pose set between steps) */
  {
    double pos[3], rot[4];
    tubedem_body_state es;
    TH_ASSERT_OK(tubedem_element_get_state(p.a.world, rod_a, &es));
    memcpy(pos, es.pos, sizeof pos);
    memcpy(rot, es.rot, sizeof rot);
    pos[0] += 1e-4;
    both_ok(&p, tubedem_element_set_pose(p.a.world, rod_a, pos, rot),
            tubedem_element_set_pose(p.b.world, rod_b, pos, rot));
  }
  step_both(&p, 300);
  assert_same(&p, "a pose set");

  /* segments moved by the host, by a tenth of a millimetre */
  tubedem_body_state s[7];
  for (int w = 0; w < 2; w++) {
    tubedem_world *x = w ? p.b.world : p.a.world;
    TH_ASSERT_OK(tubedem_tube_get_segments(x, p.a.tubes[6], s, 7));
    for (int i = 0; i < 7; i++)
      s[i].pos[2] -= 1e-4;
    TH_ASSERT_OK(tubedem_tube_set_segments(x, p.a.tubes[6], s, 7));
  }
  step_both(&p, 300);
  assert_same(&p, "moved segments");

  /* a state saved, more steps, the state restored, the same steps again */
  size_t size;
  unsigned char *saved = mini_pile_state(p.a.world, &size);
  step_both(&p, 200);
  for (int w = 0; w < 2; w++) {
    tubedem_error err;
    if (tubedem_world_load_state(w ? p.b.world : p.a.world, saved, size, &err) != TUBEDEM_OK)
      fail_msg("load_state: %s", err.message);
  }
  free(saved);
  step_both(&p, 300);
  assert_same(&p, "a restored state");

  /* two threads */
  both_ok(&p, tubedem_world_set_threads(p.a.world, 2), tubedem_world_set_threads(p.b.world, 2));
  step_both(&p, 300);
  assert_same(&p, "two threads");

  /* the rod removed and another added lower, where tubes already are */
  both_ok(&p, tubedem_world_remove_element(p.a.world, rod_a), tubedem_world_remove_element(p.b.world, rod_b));
  step_both(&p, 100);
  assert_same(&p, "the rod removed");
  ed.position[2] = 0.03;
  ed.velocity[2] = -0.5;
  ed.contact = p.a.contact;
  TH_ASSERT_OK(tubedem_world_add_element(p.a.world, &ed, &rod_a));
  ed.contact = p.b.contact;
  TH_ASSERT_OK(tubedem_world_add_element(p.b.world, &ed, &rod_b));
  step_both(&p, 600);
  assert_same(&p, "a rod added");
  assert_true(element_fz(p.a.world, rod_a) != 0.0);

  mini_pile_free(&p.a);
  mini_pile_free(&p.b);
}

/* One tube along x at height z0, moving at vx, in a world without gravity,
 * with element ed (its contact model set here) in the same world; masks
 * kept or not. */
static tubedem_world *lone_tube(mini_pile *m, double z0, double vx, tubedem_element_def *ed, int keep,
                                tubedem_element_id *el)
{
  memset(m, 0, sizeof *m);
  tubedem_bending_params bp;
  TH_ASSERT_OK(tubedem_bending_params_init(&bp, sizeof bp));
  TH_ASSERT_OK(tubedem_joint_law_create(tubedem_joint_law_type_combined(), &bp, NULL, &m->law, NULL));
  tubedem_contact_params cp;
  TH_ASSERT_OK(tubedem_contact_params_init(&cp, sizeof cp));
  cp.k_n = 1e6;
  TH_ASSERT_OK(tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &m->contact, NULL));
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  wd.gravity[2] = 0.0;
  tubedem_error err;
  if (tubedem_world_create(&wd, &m->world, &err) != TUBEDEM_OK)
    fail_msg("world_create: %s", err.message);
  tubedem_tube_def td;
  mini_pile_tube_def(m, 0.008, 0.16, &td);
  td.axis[0] = 1;
  td.origin[2] = z0;
  td.velocity[0] = vx;
  TH_ASSERT_OK(tubedem_world_add_tube(m->world, &td, &m->tubes[0]));
  m->n_tubes = 1;
  ed->contact = m->contact;
  TH_ASSERT_OK(tubedem_world_add_element(m->world, ed, el));
  double crit;
  TH_ASSERT_OK(tubedem_world_get_critical_dt(m->world, &crit));
  TH_ASSERT_OK(tubedem_world_set_dt(m->world, 0.8 * crit));
  tubedem_i_world_set_reach_cache(m->world, keep);
  return m->world;
}

/* The two ways a kept mask could go stale, each alone: an element coming
 * to a tube at rest (only the elements' references can notice), and a tube
 * flying into an element at rest (only the segments' can). Each touches
 * only after its masks were taken far apart. */
static void test_approach(void **st)
{
  (void)st;
  for (int kind = 0; kind < 2; kind++) {
    tubedem_element_def ed;
    TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
    double vx = 0.0;
    if (kind == 0) {
      /* a rod 16 mm above the tube, coming down at 2 m/s: its axis starts
       * 30 mm from the segments' centres, beyond their reach (half a
       * segment, 11.4 mm, plus the tube's and the rod's radii) and the skin */
      ed.kind = TUBEDEM_ELEMENT_CYLINDER;
      ed.radius = 0.01;
      ed.half_length = 0.05;
      const double h = 0.70710678118654752440;
      ed.rotation[0] = h, ed.rotation[1] = -h;
      ed.position[0] = 0.08, ed.position[2] = 0.03;
      ed.velocity[2] = -2.0;
    } else {
      /* a wall 20 mm beyond the tube's far end, the tube coming at 2 m/s */
      const double h = 0.70710678118654752440;
      ed.rotation[0] = h, ed.rotation[2] = -h; /* normal -x */
      ed.position[0] = 0.16 + 0.004 + 0.02;
      vx = 2.0;
    }
    mini_pile a, b;
    tubedem_element_id ea, eb;
    lone_tube(&a, 0.0, vx, &ed, 1, &ea);
    lone_tube(&b, 0.0, vx, &ed, 0, &eb);
    /* until some time after the first touch (16 or 20 mm at 2 m/s) */
    int touched = 0, k = 0;
    for (; k < 400 && touched < 20; k++) {
      TH_ASSERT_OK(tubedem_world_step(a.world, 100));
      TH_ASSERT_OK(tubedem_world_step(b.world, 100));
      double f[3], t[3];
      TH_ASSERT_OK(tubedem_element_get_force(b.world, eb, f, t));
      touched += f[0] != 0.0 || f[2] != 0.0;
    }
    if (touched == 0)
      fail_msg("no touch in %d steps of %g s", 100 * k, tubedem_world_get_dt(b.world));
    pair p = {a, b};
    assert_same(&p, kind == 0 ? "a rod coming to a tube at rest" : "a tube flying into a wall");
    mini_pile_free(&a);
    mini_pile_free(&b);
  }
}

/* Three more ways a kept mask could go stale, each in a world of one tube:
 * a wall and the tube coming head on (both sides of the segments' bound
 * used at once), a rod turned onto the tube about its fixed centre (only
 * the elements' rotation check sees it), and a rod removed and added again
 * at the same pose (only the new element's generation does). */
static void run_pair(tubedem_element_def *ed, double vx, int steps, const char *what, int readd)
{
  mini_pile a, b;
  tubedem_element_id ea, eb;
  lone_tube(&a, 0.0, vx, ed, 1, &ea);
  lone_tube(&b, 0.0, vx, ed, 0, &eb);
  int touched = 0;
  if (readd) {
    TH_ASSERT_OK(tubedem_world_step(a.world, 50));
    TH_ASSERT_OK(tubedem_world_step(b.world, 50));
    TH_ASSERT_OK(tubedem_world_remove_element(a.world, ea));
    TH_ASSERT_OK(tubedem_world_remove_element(b.world, eb));
    TH_ASSERT_OK(tubedem_world_step(a.world, 50));
    TH_ASSERT_OK(tubedem_world_step(b.world, 50));
    ed->contact = a.contact;
    TH_ASSERT_OK(tubedem_world_add_element(a.world, ed, &ea));
    ed->contact = b.contact;
    TH_ASSERT_OK(tubedem_world_add_element(b.world, ed, &eb));
  }
  for (int k = 0; k < steps; k++) {
    TH_ASSERT_OK(tubedem_world_step(a.world, 100));
    TH_ASSERT_OK(tubedem_world_step(b.world, 100));
    double f[3], t[3];
    TH_ASSERT_OK(tubedem_element_get_force(b.world, eb, f, t));
    touched += f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0;
  }
  if (touched == 0)
    fail_msg("%s: no touch (dt %g)", what, tubedem_world_get_dt(b.world));
  pair p = {a, b};
  assert_same(&p, what);
  mini_pile_free(&a);
  mini_pile_free(&b);
}

static void test_stale_ways(void **st)
{
  (void)st;
  const double h = 0.70710678118654752440;
  tubedem_element_def ed;
  /* head on: a wall coming at 2 m/s, the tube at 2 m/s */
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.rotation[0] = h, ed.rotation[2] = -h;
  ed.position[0] = 0.16 + 0.004 + 0.02;
  for (int v = 1; v <= 8; v++) {
    ed.velocity[0] = -0.1 * v;
    run_pair(&ed, 2.0, 350, "head on", 0);
  }
  /* a turning rod: centre fixed, its end swept down onto the tube */
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.kind = TUBEDEM_ELEMENT_CYLINDER;
  ed.radius = 0.01;
  ed.half_length = 0.05;
  ed.rotation[0] = h, ed.rotation[1] = -h; /* axis along y */
  ed.position[0] = 0.08, ed.position[1] = 0.05, ed.position[2] = 0.03;
  ed.omega[0] = 60.0;
  run_pair(&ed, 0.0, 200, "a turning rod", 0);
  /* a rod resting on the tube, removed, then added again at the same pose */
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.kind = TUBEDEM_ELEMENT_CYLINDER;
  ed.radius = 0.01;
  ed.half_length = 0.05;
  ed.rotation[0] = h, ed.rotation[1] = -h;
  ed.position[0] = 0.08, ed.position[2] = 0.004 + 0.01 - 1e-5;
  run_pair(&ed, 0.0, 5, "re-added at the same pose", 1);
}


/* A tube added to both worlds of p, and dt set for it. */
static void add_tube_both(pair *p, double len, double D, double y, tubedem_tube_id *ia, tubedem_tube_id *ib)
{
  for (int w = 0; w < 2; w++) {
    mini_pile *m = w ? &p->b : &p->a;
    tubedem_tube_def td;
    mini_pile_tube_def(m, D, len, &td);
    td.axis[0] = 1;
    td.origin[0] = 0.005, td.origin[1] = y, td.origin[2] = 0.04;
    td.velocity[2] = -0.5;
    TH_ASSERT_OK(tubedem_world_add_tube(m->world, &td, w ? ib : ia));
    double crit;
    TH_ASSERT_OK(tubedem_world_get_critical_dt(m->world, &crit));
    TH_ASSERT_OK(tubedem_world_set_dt(m->world, 0.8 * crit));
  }
}

/* The world's shape changed between steps: a tube removed from the middle
 * (the later segments move down the arrays), a longer thinner one added,
 * more than 64 elements (a second mask block), a tube swapped for another
 * with the counts unchanged, and two threads. */
static void test_structure(void **st)
{
  (void)st;
  pair p;
  pair_make(&p);
  step_both(&p, 200);
  /* a middle tube removed: later segments move down */
  both_ok(&p, tubedem_world_remove_tube(p.a.world, p.a.tubes[5]), tubedem_world_remove_tube(p.b.world, p.b.tubes[5]));
  step_both(&p, 200);
  assert_same(&p, "a tube removed");
  /* a longer, thinner tube into its slot */
  tubedem_tube_id ta, tb;
  add_tube_both(&p, 0.3, 0.005, 0.07, &ta, &tb);
  step_both(&p, 300);
  assert_same(&p, "a longer tube added");
  /* more than 64 elements: boxes far off, one on the pile */
  for (int k = 0; k < 70; k++) {
    tubedem_element_def ed;
    TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
    ed.kind = TUBEDEM_ELEMENT_BOX;
    ed.half_extents[0] = ed.half_extents[1] = ed.half_extents[2] = 0.01;
    if (k == 69) {
      ed.position[0] = 0.08, ed.position[1] = 0.07, ed.position[2] = 0.045;
      ed.velocity[2] = -0.5;
    } else {
      ed.position[0] = 1.0 + k, ed.position[2] = 1.0;
    }
    ed.contact = p.a.contact;
    TH_ASSERT_OK(tubedem_world_add_element(p.a.world, &ed, NULL));
    ed.contact = p.b.contact;
    TH_ASSERT_OK(tubedem_world_add_element(p.b.world, &ed, NULL));
  }
  step_both(&p, 600);
  assert_same(&p, "70 boxes");
  /* remove a tube and add a thinner one of the same length between steps:
   * the counts unchanged */
  both_ok(&p, tubedem_world_remove_tube(p.a.world, p.a.tubes[0]), tubedem_world_remove_tube(p.b.world, p.b.tubes[0]));
  add_tube_both(&p, 0.16, 0.003, 0.02, &ta, &tb);
  both_ok(&p, tubedem_world_set_threads(p.a.world, 2), tubedem_world_set_threads(p.b.world, 2));
  step_both(&p, 600);
  assert_same(&p, "a tube swapped");
  mini_pile_free(&p.a);
  mini_pile_free(&p.b);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_same_bits_through_changes),
      cmocka_unit_test(test_approach),
      cmocka_unit_test(test_stale_ways),
      cmocka_unit_test(test_structure),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
