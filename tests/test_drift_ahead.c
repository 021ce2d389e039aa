/* ctest-link: static */
/*
 * The drift done ahead (world.c, step_once): a step's second half kick also
 * makes the next step's first half kick and drift, and the next step starts
 * from it when nothing changed in between. A world stepping that way and one
 * drifting every step at its start give the same bits, through every kind of
 * change between steps that could make the drift done ahead stale: a new dt,
 * moved segments, a new tube, a state restored, a thread count changed,
 * elements set moving, and a step that failed.
 */
#define _POSIX_C_SOURCE 200809L
#include <unistd.h>

#include "mini_pile.h"
#include "world/world_internal.h"

typedef struct pair {
  mini_pile a, b; /* a drifts ahead, b does not */
} pair;

static void both_ok(pair *p, tubedem_status sa, tubedem_status sb)
{
  if (sa != TUBEDEM_OK)
    fail_msg("drifting ahead: %s", tubedem_world_last_error(p->a.world));
  if (sb != TUBEDEM_OK)
    fail_msg("drifting at the start: %s", tubedem_world_last_error(p->b.world));
}

static void step_both(pair *p, uint64_t n)
{
  both_ok(p, tubedem_world_step(p->a.world, n), tubedem_world_step(p->b.world, n));
}

/* The same state, and the same pair-list builds: a wrong displacement
 * measure done ahead would build the list at other steps, which the state
 * alone need not show (the list only decides which pairs are tested). */
static void assert_same(pair *p, const char *after)
{
  tubedem_world_stats sa, sb;
  TH_ASSERT_OK(tubedem_world_get_stats(p->a.world, &sa));
  TH_ASSERT_OK(tubedem_world_get_stats(p->b.world, &sb));
  if (sa.pair_builds != sb.pair_builds || sa.pairs != sb.pairs)
    fail_msg("after %s: pair-list builds %llu / %llu, pairs %zu / %zu (drifting ahead / not)", after,
             (unsigned long long)sa.pair_builds, (unsigned long long)sb.pair_builds, sa.pairs, sb.pairs);
  size_t na, nb;
  unsigned char *x = mini_pile_state(p->a.world, &na);
  unsigned char *y = mini_pile_state(p->b.world, &nb);
  if (na != nb || memcmp(x, y, na) != 0)
    fail_msg("after %s: the world drifting ahead differs from the one drifting at each step's start",
             after);
  free(x);
  free(y);
}

/* Two copies of the small pile, the second never drifting ahead. */
static void pair_make(pair *p)
{
  mini_pile_make(&p->a, 1, 0.0);
  mini_pile_make(&p->b, 1, 0.0);
  tubedem_i_world_set_drift_ahead(p->b.world, 0);
}

