/*
 * Checkpoints: a run stopped, saved, restored into a fresh world (on
 * another thread count) and continued is bit-identical to the run that was
 * not stopped, plastic joint memory included; corrupt, truncated, foreign
 * and missing files are refused with a clear message and the world left
 * unchanged; the scene-level checkpoint of the bulk scene resumes its run.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <unistd.h>

#include "mini_pile.h"

enum { FIRST = 500, SECOND = 500 };

static const char *tmp_path(const char *name)
{
  static char buf[512];
  snprintf(buf, sizeof buf, "test_checkpoint_%ld_%s", (long)getpid(), name);
  return buf;
}

static double max_delta(const mini_pile *p)
{
  double m = 0;
  for (int t = 0; t < p->n_tubes; t++) {
    tubedem_buckling_state s[6];
    TH_ASSERT_OK(tubedem_tube_get_joint_states(p->world, p->tubes[t], s, sizeof s));
    for (int j = 0; j < 6; j++)
      if (s[j].delta > m)
        m = s[j].delta;
  }
  return m;
}

static void test_restart_is_bit_identical(void **st)
{
  (void)st;
  char path[512];
  snprintf(path, sizeof path, "%s", tmp_path("restart.tdck"));
  /* the run that is not stopped */
  mini_pile a;
  mini_pile_make(&a, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_step(a.world, FIRST));
  tubedem_error err;
  if (tubedem_checkpoint_save(a.world, path, &err) != TUBEDEM_OK)
    fail_msg("save: %s", err.message);
  double delta_saved = max_delta(&a);
  size_t contacts_saved = tubedem_world_get_contact_count(a.world);
  print_message("at the checkpoint: largest delta %.3g mm, %zu contacts\n", 1e3 * delta_saved,
                contacts_saved);
  assert_true(delta_saved > 0);  /* plastic memory is part of what is restored */
  assert_true(contacts_saved > 0);
  TH_ASSERT_OK(tubedem_world_step(a.world, SECOND));
  size_t na;
  unsigned char *sa = mini_pile_state(a.world, &na);

  /* the restarted one: a fresh world from the same calls, two threads */
  mini_pile b;
  mini_pile_make(&b, 2, 0.0);
  if (tubedem_checkpoint_load(b.world, path, &err) != TUBEDEM_OK)
    fail_msg("load: %s", err.message);
  assert_int_equal(tubedem_world_get_step_count(b.world), FIRST);
  TH_ASSERT_OK(tubedem_world_step(b.world, SECOND));
  size_t nb;
  unsigned char *sb = mini_pile_state(b.world, &nb);
  assert_int_equal(na, nb);
  assert_memory_equal(sa, sb, na);
  assert_true(tubedem_world_get_time(a.world) == tubedem_world_get_time(b.world));
  /* the contact lists of the last step agree too (read-back, not state) */
  assert_int_equal(tubedem_world_get_contact_count(a.world), tubedem_world_get_contact_count(b.world));
  free(sa);
  free(sb);
  mini_pile_free(&a);
  mini_pile_free(&b);
  remove(path);
}

/* The whole file (with 1 KiB to spare past its end), *n its size. */
static unsigned char *read_bytes(const char *src, size_t *n)
{
  FILE *f = fopen(src, "rb");
  assert_non_null(f);
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *b = calloc((size_t)len + 1024, 1);
  assert_non_null(b);
  assert_int_equal(fread(b, 1, (size_t)len, f), (size_t)len);
  fclose(f);
  *n = (size_t)len;
  return b;
}

static void write_bytes(const char *dst, const unsigned char *b, size_t n)
{
  FILE *g = fopen(dst, "wb");
  assert_non_null(g);
  assert_int_equal(fwrite(b, 1, n, g), n);
  fclose(g);
}

/* Write a modified copy of src to dst: truncated to keep bytes, or with the
 * byte at flip_at xor-ed. */
static void copy_damaged(const char *src, const char *dst, long keep, long flip_at)
{
  size_t n;
  unsigned char *b = read_bytes(src, &n);
  if (flip_at >= 0 && (size_t)flip_at < n)
    b[flip_at] ^= 0x10;
  if (keep < 0 || (size_t)keep > n)
    keep = (long)n;
  write_bytes(dst, b, (size_t)keep);
  free(b);
}

static long file_size(const char *path)
{
  FILE *f = fopen(path, "rb");
  assert_non_null(f);
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fclose(f);
  return n;
}

