/*
 * The tube-tube broad phase finds exactly the contacts an all-pairs search
 * finds: a heap of randomly placed, crossing tubes (with self contact of
 * bent tubes), one step, and the world's contact list compared pair by pair
 * with every segment pair tested by the public geometry function.
 */
#include "test_helpers.h"

#include <stdlib.h>

enum { NT = 60, NS = 7 };

static int cmp_pair(const void *x, const void *y)
{
  const int32_t *a = x, *b = y;
  if (a[0] != b[0])
    return a[0] < b[0] ? -1 : 1;
  return (a[1] > b[1]) - (a[1] < b[1]);
}

static void run_case(int self_contact, uint64_t seed)
{
  tubedem_bending_params p = th_params_default();
  tubedem_joint_law *law = th_law_make(tubedem_joint_law_type_linear(), &p);
  tubedem_contact_model *cm = th_contact_linear_default();
  tubedem_world_def wd;
  tubedem_world_def_init(&wd, sizeof wd);
  wd.tube_contact = cm;
  wd.self_contact = self_contact;
  wd.gravity[2] = 0;
  wd.dt = 1e-9; /* one tiny step: contacts at (almost) the placed positions */
  wd.stability = TUBEDEM_STABILITY_IGNORE;
  tubedem_world *w = NULL;
  TH_ASSERT_OK(tubedem_world_create(&wd, &w, NULL));

  th_rng rng = th_rng_make(seed);
  tubedem_tube_id ids[NT];
  for (int t = 0; t < NT; t++) {
    tubedem_tube_def td;
    tubedem_tube_def_init(&td, sizeof td);
    td.law = law;
    td.n_segments = NS;
    td.length = th_uniform(&rng, 0.1, 0.3);
    td.outer_diameter = th_uniform(&rng, 0.004, 0.016);
    td.wall = 0.1 * td.outer_diameter;
    /* a box of 0.12 m: dense enough for many crossings */
    for (int k = 0; k < 3; k++)
      td.origin[k] = th_uniform(&rng, -0.06, 0.06);
    th_random_unit(&rng, td.axis);
    TH_ASSERT_OK(tubedem_world_add_tube(w, &td, &ids[t]));
    if (t % 5 == 0) {
      /* fold every fifth tube so that its own far segments touch */
      tubedem_body_state s[NS];
      TH_ASSERT_OK(tubedem_tube_get_segments(w, ids[t], s, NS));
      double fold[4], c[3];
      double ax[3] = {0, 0, 1};
      th_q_rotate(c, s[3].rot, ax);
      double perp[3] = {c[1], -c[0], 0};
      if (th_norm(perp) < 1e-6)
        th_v3_set(perp, 1, 0, 0);
      th_scale(perp, perp, 2.6 / th_norm(perp));
      th_q_from_rotvec(fold, perp);
      for (int i = 4; i < NS; i++) {
        double rel[3], moved[3], turned[4];
        th_sub(rel, s[i].pos, s[3].pos);
        th_q_rotate(moved, fold, rel);
        th_add(s[i].pos, s[3].pos, moved);
        th_q_mul(turned, fold, s[i].rot);
        th_q_copy(s[i].rot, turned);
      }
      TH_ASSERT_OK(tubedem_tube_set_segments(w, ids[t], s, NS));
    }
  }
  TH_ASSERT_OK(tubedem_world_step(w, 1));

  /* all pairs by brute force, on the committed (post-step) positions, which
   * are the positions the step's contacts were found at */
  static tubedem_body_state seg[NT * NS];
  static double rad[NT * NS], half[NT * NS];
  for (int t = 0; t < NT; t++) {
    tubedem_tube_info info;
    TH_ASSERT_OK(tubedem_tube_get_info(w, ids[t], &info));
    TH_ASSERT_OK(tubedem_tube_get_segments(w, ids[t], &seg[t * NS], NS));
    for (int i = 0; i < NS; i++) {
      rad[t * NS + i] = info.outer_radius;
      half[t * NS + i] = 0.5 * info.segment_length;
    }
  }
  size_t cap = NT * NS * 64;
  int32_t(*brute)[2] = malloc(cap * sizeof *brute);
  assert_non_null(brute);
  size_t nb = 0;
  int self_pairs = 0;
  for (int a = 0; a < NT * NS; a++)
    for (int b = a + 1; b < NT * NS; b++) {
      int same = a / NS == b / NS;
      if (same && (!self_contact || b - a <= 1))
        continue;
      double a0[3], a1[3], b0[3], b1[3];
      tubedem_body_segment_ends(&seg[a], half[a], a0, a1);
      tubedem_body_segment_ends(&seg[b], half[b], b0, b1);
      tubedem_contact_geometry g;
      if (tubedem_geometry_capsule_capsule(a0, a1, rad[a], b0, b1, rad[b], 0.0, &g) && g.overlap > 0) {
        assert_true(nb < cap);
        brute[nb][0] = a;
        brute[nb][1] = b;
        nb++;
        self_pairs += same;
      }
    }
  size_t nc = tubedem_world_get_contact_count(w);
  tubedem_contact_record *rec = malloc((nc ? nc : 1) * sizeof *rec);
  assert_non_null(rec);
  TH_ASSERT_OK(tubedem_world_get_contacts(w, rec, nc));
  int32_t(*found)[2] = malloc((nc ? nc : 1) * sizeof *found);
  assert_non_null(found);
  for (size_t i = 0; i < nc; i++) {
    /* no elements in this world; a tube-tube pair comes as a < b */
    assert_int_equal(rec[i].a.kind, TUBEDEM_BODY_SEGMENT);
    assert_int_equal(rec[i].b.kind, TUBEDEM_BODY_SEGMENT);
    assert_true(rec[i].a.index < rec[i].b.index);
    found[i][0] = (int32_t)rec[i].a.index;
    found[i][1] = (int32_t)rec[i].b.index;
  }
  qsort(brute, nb, sizeof *brute, cmp_pair);
  qsort(found, nc, sizeof *found, cmp_pair);
  print_message("self_contact %d: %zu contacts (%d within a tube), all-pairs %zu\n", self_contact, nc,
                self_pairs, nb);
  assert_true(nb > 50); /* the scene is dense enough to mean something */
  if (self_contact)
    assert_true(self_pairs > 0);
  assert_int_equal(nc, nb);
  assert_memory_equal(found, brute, nb * sizeof *brute);
  free(brute);
  free(found);
  free(rec);
  tubedem_world_destroy(w);
  tubedem_contact_model_destroy(cm);
  tubedem_joint_law_destroy(law);
}

static void test_broadphase_equals_all_pairs(void **st)
{
  (void)st;
  run_case(1, 12345);
  run_case(0, 777);
}

int main(void)
{
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_broadphase_equals_all_pairs)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