static void test_same_bits_through_changes(void **st)
{
  (void)st;
  pair p;
  pair_make(&p);

  step_both(&p, 400);
  assert_same(&p, "400 steps");
  uint64_t ahead = tubedem_i_world_steps_ahead(p.a.world);
  /* all but the first step started from a drift done ahead */
  assert_int_equal(ahead, 399);
  assert_int_equal(tubedem_i_world_steps_ahead(p.b.world), 0);
  assert_true(mini_pile_tube_contacts(p.a.world) > 0);

  /* a new dt */
  double dt = tubedem_world_get_dt(p.a.world);
  both_ok(&p, tubedem_world_set_dt(p.a.world, 0.9 * dt), tubedem_world_set_dt(p.b.world, 0.9 * dt));
  step_both(&p, 100);
  assert_same(&p, "a new dt");
  /* the first step after it drifted at its start */
  assert_int_equal(tubedem_i_world_steps_ahead(p.a.world), ahead + 99);
  ahead = tubedem_i_world_steps_ahead(p.a.world);

  /* segments moved by the host */
  tubedem_body_state s[7];
  for (int w = 0; w < 2; w++) {
    tubedem_world *x = w ? p.b.world : p.a.world;
    TH_ASSERT_OK(tubedem_tube_get_segments(x, p.a.tubes[5], s, 7));
    for (int i = 0; i < 7; i++)
      s[i].vel[2] += 0.01 * i;
    TH_ASSERT_OK(tubedem_tube_set_segments(x, p.a.tubes[5], s, 7));
  }
  step_both(&p, 100);
  assert_same(&p, "moved segments");
  assert_int_equal(tubedem_i_world_steps_ahead(p.a.world), ahead + 99);

  /* a state saved, more steps, the state restored, the same steps again */
  size_t size;
  unsigned char *saved = mini_pile_state(p.a.world, &size);
  step_both(&p, 50);
  for (int w = 0; w < 2; w++) {
    tubedem_error err;
    if (tubedem_world_load_state(w ? p.b.world : p.a.world, saved, size, &err) != TUBEDEM_OK)
      fail_msg("load_state: %s", err.message);
  }
  free(saved);
  step_both(&p, 100);
  assert_same(&p, "a restored state");

  /* the state of another world at the same step count (the step counter
   * cannot tell the drift done ahead is stale) */
  {
    mini_pile c;
    mini_pile_make(&c, 1, 0.0);
    TH_ASSERT_OK(tubedem_tube_get_segments(c.world, c.tubes[2], s, 7));
    s[3].vel[0] += 0.02;
    TH_ASSERT_OK(tubedem_tube_set_segments(c.world, c.tubes[2], s, 7));
    TH_ASSERT_OK(tubedem_world_set_dt(c.world, tubedem_world_get_dt(p.a.world)));
    uint64_t n = tubedem_world_get_step_count(p.a.world);
    if (tubedem_world_step(c.world, n) != TUBEDEM_OK)
      fail_msg("the other world: %s", tubedem_world_last_error(c.world));
    unsigned char *other = mini_pile_state(c.world, &size);
    for (int w = 0; w < 2; w++) {
      tubedem_error err;
      if (tubedem_world_load_state(w ? p.b.world : p.a.world, other, size, &err) != TUBEDEM_OK)
        fail_msg("load_state: %s", err.message);
    }
    assert_int_equal(tubedem_world_get_step_count(p.a.world), n);
    free(other);
    mini_pile_free(&c);
  }
  step_both(&p, 100);
  assert_same(&p, "another world's state");

  /* another thread count */
  both_ok(&p, tubedem_world_set_threads(p.a.world, 2), tubedem_world_set_threads(p.b.world, 2));
  step_both(&p, 100);
  assert_same(&p, "two threads");

  /* an element set moving between steps (the next step's forces change,
   * not its drift: the drift done ahead stands) */
  tubedem_element_id floor = {0, 1};
  const double v[3] = {0.0, 0.0, 0.05};
  ahead = tubedem_i_world_steps_ahead(p.a.world);
  both_ok(&p, tubedem_element_set_velocity(p.a.world, floor, v, NULL),
          tubedem_element_set_velocity(p.b.world, floor, v, NULL));
  step_both(&p, 100);
  assert_same(&p, "a moving floor");
  assert_int_equal(tubedem_i_world_steps_ahead(p.a.world), ahead + 100);

  /* a new tube */
  tubedem_tube_def td;
  TH_ASSERT_OK(tubedem_tube_def_init(&td, sizeof td));
  td.outer_diameter = 0.006;
  td.wall = 0.0006;
  td.length = 0.1;
  td.youngs_modulus = 1e9;
  td.poisson = 0.3;
  td.density = 1000;
  td.law = p.a.law;
  td.flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
  td.damping_ratio = 0.1;
  td.axis[0] = 1;
  td.origin[0] = 0.02, td.origin[1] = 0.07, td.origin[2] = 0.06;
  td.velocity[2] = -0.5;
  TH_ASSERT_OK(tubedem_world_add_tube(p.a.world, &td, NULL));
  td.law = p.b.law;
  TH_ASSERT_OK(tubedem_world_add_tube(p.b.world, &td, NULL));
  for (int w = 0; w < 2; w++) {
    tubedem_world *x = w ? p.b.world : p.a.world;
    double crit;
    TH_ASSERT_OK(tubedem_world_get_critical_dt(x, &crit));
    TH_ASSERT_OK(tubedem_world_set_dt(x, 0.8 * crit));
  }
  step_both(&p, 200);
  assert_same(&p, "a new tube");

  mini_pile_free(&p.a);
  mini_pile_free(&p.b);
}

/* A step that fails (the floor thrown up so fast that its contact forces
 * overflow) leaves the world as it was and no drift done ahead: the step
 * after it, the floor stopped again (which changes no segment and no force
 * stored, so would let a stale drift through), drifts at its start and
 * gives the same bits as a world that never drifts ahead. */
static void test_failed_step(void **st)
{
  (void)st;
  pair p;
  pair_make(&p);
  step_both(&p, 300);
  assert_int_equal(tubedem_i_world_steps_ahead(p.a.world), 299);
  size_t n0, n1;
  unsigned char *before = mini_pile_state(p.a.world, &n0);
  tubedem_element_id floor = {0, 1};
  const double up[3] = {0.0, 0.0, 1e300}, still[3] = {0.0, 0.0, 0.0};
  for (int w = 0; w < 2; w++) {
    tubedem_world *x = w ? p.b.world : p.a.world;
    TH_ASSERT_OK(tubedem_element_set_velocity(x, floor, up, NULL));
    assert_int_equal(tubedem_world_step(x, 1), TUBEDEM_E_NUMERIC);
    TH_ASSERT_OK(tubedem_element_set_velocity(x, floor, still, NULL));
  }
  unsigned char *after = mini_pile_state(p.a.world, &n1);
  /* unchanged but for the floor's velocity, set back to what it was */
  assert_int_equal(n0, n1);
  assert_memory_equal(before, after, n0);
  free(before);
  free(after);
  step_both(&p, 200);
  assert_same(&p, "a failed step and the next");
  /* the failed step started from a drift done ahead, the next one not */
  assert_int_equal(tubedem_i_world_steps_ahead(p.a.world), 299 + 1 + 199);
  mini_pile_free(&p.a);
  mini_pile_free(&p.b);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_same_bits_through_changes),
      cmocka_unit_test(test_failed_step),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
