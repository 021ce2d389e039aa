/*
 * Every file format reads and writes numbers the same way whatever the
 * host's locale: with setlocale(LC_ALL, "de_DE.UTF-8") in force (a comma as
 * the decimal point; generated with localedef into a scratch folder when
 * the machine has none), the measurement, model, checkpoint and VTK files
 * round-trip, and their numbers have '.' as the point.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <locale.h>

#include "fs_helpers.h"
#include "mini_pile.h"

static char locale_dir[256];

/* A comma-decimal locale in force, or the test fails saying why. */
static void comma_locale(void)
{
  if (setlocale(LC_ALL, "de_DE.UTF-8"))
    return;
  const char *dir = fs_scratch("locale");
  snprintf(locale_dir, sizeof locale_dir, "%s", dir);
  char cmd[512];
  snprintf(cmd, sizeof cmd, "localedef -i de_DE -f UTF-8 %s/de_DE.UTF-8 >/dev/null 2>&1", dir);
  int rc = system(cmd);
  /* localedef exits 1 for warnings with the locale written */
  setenv("LOCPATH", dir, 1);
  if (!setlocale(LC_ALL, "de_DE.UTF-8"))
    fail_msg("no de_DE.UTF-8 locale and localedef (exit %d) could not make one: install the "
             "Debian package locales (scripts/deps.sh)",
             rc);
}

static void test_formats_in_a_comma_locale(void **state)
{
  (void)state;
  comma_locale();
  char probe[16];
  snprintf(probe, sizeof probe, "%.1f", 0.5);
  assert_string_equal(probe, "0,5"); /* the host's printf does follow it */
  const char *dir = fs_scratch("locale");
  tubedem_error err;

  /* measurement: read, write, read again */
  const char *text = "# tubedem-measurement 1\n# outer_diameter_mm = 16.5\n# wall_mm = 1.49\n"
                     "# youngs_modulus_Pa = 3.38e9\n# poisson = 0.38\n# mass_per_m_kg = 0.094\n"
                     "# support_radius_mm = 10.25\n# plunger_radius_mm = 10\n"
                     "test,span_mm,rate_mm_s,time_s,displacement_mm,force_N\n"
                     "a,200.5,1.5,0.25,0.125,3.75\n";
  tubedem_measurement *m = NULL, *back = NULL;
  if (tubedem_measurement_parse(text, strlen(text), "de.csv", &m, &err) != TUBEDEM_OK)
    fail_msg("%s", err.message);
  TH_ASSERT_NEAR(m->outer_diameter, 16.5e-3, 1e-15);
  TH_ASSERT_NEAR(m->tests[0].force[0], 3.75, 0);
  const char *mpath = fs_join(dir, "m.csv");
  TH_ASSERT_OK(tubedem_measurement_write(m, mpath, &err));
  char *written = fs_slurp(mpath, NULL);
  assert_non_null(strstr(written, "# outer_diameter_mm = 16.5\n"));
  assert_non_null(strstr(written, "a,200.5,1.5,0.25,0.125,3.75\n"));
  free(written);
  TH_ASSERT_OK(tubedem_measurement_read(mpath, &back, &err));
  TH_ASSERT_NEAR(back->support_radius, 10.25e-3, 1e-15);
  TH_ASSERT_NEAR(back->tests[0].time[0], 0.25, 0);
  tubedem_measurement_destroy(m);
  tubedem_measurement_destroy(back);

  /* model */
  tubedem_model model, model_back;
  tubedem_model_init(&model, sizeof model);
  model.bending.kb = 242500.5;
  const char *ppath = fs_join(dir, "x.model");
  TH_ASSERT_OK(tubedem_model_write(&model, ppath, NULL, &err));
  written = fs_slurp(ppath, NULL);
  assert_non_null(strstr(written, "kb_N_m = 242500.5\n"));
  free(written);
  tubedem_model_init(&model_back, sizeof model_back);
  TH_ASSERT_OK(tubedem_model_read(ppath, &model_back, &err));
  TH_ASSERT_NEAR(model_back.bending.kb, 242500.5, 0);
  TH_ASSERT_REL(model_back.bending.theta_b, model.bending.theta_b, 1e-9);

  /* checkpoint (binary, but through the same path) and VTK (ASCII) */
  mini_pile p;
  mini_pile_make(&p, 1, 0.0);
  TH_ASSERT_OK(tubedem_world_step(p.world, 100));
  const char *cpath = fs_join(dir, "c.tdck"), *vpath = fs_join(dir, "f.vtp");
  TH_ASSERT_OK(tubedem_checkpoint_save(p.world, cpath, &err));
  TH_ASSERT_OK(tubedem_checkpoint_load(p.world, cpath, &err));
  TH_ASSERT_OK(tubedem_vtk_write_frame(p.world, vpath, &err));
  written = fs_slurp(vpath, NULL);
  assert_null(strchr(written, ',')); /* VTK's ASCII arrays hold no comma at all */
  /* the first point's x as written, against the world */
  tubedem_tube_info info;
  TH_ASSERT_OK(tubedem_tube_get_info(p.world, p.tubes[0], &info));
  tubedem_body_state *seg = calloc((size_t)info.n_segments, sizeof *seg);
  TH_ASSERT_OK(tubedem_tube_get_segments(p.world, p.tubes[0], seg, (size_t)info.n_segments));
  double e0[3], e1[3];
  tubedem_body_segment_ends(&seg[0], 0.5 * info.segment_length, e0, e1);
  free(seg);
  const char *pts = strstr(written, "NumberOfComponents=\"3\" format=\"ascii\">\n");
  assert_non_null(pts);
  pts = strchr(pts, '\n') + 1;
  setlocale(LC_ALL, "C"); /* strtod of the test itself, in the C locale */
  double x = strtod(pts, NULL);
  TH_ASSERT_REL(x, e0[0], 1e-11);
  free(written);
  mini_pile_free(&p);
  fs_remove_all(dir);
  if (locale_dir[0]) {
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", locale_dir);
    assert_int_equal(system(cmd), 0);
  }
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_formats_in_a_comma_locale),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