static void expect_refused(tubedem_world *w, const char *path, tubedem_status want,
                           const char *words)
{
  size_t n0;
  unsigned char *before = mini_pile_state(w, &n0);
  tubedem_error err;
  tubedem_status s = tubedem_checkpoint_load(w, path, &err);
  print_message("%s: %s\n", tubedem_status_string(s), err.message);
  assert_int_equal(s, want);
  if (!strstr(err.message, words))
    fail_msg("message '%s' does not say '%s'", err.message, words);
  size_t n1;
  unsigned char *after = mini_pile_state(w, &n1);
  assert_int_equal(n0, n1);
  assert_memory_equal(before, after, n0); /* unchanged */
  free(before);
  free(after);
}

static void test_damaged_files_refused(void **st)
{
  (void)st;
  char good[512], bad[512];
  snprintf(good, sizeof good, "%s", tmp_path("good.tdck"));
  snprintf(bad, sizeof bad, "%s", tmp_path("bad.tdck"));
  mini_pile a;
  mini_pile_make(&a, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_step(a.world, 200));
  tubedem_error err;
  TH_ASSERT_OK(tubedem_checkpoint_save(a.world, good, &err));
  long n = file_size(good);

  mini_pile b; /* the world that refuses, a few steps on so that it differs */
  mini_pile_make(&b, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_step(b.world, 7));

  copy_damaged(good, bad, n / 2, -1);
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "truncated");
  copy_damaged(good, bad, 20, -1);
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "truncated");
  copy_damaged(good, bad, n - 1, -1); /* the checksum cut short */
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "truncated");
  copy_damaged(good, bad, -1, n / 2); /* one bit in the bodies */
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "checksum");
  copy_damaged(good, bad, -1, n - 3); /* one bit in the checksum */
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "checksum");
  copy_damaged(good, bad, -1, 1); /* the magic */
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "magic");
  copy_damaged(good, bad, -1, 8); /* the version */
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "version");
  expect_refused(b.world, tmp_path("missing.tdck"), TUBEDEM_E_IO, "cannot open");

  /* a well-formed file from another world: one tube fewer */
  mini_pile c;
  mini_pile_make(&c, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_remove_tube(c.world, c.tubes[3]));
  TH_ASSERT_OK(tubedem_checkpoint_save(c.world, bad, &err));
  expect_refused(b.world, bad, TUBEDEM_E_PARSE, "same defs");
  mini_pile_free(&c);

  /* and the good one still loads */
  TH_ASSERT_OK(tubedem_checkpoint_load(b.world, good, &err));
  assert_int_equal(tubedem_world_get_step_count(b.world), 200);
  assert_int_equal(tubedem_checkpoint_load(NULL, good, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_checkpoint_save(a.world, NULL, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_checkpoint_save(a.world, "/nonexistent-dir/x.tdck", &err), TUBEDEM_E_IO);
  mini_pile_free(&a);
  mini_pile_free(&b);
  remove(good);
  remove(bad);
}

/* A copy of src whose header's world and host sizes are ws and us (the
 * rest as it was), cut or extended to size bytes (-1: as it was). */
static void copy_with_sizes(const char *src, const char *dst, uint64_t ws, uint64_t us, long size)
{
  size_t n;
  unsigned char *b = read_bytes(src, &n);
  memcpy(b + 16, &ws, 8);
  memcpy(b + 24, &us, 8);
  if (size >= 0) {
    assert_true((size_t)size <= n + 1024); /* past the end: zeros */
    n = (size_t)size;
  }
  write_bytes(dst, b, n);
  free(b);
}

/* Header sizes that cannot be true are named as they are (the sum used to
 * overflow: "promises 7367 bytes" for a host size of UINT64_MAX), and no
 * more is read or allocated than the header promises. */
static void test_header_sizes(void **st)
{
  (void)st;
  char good[512], bad[512];
  snprintf(good, sizeof good, "%s", tmp_path("sizes.tdck"));
  snprintf(bad, sizeof bad, "%s", tmp_path("sizes_bad.tdck"));
  mini_pile a;
  mini_pile_make(&a, 1, 0.0);
  tubedem_error err;
  TH_ASSERT_OK(tubedem_checkpoint_save(a.world, good, &err));
  long n = file_size(good);
  uint64_t ws = (uint64_t)n - 40;
  copy_with_sizes(good, bad, ws, UINT64_MAX, -1);
  expect_refused(a.world, bad, TUBEDEM_E_PARSE, "18446744073709551615 bytes of host data");
  copy_with_sizes(good, bad, UINT64_MAX - 20, 0, -1);
  expect_refused(a.world, bad, TUBEDEM_E_PARSE, "more than a file can hold");
  /* a world of a terabyte promised by a short file: truncated, not out of
   * memory (nothing of that size is allocated) */
  copy_with_sizes(good, bad, (uint64_t)1 << 40, 0, -1);
  char want[96];
  snprintf(want, sizeof want, "truncated: %ld bytes, the header promises %llu", n,
           (unsigned long long)(((uint64_t)1 << 40) + 40));
  expect_refused(a.world, bad, TUBEDEM_E_PARSE, want);
  /* longer than promised */
  copy_with_sizes(good, bad, ws, 0, n + 100);
  expect_refused(a.world, bad, TUBEDEM_E_PARSE, "longer than");
  expect_refused(a.world, "/dev/zero", TUBEDEM_E_PARSE, "magic");
  mini_pile_free(&a);
  remove(good);
  remove(bad);
}

static void test_other_material_refused(void **st)
{
  (void)st;
  char path[512];
  snprintf(path, sizeof path, "%s", tmp_path("mat.tdck"));
  mini_pile a;
  mini_pile_make(&a, 1, 0.0);
  tubedem_error err;
  TH_ASSERT_OK(tubedem_checkpoint_save(a.world, path, &err));
  /* a world with the same tables but one tube of another density */
  tubedem_world_def wd;
  TH_ASSERT_OK(tubedem_world_def_init(&wd, sizeof wd));
  tubedem_world *w;
  TH_ASSERT_OK(tubedem_world_create(&wd, &w, &err));
  tubedem_element_def ed;
  TH_ASSERT_OK(tubedem_element_def_init(&ed, sizeof ed));
  ed.contact = a.contact;
  TH_ASSERT_OK(tubedem_world_add_element(w, &ed, NULL));
  const double h = 0.70710678118654752440;
  ed.rotation[0] = h, ed.rotation[2] = h;
  TH_ASSERT_OK(tubedem_world_add_element(w, &ed, NULL));
  for (int t = 0; t < a.n_tubes; t++) {
    tubedem_tube_info info;
    TH_ASSERT_OK(tubedem_tube_get_info(a.world, a.tubes[t], &info));
    tubedem_tube_def td;
    TH_ASSERT_OK(tubedem_tube_def_init(&td, sizeof td));
    td.outer_diameter = 2 * info.outer_radius;
    td.wall = info.joint.wall;
    td.length = 0.16;
    td.youngs_modulus = 1e9;
    td.poisson = 0.3;
    td.density = t == 5 ? 1001 : 1000;
    td.law = a.law;
    td.flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
    td.damping_ratio = 0.1;
    TH_ASSERT_OK(tubedem_world_add_tube(w, &td, NULL));
  }
  size_t n0;
  unsigned char *before = mini_pile_state(w, &n0);
  tubedem_status s = tubedem_checkpoint_load(w, path, &err);
  print_message("%s\n", err.message);
  assert_int_equal(s, TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "properties differ"));
  size_t n1;
  unsigned char *after = mini_pile_state(w, &n1);
  assert_memory_equal(before, after, n0);
  free(before);
  free(after);
  tubedem_world_destroy(w);
  mini_pile_free(&a);
  remove(path);
}

