/*
 * The bulk scene's generator and bookkeeping: defaults as the issue states
 * them, argument checks, a placement without overlap inside the box, the
 * sizes drawn within their ranges, determinism of the seed, and the phases
 * of a short run.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "mini_pile.h"

static void test_defaults_and_errors(void **st)
{
  (void)st;
  tubedem_bulk_def d;
  TH_ASSERT_OK(tubedem_bulk_def_init(&d, sizeof d));
  assert_int_equal(d.n_tubes, 100);
  assert_true(d.length_min == 0.2 && d.length_max == 0.3);
  assert_true(d.diameter_min == 0.004 && d.diameter_max == 0.016);
  assert_true(d.wall_fraction == 0.1 && d.youngs_modulus == 1e9 && d.density == 1000);
  assert_true(d.friction == 0.4 && d.n_segments == 7 && d.compress_ratio == 0.5);
  assert_int_equal(tubedem_bulk_def_init(&d, 3), TUBEDEM_E_INVALID);
  tubedem_bulk *b = (tubedem_bulk *)&d; /* sentinel: must stay */
  tubedem_error err;
  tubedem_bulk_def_init(&d, sizeof d);
  d.n_tubes = 0;
  assert_int_equal(tubedem_bulk_create(&d, &b, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "n_tubes = 0"));
  tubedem_bulk_def_init(&d, sizeof d);
  d.length_max = 0.1;
  assert_int_equal(tubedem_bulk_create(&d, &b, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "length_max"));
  tubedem_bulk_def_init(&d, sizeof d);
  d.wall_fraction = 0.5;
  assert_int_equal(tubedem_bulk_create(&d, &b, &err), TUBEDEM_E_INVALID);
  tubedem_bulk_def_init(&d, sizeof d);
  d.compress_ratio = 1.0;
  assert_int_equal(tubedem_bulk_create(&d, &b, &err), TUBEDEM_E_INVALID);
  tubedem_bulk_def_init(&d, sizeof d);
  d.dt_fraction = NAN;
  assert_int_equal(tubedem_bulk_create(&d, &b, &err), TUBEDEM_E_INVALID);
  tubedem_bulk_def_init(&d, sizeof d);
  d.n_tubes = 10; /* default side 0.35 sqrt(0.1) = 0.11 m: no room for a 0.3 m tube */
  assert_int_equal(tubedem_bulk_create(&d, &b, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "box_side"));
  assert_ptr_equal(b, (tubedem_bulk *)&d);
  assert_int_equal(tubedem_bulk_create(NULL, &b, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_bulk_advance(NULL, 1, NULL), TUBEDEM_E_INVALID);
  tubedem_bulk_destroy(NULL);
}

typedef struct tube_rec {
  double p0[3], p1[3], r, wall, length, S;
} tube_rec;

static tube_rec *collect(tubedem_world *w, size_t *n)
{
  TH_ASSERT_OK(tubedem_world_get_tubes(w, NULL, 0, n));
  tubedem_tube_id *ids = malloc(*n * sizeof *ids);
  tube_rec *t = malloc(*n * sizeof *t);
  assert_non_null(ids);
  assert_non_null(t);
  TH_ASSERT_OK(tubedem_world_get_tubes(w, ids, *n, n));
  for (size_t i = 0; i < *n; i++) {
    tubedem_tube_info info;
    TH_ASSERT_OK(tubedem_tube_get_info(w, ids[i], &info));
    tubedem_body_state s[7];
    assert_int_equal(info.n_segments, 7);
    TH_ASSERT_OK(tubedem_tube_get_segments(w, ids[i], s, 7));
    double q0[3], q1[3];
    tubedem_body_segment_ends(&s[0], 0.5 * info.segment_length, t[i].p0, q1);
    tubedem_body_segment_ends(&s[6], 0.5 * info.segment_length, q0, t[i].p1);
    t[i].r = info.outer_radius;
    t[i].wall = info.joint.wall;
    t[i].S = info.segment_length;
    t[i].length = info.segment_length * 7;
  }
  free(ids);
  return t;
}

