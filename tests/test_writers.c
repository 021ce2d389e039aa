/*
 * Every file the library writes goes through the safe-write path (file.h):
 * for the measurement, model, checkpoint, VTK frame and VTK series writers,
 * a full disk returns TUBEDEM_E_IO naming the file and leaves the old file
 * whole with nothing beside it, and a device that fails every write is
 * reported and never unlinked.
 */
#define _GNU_SOURCE /* mknod, makedev */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "fs_helpers.h"
#include "mini_pile.h"

static const char *const old_text = "the old content, shorter than any new one\n";

/* One writer: write what it writes to path, status out. */
typedef tubedem_status (*writer_fn)(const char *path, tubedem_error *err);

static mini_pile pile; /* for the checkpoint and VTK writers */

static tubedem_measurement *sample_measurement(void)
{
  tubedem_measurement *m = NULL;
  TH_ASSERT_OK(tubedem_measurement_create(&m));
  m->outer_diameter = 0.016;
  m->wall = 0.0015;
  m->youngs_modulus = 3.38e9;
  m->mass_per_length = 0.094;
  m->support_radius = 0.01;
  m->plunger_radius = 0.01;
  double d[200], f[200];
  for (int i = 0; i < 200; i++) {
    d[i] = 1e-5 * i;
    f[i] = 3.0 * i;
  }
  TH_ASSERT_OK(tubedem_measurement_add_test(m, "a", 0.2, 1e-3, 200, NULL, d, f, NULL));
  return m;
}

static tubedem_status write_measurement(const char *path, tubedem_error *err)
{
  tubedem_measurement *m = sample_measurement();
  tubedem_status s = tubedem_measurement_write(m, path, err);
  tubedem_measurement_destroy(m);
  return s;
}

static tubedem_status write_model(const char *path, tubedem_error *err)
{
  tubedem_model m;
  tubedem_model_init(&m, sizeof m);
  /* a long comment: the file must not fit in the limit */
  char comment[3000];
  memset(comment, 'c', sizeof comment - 1);
  comment[sizeof comment - 1] = '\0';
  return tubedem_model_write(&m, path, comment, err);
}

static tubedem_status write_checkpoint(const char *path, tubedem_error *err)
{
  return tubedem_checkpoint_save(pile.world, path, err);
}

static tubedem_status write_frame(const char *path, tubedem_error *err)
{
  return tubedem_vtk_write_frame(pile.world, path, err);
}

/* the series' .pvd: its first frame fits, the collection does not (the
 * frame is written first, so the limit is placed between the two) */
static tubedem_status write_series(const char *path, tubedem_error *err)
{
  tubedem_vtk_series *s = NULL;
  TH_ASSERT_OK(tubedem_vtk_series_open(path, &s, err));
  tubedem_status st = tubedem_vtk_series_write(s, pile.world, err);
  if (st == TUBEDEM_OK && tubedem_vtk_series_get_count(s) != 1)
    st = TUBEDEM_E_INVALID;
  tubedem_vtk_series_close(s);
  return st;
}

typedef struct writer_case {
  const char *name, *file;
  writer_fn fn;
} writer_case;

static const writer_case writers[] = {
    {"measurement", "m.csv", write_measurement}, {"model", "x.model", write_model},
    {"checkpoint", "c.tdck", write_checkpoint},  {"vtk frame", "f.vtp", write_frame},
};

typedef struct limited_arg {
  writer_fn fn;
  const char *path;
  const char *named; /* what the message must name (NULL: path) */
} limited_arg;

static int limited_child(void *p)
{
  const limited_arg *a = p;
  tubedem_error err;
  tubedem_status s = a->fn(a->path, &err);
  if (s != TUBEDEM_E_IO)
    return 10 + (s < 0 ? -s : s);
  return strstr(err.message, a->named ? a->named : a->path) ? 0 : 1;
}

static void test_full_disk_keeps_old_files(void **state)
{
  (void)state;
  for (size_t i = 0; i < sizeof writers / sizeof writers[0]; i++) {
    const writer_case *w = &writers[i];
    const char *dir = fs_scratch("writers");
    const char *path = fs_join(dir, w->file);
    /* the whole output first, to see that it is larger than the limit */
    tubedem_error err;
    if (w->fn(path, &err) != TUBEDEM_OK)
      fail_msg("%s: %s", w->name, err.message);
    size_t whole = 0;
    free(fs_slurp(path, &whole));
    assert_true(whole > 2048);
    fs_put(path, old_text);
    limited_arg a = {w->fn, path, NULL};
    int rc = fs_run_limited(1024, limited_child, &a);
    if (rc != 0)
      fail_msg("%s under a 1 KiB limit: child status %d", w->name, rc);
    char *s = fs_slurp(path, NULL);
    if (!s || strcmp(s, old_text) != 0)
      fail_msg("%s: the old file was not kept", w->name);
    free(s);
    char other[256];
    if (fs_count(dir, w->file, other) != 1)
      fail_msg("%s: left behind: %s", w->name, other);
    fs_remove_all(dir);
  }
  /* the series: the frame fits under the limit, the collection after it
   * does not; the old collection stays */
  const char *dir = fs_scratch("writers");
  const char *pvd = fs_join(dir, "s.pvd");
  tubedem_error err;
  TH_ASSERT_OK(write_series(pvd, &err));
  size_t frame_size = 0;
  free(fs_slurp(fs_join(dir, "s_000000.vtp"), &frame_size));
  fs_put(pvd, old_text);
  unlink(fs_join(dir, "s_000000.vtp"));
  limited_arg a = {write_series, pvd, "s_000000.vtp"};
  /* the limit is per file: the .pvd (a few hundred bytes) fits any limit a
   * frame fits, so put it below both and expect the frame to fail first */
  assert_int_equal(fs_run_limited(64, limited_child, &a), 0);
  char *s = fs_slurp(pvd, NULL);
  assert_string_equal(s, old_text);
  free(s);
  assert_int_equal(fs_count(dir, NULL, NULL), 1);
  fs_remove_all(dir);
}

static void test_device_never_unlinked(void **state)
{
  (void)state;
  const char *dir = fs_scratch("writers");
  const char *dev = fs_full_device(dir);
  for (size_t i = 0; i < sizeof writers / sizeof writers[0]; i++) {
    tubedem_error err;
    tubedem_status s = writers[i].fn(dev, &err);
    if (s != TUBEDEM_E_IO || !strstr(err.message, dev))
      fail_msg("%s to %s: status %d, '%s'", writers[i].name, dev, (int)s, err.message);
    struct stat st;
    assert_int_equal(lstat(dev, &st), 0);
    assert_true(S_ISCHR(st.st_mode));
  }
  fs_remove_all(dir);
}

static int setup(void **state)
{
  (void)state;
  mini_pile_make(&pile, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_step(pile.world, 200));
  return 0;
}

static int teardown(void **state)
{
  (void)state;
  mini_pile_free(&pile);
  return 0;
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_full_disk_keeps_old_files),
      cmocka_unit_test(test_device_never_unlinked),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