/* FNV-1a, 64 bits, written from its definition (Fowler, Noll and Vo) to
 * check the files' checksum against. */
static uint64_t fnv1a64(const void *data, size_t n)
{
  const unsigned char *p = data;
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < n; i++)
    h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

static void test_user_bytes(void **st)
{
  (void)st;
  char path[512];
  snprintf(path, sizeof path, "%s", tmp_path("user.tdck"));
  mini_pile a;
  mini_pile_make(&a, 1, 0.0);
  tubedem_error err;
  const char note[] = "host bookkeeping";
  TH_ASSERT_OK(tubedem_checkpoint_save_with(a.world, path, note, sizeof note, &err));
  char got[64];
  size_t n = 0;
  TH_ASSERT_OK(tubedem_checkpoint_read_user(path, got, sizeof got, &n, &err));
  assert_int_equal(n, sizeof note);
  assert_string_equal(got, note);
  /* too small a buffer: refused, and the world is not touched */
  size_t n0;
  unsigned char *before = mini_pile_state(a.world, &n0);
  TH_ASSERT_OK(tubedem_world_step(a.world, 3));
  unsigned char *moved = mini_pile_state(a.world, &n0);
  assert_int_equal(tubedem_checkpoint_load_with(a.world, path, got, 4, &n, &err), TUBEDEM_E_INVALID);
  unsigned char *after = mini_pile_state(a.world, &n0);
  assert_memory_equal(moved, after, n0);
  TH_ASSERT_OK(tubedem_checkpoint_load_with(a.world, path, got, sizeof got, &n, &err));
  unsigned char *back = mini_pile_state(a.world, &n0);
  assert_memory_equal(before, back, n0);
  /* the file ends with the FNV-1a 64 of every byte before it (checkpoint.h) */
  assert_int_equal(fnv1a64("a", 1), 0xaf63dc4c8601ec8cull); /* the published value for "a" */
  assert_int_equal(fnv1a64("", 0), 0xcbf29ce484222325ull);  /* the offset basis */
  FILE *fp = fopen(path, "rb");
  assert_non_null(fp);
  unsigned char file[1 << 16];
  size_t nf = fread(file, 1, sizeof file, fp);
  fclose(fp);
  assert_true(nf > 8 && nf < sizeof file);
  uint64_t stored;
  memcpy(&stored, file + nf - 8, sizeof stored);
  assert_int_equal(stored, fnv1a64(file, nf - 8));
  free(before);
  free(moved);
  free(after);
  free(back);
  mini_pile_free(&a);
  remove(path);
}