static void test_placement(void **st)
{
  (void)st;
  tubedem_bulk_def d;
  TH_ASSERT_OK(tubedem_bulk_def_init(&d, sizeof d));
  d.n_tubes = 300; /* box 0.606 m: several slots per row and a partial last layer */
  tubedem_bulk *b = NULL;
  tubedem_error err;
  if (tubedem_bulk_create(&d, &b, &err) != TUBEDEM_OK)
    fail_msg("%s", err.message);
  tubedem_bulk_info info;
  TH_ASSERT_OK(tubedem_bulk_get_info(b, &info));
  TH_ASSERT_REL(info.box_side, 0.35 * sqrt(3.0), 1e-15);
  assert_int_equal(info.phase, TUBEDEM_BULK_SETTLING);
  print_message("box %.3f m, %d layers, top %.4f m, dt %.3g s (critical %.3g s)\n", info.box_side,
                info.layers, info.initial_top, info.dt, info.critical_dt);
  TH_ASSERT_REL(info.dt, 0.8 * info.critical_dt, 1e-15);
  size_t n;
  tube_rec *t = collect(tubedem_bulk_get_world(b), &n);
  assert_int_equal(n, 300);
  double lmin = 1, lmax = 0, dmin = 1, dmax = 0;
  for (size_t i = 0; i < n; i++) {
    double D = 2 * t[i].r;
    if (t[i].length < lmin) lmin = t[i].length;
    if (t[i].length > lmax) lmax = t[i].length;
    if (D < dmin) dmin = D;
    if (D > dmax) dmax = D;
    TH_ASSERT_REL(t[i].wall, 0.1 * D, 1e-14);
    /* horizontal and inside the box, clear of the walls and the floor */
    TH_ASSERT_NEAR(t[i].p0[2], t[i].p1[2], 1e-12);
    for (int e = 0; e < 2; e++) {
      const double *p = e ? t[i].p1 : t[i].p0;
      for (int c = 0; c < 2; c++) {
        assert_true(p[c] - t[i].r > 0);
        assert_true(p[c] + t[i].r < info.box_side);
      }
      assert_true(p[2] - t[i].r > 0);
    }
  }
  assert_true(lmin >= 0.2 && lmax <= 0.3 && dmin >= 0.004 && dmax <= 0.016);
  /* the draws spread over their ranges (300 draws: each end within 3% with
   * probability 1 - 0.97^300, i.e. always) */
  assert_true(lmin < 0.203 && lmax > 0.297 && dmin < 0.0044 && dmax > 0.0156);
  /* no two capsules (whole tubes, straight) overlap: all pairs */
  double closest = INFINITY;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      tubedem_contact_geometry g;
      tubedem_geometry_capsule_capsule(t[i].p0, t[i].p1, t[i].r, t[j].p0, t[j].p1, t[j].r, 1.0, &g);
      if (-g.overlap < closest)
        closest = -g.overlap;
    }
  print_message("closest gap between tubes %.4g mm\n", 1e3 * closest);
  assert_true(closest > 0.001); /* the generator keeps 2 mm between slots */
  free(t);

  /* the same seed gives the same state, another seed another */
  tubedem_bulk *b2 = NULL, *b3 = NULL;
  TH_ASSERT_OK(tubedem_bulk_create(&d, &b2, &err));
  d.seed = 99;
  TH_ASSERT_OK(tubedem_bulk_create(&d, &b3, &err));
  size_t n1, n2, n3;
  unsigned char *s1 = mini_pile_state(tubedem_bulk_get_world(b), &n1);
  unsigned char *s2 = mini_pile_state(tubedem_bulk_get_world(b2), &n2);
  unsigned char *s3 = mini_pile_state(tubedem_bulk_get_world(b3), &n3);
  assert_int_equal(n1, n2);
  assert_memory_equal(s1, s2, n1);
  assert_true(n1 != n3 || memcmp(s1, s3, n1) != 0);
  free(s1);
  free(s2);
  free(s3);
  tubedem_bulk_destroy(b);
  tubedem_bulk_destroy(b2);
  tubedem_bulk_destroy(b3);
}

