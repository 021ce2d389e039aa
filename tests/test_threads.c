/*
 * The parallel step: a pile with tube-tube and plane contacts, joints past
 * buckling and several pair-list rebuilds gives bit-identical states with 1,
 * 2 and 3 threads, and with another Verlet skin (which changes when the pair
 * list is rebuilt, never the forces).
 */
#define _POSIX_C_SOURCE 200809L
#include <unistd.h>

#include "mini_pile.h"

enum { STEPS = 1500 };

static unsigned char *run(int threads, double skin, size_t *size, size_t *tube_contacts,
                          uint64_t *builds, int *threads_used)
{
  mini_pile p;
  mini_pile_make(&p, threads, skin);
  tubedem_status s = tubedem_world_step(p.world, STEPS);
  if (s != TUBEDEM_OK)
    fail_msg("step: %s", tubedem_world_last_error(p.world));
  unsigned char *b = mini_pile_state(p.world, size);
  *tube_contacts = mini_pile_tube_contacts(p.world);
  tubedem_world_stats st;
  TH_ASSERT_OK(tubedem_world_get_stats(p.world, &st));
  *builds = st.pair_builds;
  *threads_used = tubedem_world_get_threads(p.world);
  mini_pile_free(&p);
  return b;
}

static void test_thread_counts_identical(void **st)
{
  (void)st;
  size_t n1, c1;
  uint64_t b1;
  int used;
  unsigned char *ref = run(1, 0.0, &n1, &c1, &b1, &used);
  assert_int_equal(used, 1);
  /* the scene must exercise what is split across threads */
  print_message("1 thread: %zu tube-tube contacts at the end, %llu pair-list builds\n", c1,
                (unsigned long long)b1);
  assert_true(c1 >= 4);
  assert_true(b1 >= 2);
  for (int threads = 2; threads <= 3; threads++) {
    size_t n, c;
    uint64_t b;
    unsigned char *x = run(threads, 0.0, &n, &c, &b, &used);
    print_message("%d threads requested, %d used\n", threads, used);
    assert_int_equal(n, n1);
    assert_memory_equal(x, ref, n1);
    assert_int_equal(c, c1);
    free(x);
  }
  free(ref);
}

static void test_skin_does_not_change_results(void **st)
{
  (void)st;
  size_t n1, c1, n2, c2;
  uint64_t b1, b2;
  int used;
  unsigned char *a = run(2, 0.0002, &n1, &c1, &b1, &used);
  unsigned char *b = run(2, 0.003, &n2, &c2, &b2, &used);
  print_message("skin 0.2 mm: %llu builds; 3 mm: %llu builds\n", (unsigned long long)b1,
                (unsigned long long)b2);
  assert_true(b1 > b2); /* the lists really were rebuilt at different steps */
  assert_int_equal(n1, n2);
  assert_memory_equal(a, b, n1);
  free(a);
  free(b);
}

static void test_threads_argument(void **st)
{
  (void)st;
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  wd.threads = -1;
  tubedem_world *w = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_world_create(&wd, &w, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "threads = -1"));
  wd.threads = TUBEDEM_MAX_THREADS + 1;
  assert_int_equal(tubedem_world_create(&wd, &w, &err), TUBEDEM_E_INVALID);
  wd.threads = 1;
  wd.contact_skin = NAN;
  assert_int_equal(tubedem_world_create(&wd, &w, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "contact_skin"));
  wd.contact_skin = 0;
  TH_ASSERT_OK(tubedem_world_create(&wd, &w, &err));
  assert_int_equal(tubedem_world_set_threads(w, -2), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_world_get_threads(w), 1); /* unchanged */
  TH_ASSERT_OK(tubedem_world_set_threads(w, 0));
  assert_true(tubedem_world_get_threads(w) >= 1);
  assert_int_equal(tubedem_world_set_threads(NULL, 1), TUBEDEM_E_INVALID);
  tubedem_world_destroy(w);
}

int main(int argc, char **argv)
{
  (void)argc;
  mini_pile_passive_wait(argv);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_thread_counts_identical),
      cmocka_unit_test(test_skin_does_not_change_results),
      cmocka_unit_test(test_threads_argument),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