/* The bulk scene resumes through its phase change to compression. */
static void test_bulk_scene_restart(void **st)
{
  (void)st;
  char path[512];
  snprintf(path, sizeof path, "%s", tmp_path("bulk.tdck"));
  tubedem_bulk_def d;
  TH_ASSERT_OK(tubedem_bulk_def_init(&d, sizeof d));
  d.n_tubes = 12;
  d.box_side = 0.34;
  d.settle_time_min = 0;
  d.settle_time_max = 0.003; /* compression starts after ~700 steps */
  d.check_interval = 100;
  d.plate_speed = 0.5;
  d.sample_travel = 5e-5;
  tubedem_error err;
  tubedem_bulk *a = NULL, *b = NULL;
  TH_ASSERT_OK(tubedem_bulk_create(&d, &a, &err));
  TH_ASSERT_OK(tubedem_bulk_advance(a, 600, NULL));
  TH_ASSERT_OK(tubedem_bulk_checkpoint_save(a, path, &err));
  TH_ASSERT_OK(tubedem_bulk_advance(a, 900, NULL));
  tubedem_bulk_info ia, ib;
  TH_ASSERT_OK(tubedem_bulk_get_info(a, &ia));
  assert_int_equal(ia.phase, TUBEDEM_BULK_COMPRESSING);
  assert_true(ia.n_samples > 3);
  d.threads = 2;
  TH_ASSERT_OK(tubedem_bulk_create(&d, &b, &err));
  if (tubedem_bulk_checkpoint_load(b, path, &err) != TUBEDEM_OK)
    fail_msg("%s", err.message);
  TH_ASSERT_OK(tubedem_bulk_advance(b, 900, NULL));
  TH_ASSERT_OK(tubedem_bulk_get_info(b, &ib));
  assert_int_equal(ib.n_samples, ia.n_samples);
  tubedem_bulk_sample *xa = malloc(ia.n_samples * sizeof *xa), *xb = malloc(ia.n_samples * sizeof *xb);
  TH_ASSERT_OK(tubedem_bulk_get_samples(a, xa, ia.n_samples));
  TH_ASSERT_OK(tubedem_bulk_get_samples(b, xb, ib.n_samples));
  assert_memory_equal(xa, xb, ia.n_samples * sizeof *xa);
  size_t na, nb;
  unsigned char *sa = mini_pile_state(tubedem_bulk_get_world(a), &na);
  unsigned char *sb = mini_pile_state(tubedem_bulk_get_world(b), &nb);
  assert_int_equal(na, nb);
  assert_memory_equal(sa, sb, na);
  /* a scene of another seed refuses it, unchanged */
  tubedem_bulk *c = NULL;
  d.seed = 2;
  TH_ASSERT_OK(tubedem_bulk_create(&d, &c, &err));
  size_t nc0, nc1;
  unsigned char *c0 = mini_pile_state(tubedem_bulk_get_world(c), &nc0);
  assert_int_equal(tubedem_bulk_checkpoint_load(c, path, &err), TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "seed"));
  unsigned char *c1 = mini_pile_state(tubedem_bulk_get_world(c), &nc1);
  assert_memory_equal(c0, c1, nc0);
  free(c0);
  free(c1);
  free(sa);
  free(sb);
  free(xa);
  free(xb);
  tubedem_bulk_destroy(a);
  tubedem_bulk_destroy(b);
  tubedem_bulk_destroy(c);
  remove(path);
}