/* A short run through every phase: settling by time, the plate placed
 * above the pile, moved to half its height, samples in order. */
static void test_phases(void **st)
{
  (void)st;
  tubedem_bulk_def d;
  TH_ASSERT_OK(tubedem_bulk_def_init(&d, sizeof d));
  d.n_tubes = 12;
  d.box_side = 0.34;
  d.settle_time_min = 0;
  d.settle_time_max = 0.002;
  d.settle_speed = 1e-6; /* judged by time: at first the tubes are at rest */
  d.check_interval = 100;
  d.plate_speed = 2.0;
  d.sample_travel = 2e-4;
  tubedem_bulk *b = NULL;
  tubedem_error err;
  TH_ASSERT_OK(tubedem_bulk_create(&d, &b, &err));
  uint64_t done = 0;
  TH_ASSERT_OK(tubedem_bulk_advance(b, 100000, &done));
  tubedem_bulk_info info;
  TH_ASSERT_OK(tubedem_bulk_get_info(b, &info));
  assert_int_equal(info.phase, TUBEDEM_BULK_DONE);
  assert_true(done < 100000);
  assert_int_equal(info.settled, 0);
  assert_true(info.settle_time >= 0.002);
  TH_ASSERT_REL(info.plate_target, 0.5 * info.pile_height, 1e-15);
  assert_true(info.plate_height <= info.plate_target);
  assert_true(info.plate_height > info.plate_target - 2.0 * 2e-4);
  assert_true(info.n_samples > 10);
  tubedem_bulk_sample *x = malloc(info.n_samples * sizeof *x);
  TH_ASSERT_OK(tubedem_bulk_get_samples(b, x, info.n_samples));
  for (size_t i = 1; i < info.n_samples; i++) {
    assert_true(x[i].travel > x[i - 1].travel);
    assert_true(x[i].time > x[i - 1].time);
    TH_ASSERT_NEAR(x[i].travel + x[i].height, x[0].travel + x[0].height, 1e-12);
  }
  /* the plate met the tubes: the last samples push back */
  assert_true(x[info.n_samples - 1].force > 0);
  assert_int_equal(tubedem_bulk_get_samples(b, x, info.n_samples + 1), TUBEDEM_E_INVALID);
  free(x);
  /* further advance does nothing */
  TH_ASSERT_OK(tubedem_bulk_advance(b, 10, &done));
  assert_int_equal(done, 0);
  tubedem_bulk_destroy(b);
}

/* Bad arguments to the functions this issue added: refused, nothing
 * crashes, nothing changes. */