/* Every number a loaded state hands to the world must be finite: a NaN
 * written at each 8-byte offset of a state blob in turn (segments, forces,
 * joint outputs, machine elements, contacts, and fields that are not
 * doubles) is refused, or, where it lands in a law's own opaque state or in
 * bits that are not a double, loaded with every segment, joint output,
 * element and contact still finite. */
static int all_finite(const double *v, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(v[i]))
      return 0;
  return 1;
}

static void test_nan_anywhere_refused(void **st)
{
  (void)st;
  mini_pile p;
  mini_pile_make(&p, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_step(p.world, 200));
  assert_true(tubedem_world_get_contact_count(p.world) > 0);
  size_t n = 0;
  unsigned char *good = mini_pile_state(p.world, &n);
  unsigned char *bad = malloc(n);
  assert_non_null(bad);
  const double nan = NAN;
  size_t refused = 0;
  /* every 4 bytes: the blob's doubles need not sit at multiples of 8 */
  for (size_t at = 0; at + sizeof nan <= n; at += 4) {
    memcpy(bad, good, n);
    memcpy(bad + at, &nan, sizeof nan);
    tubedem_error err;
    if (tubedem_world_load_state(p.world, bad, n, &err) != TUBEDEM_OK) {
      refused++;
      continue;
    }
    for (int t = 0; t < p.n_tubes; t++) {
      tubedem_body_state seg[7];
      tubedem_joint_output jo[6]; /* mini_pile's tubes: the paper's seven segments */
      TH_ASSERT_OK(tubedem_tube_get_segments(p.world, p.tubes[t], seg, 7));
      TH_ASSERT_OK(tubedem_tube_get_joints(p.world, p.tubes[t], jo, 6));
      if (!all_finite((const double *)seg, sizeof seg / (sizeof(double))) ||
          !all_finite((const double *)jo, sizeof jo / (sizeof(double))))
        fail_msg("a NaN at byte %zu of %zu was loaded into tube %d", at, n, t);
    }
    for (uint32_t e = 0; e < 2; e++) {
      tubedem_body_state es;
      TH_ASSERT_OK(tubedem_element_get_state(p.world, (tubedem_element_id){e, 1}, &es));
      if (!all_finite((const double *)&es, sizeof es / sizeof(double)))
        fail_msg("a NaN at byte %zu was loaded into element %u", at, (unsigned)e);
    }
    size_t nc = tubedem_world_get_contact_count(p.world);
    tubedem_contact_record *cr = calloc(nc ? nc : 1, sizeof *cr);
    assert_non_null(cr);
    TH_ASSERT_OK(tubedem_world_get_contacts(p.world, cr, nc));
    for (size_t c = 0; c < nc; c++)
      if (!all_finite(cr[c].point, 3) || !all_finite(cr[c].normal, 3) ||
          !all_finite(cr[c].force, 3) || !isfinite(cr[c].overlap))
        fail_msg("a NaN at byte %zu was loaded into contact %zu", at, c);
    free(cr);
  }
  /* a NaN on a double's place is refused: one offset in two of the blob's
   * doubles, which are nearly all of it (3501 of 7011 offsets here) */
  assert_true((double)refused > 0.45 * (double)(n / 4));
  TH_ASSERT_OK(tubedem_world_load_state(p.world, good, n, NULL));
  free(bad);
  free(good);
  mini_pile_free(&p);
}

int main(int argc, char **argv)
{
  (void)argc;
  mini_pile_passive_wait(argv);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_restart_is_bit_identical),
      cmocka_unit_test(test_damaged_files_refused),
      cmocka_unit_test(test_header_sizes),
      cmocka_unit_test(test_other_material_refused),
      cmocka_unit_test(test_user_bytes),
      cmocka_unit_test(test_bulk_scene_restart),
      cmocka_unit_test(test_nan_anywhere_refused),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