static void test_bad_arguments(void **st)
{
  (void)st;
  tubedem_bulk_info info;
  assert_int_equal(tubedem_bulk_get_info(NULL, &info), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_bulk_get_samples(NULL, NULL, 0), TUBEDEM_E_INVALID);
  assert_null(tubedem_bulk_get_world(NULL));
  tubedem_error err;
  assert_int_equal(tubedem_bulk_checkpoint_save(NULL, "x", &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_bulk_checkpoint_load(NULL, "x", &err), TUBEDEM_E_INVALID);
  assert_true(isnan(tubedem_world_get_max_z(NULL)));
  assert_true(isnan(tubedem_world_get_max_speed(NULL)));
  tubedem_world_stats ws;
  assert_int_equal(tubedem_world_get_stats(NULL, &ws), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_world_get_threads(NULL), 0);
  size_t n;
  assert_int_equal(tubedem_world_get_state_size(NULL, &n), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_world_load_state(NULL, "", 0, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_vtk_write_frame(NULL, "x.vtp", &err), TUBEDEM_E_INVALID);
  tubedem_vtk_series *vs = NULL;
  assert_int_equal(tubedem_vtk_series_open("frames.txt", &vs, &err), TUBEDEM_E_INVALID);
  assert_null(vs);
  assert_int_equal(tubedem_vtk_series_write(NULL, NULL, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_vtk_series_get_count(NULL), 0);
  tubedem_vtk_series_close(NULL);

  /* an empty world: top -INFINITY, speed 0, a frame without tubes, a state
   * blob that a too-short buffer refuses, garbage refused */
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  tubedem_world *w = NULL;
  TH_ASSERT_OK(tubedem_world_create(&wd, &w, &err));
  assert_true(tubedem_world_get_max_z(w) == -INFINITY);
  assert_true(tubedem_world_get_max_speed(w) == 0);
  char path[256];
  snprintf(path, sizeof path, "test_bulk_%ld_empty.vtp", (long)getpid());
  TH_ASSERT_OK(tubedem_vtk_write_frame(w, path, &err));
  remove(path);
  assert_int_equal(tubedem_vtk_write_frame(w, "/nonexistent-dir/x.vtp", &err), TUBEDEM_E_IO);
  TH_ASSERT_OK(tubedem_world_get_state_size(w, &n));
  unsigned char buf[4096];
  assert_true(n <= sizeof buf);
  assert_int_equal(tubedem_world_save_state(w, buf, n - 1, NULL), TUBEDEM_E_INVALID);
  TH_ASSERT_OK(tubedem_world_save_state(w, buf, n, NULL));
  TH_ASSERT_OK(tubedem_world_load_state(w, buf, n, &err));
  assert_int_equal(tubedem_world_load_state(w, buf, n - 1, &err), TUBEDEM_E_PARSE);
  assert_int_equal(tubedem_world_load_state(w, buf, 3, &err), TUBEDEM_E_PARSE);
  buf[0] ^= 1;
  assert_int_equal(tubedem_world_load_state(w, buf, n, &err), TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "magic"));
  tubedem_element_id bogus = {7, 1};
  const double pos[3] = {0, 0, 0}, bad_q[4] = {2, 0, 0, 0};
  assert_int_equal(tubedem_element_set_pose(w, bogus, pos, NULL), TUBEDEM_E_STALE);
  tubedem_contact_params cp;
  TH_ASSERT_OK(tubedem_contact_params_init(&cp, sizeof cp));
  tubedem_contact_model *cm = NULL;
  TH_ASSERT_OK(tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &cm, NULL));
  tubedem_element_def ed;
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.contact = cm;
  tubedem_element_id el;
  TH_ASSERT_OK(tubedem_world_add_element(w, &ed, &el));
  const double nan_pos[3] = {0, NAN, 0}, up[3] = {0, 0, 0.5};
  assert_int_equal(tubedem_element_set_pose(w, el, nan_pos, NULL), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_element_set_pose(w, el, up, bad_q), TUBEDEM_E_INVALID);
  tubedem_body_state es;
  TH_ASSERT_OK(tubedem_element_get_state(w, el, &es));
  assert_true(es.pos[2] == 0 && es.rot[0] == 1); /* unchanged by the refused calls */
  TH_ASSERT_OK(tubedem_element_set_pose(w, el, up, NULL));
  TH_ASSERT_OK(tubedem_element_get_state(w, el, &es));
  assert_true(es.pos[2] == 0.5);
  tubedem_world_destroy(w);
  tubedem_contact_model_destroy(cm);
}

int main(int argc, char **argv)
{
  (void)argc;
  mini_pile_passive_wait(argv);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_defaults_and_errors),
      cmocka_unit_test(test_placement),
      cmocka_unit_test(test_phases),
      cmocka_unit_test(test_bad_arguments),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
