/*
 * Measured-data format (measurement.h): reading, writing, every rejected
 * input with its line and expectation, nothing half-read.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

/* |a - b| <= tol (cmocka's float helper works in float precision). */
#define assert_double_equal(a, b, tol) assert_true(fabs((double)(a) - (double)(b)) <= (tol))

static const char *const good =
    "# tubedem-measurement 1\n"
    "# material = PVC 16 x 1.49\n"
    "# outer_diameter_mm = 16\n"
    "# wall_mm = 1.49\n"
    "# youngs_modulus_Pa = 3.38e9\n"
    "# poisson = 0.38\n"
    "# mass_per_m_kg = 0.094\n"
    "# support_radius_mm = 10\n"
    "# plunger_radius_mm = 10\n"
    "# lab = north wing\n"
    "# a comment line, no key in it\n"
    "force_N,displacement_mm,test,extra,time_s,rate_mm_s,span_mm\n"
    "0.00,0.000,a,x,0.000,1,200\n"
    "0.52,0.010,a,x,0.010,1,200\n"
    "1.10,0.020,a,y,0.020,1,200\n"
    "0.90,0.015,a,y,0.025,1,200\n"
    "0.00,0.000,b,z,0.000,2,300\n"
    "0.33,0.020,b,z,0.010,2,300\n";

static tubedem_measurement *parse_ok(const char *text)
{
  tubedem_measurement *m = NULL;
  tubedem_error err;
  tubedem_status s = tubedem_measurement_parse(text, strlen(text), "good.csv", &m, &err);
  if (s != TUBEDEM_OK)
    fprintf(stderr, "unexpected: %s\n", err.message);
  assert_int_equal(s, TUBEDEM_OK);
  assert_non_null(m);
  return m;
}

static void test_read_fields(void **state)
{
  (void)state;
  tubedem_measurement *m = parse_ok(good);
  assert_string_equal(m->material, "PVC 16 x 1.49");
  /* mm in the file, m in the API; exact to a few ulps of the conversion */
  assert_double_equal(m->outer_diameter, 16e-3, 1e-15);
  assert_double_equal(m->wall, 1.49e-3, 1e-15);
  assert_double_equal(m->youngs_modulus, 3.38e9, 1e-3);
  assert_double_equal(m->poisson, 0.38, 1e-15);
  assert_double_equal(m->friction_support, 0.4, 0); /* default */
  assert_true(m->noise == 0 && m->tube_length == 0);
  assert_int_equal(m->n_extra, 1);
  assert_string_equal(m->extra[0].key, "lab");
  assert_string_equal(m->extra[0].value, "north wing");
  assert_int_equal(m->extra[0].line, 10);
  assert_int_equal(m->n_tests, 2);
  assert_string_equal(m->tests[0].name, "a");
  assert_int_equal(m->tests[0].n, 4);
  assert_int_equal(m->tests[0].first_line, 13);
  assert_double_equal(m->tests[0].span, 0.2, 1e-15);
  assert_double_equal(m->tests[1].rate, 2e-3, 1e-18);
  assert_double_equal(m->tests[0].force[2], 1.10, 1e-15);
  assert_double_equal(m->tests[0].displacement[3], 0.015e-3, 1e-18); /* unloading kept */
  assert_non_null(m->tests[0].time);
  assert_double_equal(tubedem_measurement_get_tube_length(m, 1), 0.3 + 0.032, 1e-15);
  tubedem_measurement_destroy(m);
}

static char *slurp(const char *path)
{
  FILE *f = fopen(path, "rb");
  assert_non_null(f);
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = malloc((size_t)n + 1);
  assert_int_equal(fread(s, 1, (size_t)n, f), (size_t)n);
  s[n] = 0;
  fclose(f);
  return s;
}

static void test_round_trip(void **state)
{
  (void)state;
  char p1[] = "/tmp/tubedem_meas_XXXXXX", p2[] = "/tmp/tubedem_meas_XXXXXX";
  int f1 = mkstemp(p1), f2 = mkstemp(p2);
  assert_true(f1 >= 0 && f2 >= 0);
  close(f1);
  close(f2);
  tubedem_measurement *m = parse_ok(good), *back = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_measurement_write(m, p1, &err), TUBEDEM_OK);
  assert_int_equal(tubedem_measurement_read(p1, &back, &err), TUBEDEM_OK);
  assert_string_equal(back->material, m->material);
  assert_int_equal(back->n_extra, 1);
  assert_string_equal(back->extra[0].value, "north wing");
  assert_int_equal(back->n_tests, m->n_tests);
  for (size_t i = 0; i < m->n_tests; i++) {
    assert_string_equal(back->tests[i].name, m->tests[i].name);
    assert_int_equal(back->tests[i].n, m->tests[i].n);
    for (size_t k = 0; k < m->tests[i].n; k++) {
      /* 10 significant digits written: relative 1e-10 */
      assert_double_equal(back->tests[i].force[k], m->tests[i].force[k], 1e-10);
      assert_double_equal(back->tests[i].displacement[k], m->tests[i].displacement[k], 1e-13);
      assert_double_equal(back->tests[i].time[k], m->tests[i].time[k], 1e-10);
    }
  }
  /* written, read and written again: the same text */
  assert_int_equal(tubedem_measurement_write(back, p2, &err), TUBEDEM_OK);
  char *a = slurp(p1), *b = slurp(p2);
  assert_string_equal(a, b);
  assert_non_null(strstr(a, "test,span_mm,rate_mm_s,time_s,displacement_mm,force_N\n"));
  free(a);
  free(b);
  tubedem_measurement_destroy(m);
  tubedem_measurement_destroy(back);
  remove(p1);
  remove(p2);
}

/* A test name of any length is written whole and read back (the writer cut
 * names at 160 bytes of "name,span,rate", so the file did not read back). */
static void test_long_name_round_trip(void **state)
{
  (void)state;
  char path[] = "/tmp/tubedem_meas_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  tubedem_measurement *m = parse_ok(good), *back = NULL;
  char name[400];
  for (size_t i = 0; i < sizeof name - 1; i++)
    name[i] = "abcdefghij.-_0123456789"[i % 23];
  name[sizeof name - 1] = '\0';
  const double d[2] = {0, 1e-4}, f[2] = {0, 2};
  tubedem_error err;
  assert_int_equal(tubedem_measurement_add_test(m, name, 0.25, 1e-3, 2, d, d, f, &err),
                   TUBEDEM_OK);
  assert_int_equal(tubedem_measurement_write(m, path, &err), TUBEDEM_OK);
  if (tubedem_measurement_read(path, &back, &err) != TUBEDEM_OK)
    fail_msg("read back: %s", err.message);
  assert_int_equal(back->n_tests, 3);
  assert_string_equal(back->tests[2].name, name);
  assert_int_equal(back->tests[2].n, 2);
  tubedem_measurement_destroy(m);
  tubedem_measurement_destroy(back);
  remove(path);
}

static void test_build_and_write(void **state)
{
  (void)state;
  tubedem_measurement *m = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_measurement_create(&m), TUBEDEM_OK);
  const double d[3] = {0, 1e-3, 2e-3}, f[3] = {0, 5, 9};
  /* a file without required values is refused before anything is written */
  assert_int_equal(tubedem_measurement_add_test(m, "t1", 0.2, 1e-3, 3, NULL, d, f, &err),
                   TUBEDEM_OK);
  assert_int_equal(tubedem_measurement_write(m, "/tmp/tubedem_never_written.csv", &err),
                   TUBEDEM_E_INVALID);
  assert_int_equal(access("/tmp/tubedem_never_written.csv", F_OK), -1);
  assert_int_equal(tubedem_measurement_add_test(m, "t1", 0.2, 1e-3, 3, NULL, d, f, &err),
                   TUBEDEM_E_INVALID); /* a name used twice */
  assert_int_equal(tubedem_measurement_add_test(m, "bad name", 0.2, 1e-3, 3, NULL, d, f, &err),
                   TUBEDEM_E_INVALID);
  const double fn[3] = {0, NAN, 1};
  assert_int_equal(tubedem_measurement_add_test(m, "t2", 0.2, 1e-3, 3, NULL, d, fn, &err),
                   TUBEDEM_E_INVALID);
  assert_int_equal(m->n_tests, 1);
  assert_int_equal(tubedem_measurement_set_extra(m, "wall_mm", "3", &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_measurement_set_extra(m, "operator", "J. Doe", &err), TUBEDEM_OK);
  tubedem_measurement_destroy(m);
  tubedem_measurement_destroy(NULL);
}

/* One malformed input: the status, the file name and line in the message,
 * a word of what was expected, and *out untouched. */
typedef struct bad_case {
  const char *what;
  const char *text;
  int line;
  const char *expect; /* a fragment of the message */
} bad_case;

#define HEAD                                                                                   \
  "# tubedem-measurement 1\n# outer_diameter_mm = 16\n# wall_mm = 1.49\n"                     \
  "# youngs_modulus_Pa = 3.38e9\n# mass_per_m_kg = 0.094\n# support_radius_mm = 10\n"         \
  "# plunger_radius_mm = 10\n"
#define COLS "test,span_mm,rate_mm_s,time_s,displacement_mm,force_N\n"

static const bad_case bad_cases[] = {
    {"empty file", "", 1, "tubedem-measurement 1"},
    {"bad first line", "# tubedem-measurement 2\n", 1, "expected exactly"},
    {"missing key", "# tubedem-measurement 1\n# outer_diameter_mm = 16\n# youngs_modulus_Pa = 1e9\n"
                    "# mass_per_m_kg = 1\n# support_radius_mm = 1\n# plunger_radius_mm = 1\n" COLS
                    "a,200,1,0,0,0\n",
     7, "wall_mm"},
    {"non-numeric header", HEAD "# poisson = abc\n" COLS "a,200,1,0,0,0\n", 8, "decimal number"},
    {"inf in header", HEAD "# noise_N = inf\n" COLS "a,200,1,0,0,0\n", 8, "decimal number"},
    {"empty value", HEAD "# poisson =\n" COLS "a,200,1,0,0,0\n", 8, "empty value"},
    {"repeated key", HEAD "# wall_mm = 1\n" COLS "a,200,1,0,0,0\n", 8, "repeats"},
    {"wall thicker than radius",
     "# tubedem-measurement 1\n# outer_diameter_mm = 16\n# wall_mm = 8.01\n"
     "# youngs_modulus_Pa = 3.38e9\n# mass_per_m_kg = 0.094\n# support_radius_mm = 10\n"
     "# plunger_radius_mm = 10\n" COLS "a,200,1,0,0,0\n",
     3, "at most the outer radius"},
    {"missing column", HEAD "test,span_mm,rate_mm_s,displacement_mm\na,200,1,0\n", 8,
     "no column 'force_N'"},
    {"repeated column", HEAD "test,span_mm,rate_mm_s,force_N,displacement_mm,force_N\n", 8,
     "twice"},
    {"NaN force", HEAD COLS "a,200,1,0,0,0\na,200,1,0.1,0.1,nan\n", 10, "decimal number"},
    {"non-numeric field", HEAD COLS "a,200,1,0,0,0\na,200,1,0.1,0.1,1.2.3\n", 10,
     "decimal number"},
    {"hexadecimal number", HEAD COLS "a,200,1,0,0,0x10\n", 9, "decimal number"},
    {"empty field", HEAD COLS "a,200,1,0,,0\n", 9, "field 5 is empty"},
    {"too few fields", HEAD COLS "a,200,1,0,0,0\na,200,1,0.1\n", 10, "expected 6"},
    {"time out of order", HEAD COLS "a,200,1,0,0,0\na,200,1,0.2,0.1,1\na,200,1,0.1,0.2,2\n", 11,
     "time order"},
    {"test not contiguous",
     HEAD COLS "a,200,1,0,0,0\nb,200,1,0,0,0\na,200,1,0.1,0.1,1\n", 11, "contiguous"},
    {"span changes", HEAD COLS "a,200,1,0,0,0\na,300,1,0.1,0.1,1\n", 10, "constant within a test"},
    {"rate changes", HEAD COLS "a,200,1,0,0,0\na,200,2,0.1,0.1,1\n", 10, "constant within a test"},
    {"negative span", HEAD COLS "a,-200,1,0,0,0\n", 9, "both > 0"},
    {"truncated last line", HEAD COLS "a,200,1,0,0,0\na,200,1,0.1,0.1,1", 10, "truncated"},
    {"no data rows", HEAD COLS, 9, "at least one data row"},
    {"no table", HEAD, 8, "column row"},
    {"key after the table", HEAD COLS "a,200,1,0,0,0\n# poisson = 0.3\n", 10, "before the table"},
    {"bad test name", HEAD COLS "a b,200,1,0,0,0\n", 9, "identifier"},
    {"blank line", HEAD COLS "a,200,1,0,0,0\n\na,200,1,0.1,0.1,1\n", 10, "empty line"},
};

static void test_rejections(void **state)
{
  (void)state;
  for (size_t i = 0; i < sizeof bad_cases / sizeof bad_cases[0]; i++) {
    const bad_case *c = &bad_cases[i];
    tubedem_measurement *sentinel = (tubedem_measurement *)(uintptr_t)0x1234, *m = sentinel;
    tubedem_error err;
    tubedem_status s = tubedem_measurement_parse(c->text, strlen(c->text), "bad.csv", &m, &err);
    char where[64];
    snprintf(where, sizeof where, "bad.csv:%d:", c->line);
    if (s != TUBEDEM_E_PARSE || strncmp(err.message, where, strlen(where)) != 0 ||
        !strstr(err.message, c->expect))
      fprintf(stderr, "case '%s': status %d, message '%s' (wanted '%s' ... '%s')\n", c->what,
              (int)s, err.message, where, c->expect);
    assert_int_equal(s, TUBEDEM_E_PARSE);
    assert_int_equal(err.status, TUBEDEM_E_PARSE);
    assert_memory_equal(err.message, where, strlen(where));
    assert_non_null(strstr(err.message, c->expect));
    assert_ptr_equal(m, sentinel); /* nothing half-read */
  }
}

static void test_crlf_and_missing_file(void **state)
{
  (void)state;
  const char *crlf = "# tubedem-measurement 1\r\n# outer_diameter_mm = 16\r\n# wall_mm = 1.49\r\n"
                     "# youngs_modulus_Pa = 3.38e9\r\n# mass_per_m_kg = 0.094\r\n"
                     "# support_radius_mm = 10\r\n# plunger_radius_mm = 10\r\n"
                     "test,span_mm,rate_mm_s,displacement_mm,force_N\r\na,200,1,0,0\r\n";
  tubedem_measurement *m = parse_ok(crlf);
  assert_null(m->tests[0].time); /* no time column */
  tubedem_measurement_destroy(m);
  tubedem_error err;
  m = NULL;
  assert_int_equal(tubedem_measurement_read("/nonexistent/dir/x.csv", &m, &err), TUBEDEM_E_IO);
  assert_null(m);
  assert_non_null(strstr(err.message, "/nonexistent/dir/x.csv"));
  assert_int_equal(tubedem_measurement_parse(NULL, 3, "x", &m, &err), TUBEDEM_E_INVALID);
}

/* The writer's last line is "# end"; a file cut at a line boundary reads
 * (complete = 0) and is refused with TUBEDEM_MEASUREMENT_REQUIRE_END; a
 * line after "# end" is refused; old files without it read. */
static void test_end_line(void **state)
{
  (void)state;
  char path[] = "/tmp/tubedem_meas_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  tubedem_measurement *m = parse_ok(good), *back = NULL;
  assert_int_equal(m->complete, 0); /* the text has no "# end" */
  tubedem_error err;
  assert_int_equal(tubedem_measurement_write(m, path, &err), TUBEDEM_OK);
  char *text = slurp(path);
  size_t n = strlen(text);
  assert_true(n > 6 && !strcmp(text + n - 6, "# end\n"));
  assert_int_equal(tubedem_measurement_read_with(path, TUBEDEM_MEASUREMENT_REQUIRE_END, &back,
                                                 &err),
                   TUBEDEM_OK);
  assert_int_equal(back->complete, 1);
  tubedem_measurement_destroy(back);
  /* cut after every line but the first eleven (still a readable table) */
  int cuts = 0;
  for (size_t at = n - 6; at > 0; at--) {
    if (text[at - 1] != '\n')
      continue;
    back = NULL;
    tubedem_status s = tubedem_measurement_parse(text, at, "cut.csv", &back, &err);
    if (s != TUBEDEM_OK)
      break; /* cut into the header: refused anyway */
    assert_int_equal(back->complete, 0);
    tubedem_measurement_destroy(back);
    tubedem_measurement *sentinel = (tubedem_measurement *)(uintptr_t)0x1234, *x = sentinel;
    assert_int_equal(tubedem_measurement_parse_with(text, at, "cut.csv",
                                                    TUBEDEM_MEASUREMENT_REQUIRE_END, &x, &err),
                     TUBEDEM_E_PARSE);
    assert_non_null(strstr(err.message, "'# end'"));
    assert_ptr_equal(x, sentinel);
    cuts++;
  }
  assert_true(cuts >= 6); /* every data row of the file */
  /* a line after "# end": a damaged or concatenated file */
  char *twice = malloc(2 * n + 1);
  memcpy(twice, text, n);
  memcpy(twice + n, text, n + 1);
  back = NULL;
  assert_int_equal(tubedem_measurement_parse(twice, 2 * n, "twice.csv", &back, &err),
                   TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "after '# end'"));
  assert_null(back);
  assert_int_equal(tubedem_measurement_parse_with(text, n, "x", 0x100, &back, &err),
                   TUBEDEM_E_INVALID);
  free(twice);
  free(text);
  tubedem_measurement_destroy(m);
  remove(path);
}

/* Text values: a carriage return, a line break or another control
 * character, or blanks at an end, would not read back as written: refused
 * by the reader (with the line), the setters and the writer's check; a tab
 * inside, '=' and bytes above 127 round-trip. */
static void test_text_values(void **state)
{
  (void)state;
  static const char *const bad_values[] = {"PVC\r16", "a\x01b", "tail\x7f"};
  for (size_t i = 0; i < 3; i++) {
    char text[1024];
    snprintf(text, sizeof text, "%s# material = %s\n" COLS "a,200,1,0,0,0\n", HEAD,
             bad_values[i]);
    tubedem_measurement *m = NULL;
    tubedem_error err;
    assert_int_equal(tubedem_measurement_parse(text, strlen(text), "cr.csv", &m, &err),
                     TUBEDEM_E_PARSE);
    assert_non_null(strstr(err.message, "cr.csv:8:"));
    assert_non_null(strstr(err.message, "control character"));
    snprintf(text, sizeof text, "%s# lab = %s\n" COLS "a,200,1,0,0,0\n", HEAD, bad_values[i]);
    assert_int_equal(tubedem_measurement_parse(text, strlen(text), "cr.csv", &m, &err),
                     TUBEDEM_E_PARSE);
    assert_null(m);
  }
  tubedem_measurement *m = parse_ok(good), *back = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_measurement_set_material(m, "a\rb"), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_measurement_set_material(m, " padded"), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_measurement_set_extra(m, "lab", "x\ny", &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_measurement_set_extra(m, "lab", "x ", &err), TUBEDEM_E_INVALID);
  assert_string_equal(m->material, "PVC 16 x 1.49"); /* unchanged */
  const char *odd = "Cu\t= 8 \xc3\x97 0.64";
  assert_int_equal(tubedem_measurement_set_material(m, odd), TUBEDEM_OK);
  assert_int_equal(tubedem_measurement_set_extra(m, "lab", "", &err), TUBEDEM_OK);
  char path[] = "/tmp/tubedem_meas_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(tubedem_measurement_write(m, path, &err), TUBEDEM_OK);
  assert_int_equal(tubedem_measurement_read(path, &back, &err), TUBEDEM_OK);
  assert_string_equal(back->material, odd);
  assert_string_equal(back->extra[0].value, "");
  /* a value changed behind the setters is caught before anything is written */
  free(back->material);
  back->material = strdup("a\rb");
  assert_int_equal(tubedem_measurement_write(back, path, &err), TUBEDEM_E_INVALID);
  assert_non_null(strstr(err.message, "material"));
  tubedem_measurement_destroy(back);
  tubedem_measurement_destroy(m);
  remove(path);
}

/* Larger than TUBEDEM_MEASUREMENT_MAX_BYTES: refused with the limit named,
 * without reading past it (/dev/zero never ends). */
static void test_size_limit(void **state)
{
  (void)state;
  tubedem_measurement *m = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_measurement_read("/dev/zero", &m, &err), TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "TUBEDEM_MEASUREMENT_MAX_BYTES"));
  assert_null(m);
  const char one = '#';
  assert_int_equal(tubedem_measurement_parse(&one, (size_t)TUBEDEM_MEASUREMENT_MAX_BYTES + 1,
                                             "big.csv", &m, &err),
                   TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "big.csv"));
}

/* A file of n tests (one row each) or of n unknown keys. */
static char *many(size_t n, int keys, size_t *len)
{
  size_t cap = 256 + 48 * n + sizeof HEAD + sizeof COLS;
  char *s = malloc(cap), *p = s;
  p += sprintf(p, "%s", HEAD);
  for (size_t i = 0; keys && i < n; i++)
    p += sprintf(p, "# key_%zu = v%zu\n", i, i);
  p += sprintf(p, "%s", COLS);
  for (size_t i = 0; i < (keys ? 1 : n); i++)
    p += sprintf(p, "t%zu,200,1,0,0,0\n", i);
  *len = (size_t)(p - s);
  return s;
}

static double cpu_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The least CPU time of 5 rounds of reading (and, to /dev/null, writing) a
 * file of n tests or keys. */
static double parse_time(size_t n, int keys)
{
  size_t len;
  char *text = many(n, keys, &len);
  double best = 1e30;
  for (int r = 0; r < 5; r++) {
    tubedem_measurement *m = NULL;
    tubedem_error err;
    double t0 = cpu_now();
    tubedem_status s = tubedem_measurement_parse(text, len, "many.csv", &m, &err);
    if (s == TUBEDEM_OK)
      s = tubedem_measurement_write(m, "/dev/null", &err);
    double t = cpu_now() - t0;
    if (s != TUBEDEM_OK)
      fail_msg("%s", err.message);
    assert_int_equal(keys ? m->n_extra : m->n_tests, n);
    tubedem_measurement_destroy(m);
    if (t < best)
      best = t;
  }
  free(text);
  return best;
}

/* Reading and writing n tests or keys takes time linear in n: four times
 * the tests take less than 8 times as long (a linear parser 4, the
 * quadratic one this replaces 16: 80 000 tests took 16.7 s). */
static void test_linear_time(void **state)
{
  (void)state;
  for (int keys = 0; keys < 2; keys++) {
    double t1 = parse_time(5000, keys), t4 = parse_time(20000, keys);
    print_message("%s: 5000 in %.2f ms, 20000 in %.2f ms, ratio %.2f\n", keys ? "keys" : "tests",
                  1e3 * t1, 1e3 * t4, t4 / t1);
    assert_true(t4 / t1 < 8.0);
  }
}

/* The per-test columns: each test its own geometry and preload, constant
 * within the test, the header's value where a test has none; written back
 * as read; bad values named with their line. */
static void test_per_test_columns(void **state)
{
  (void)state;
  static const char *const own =
      "# tubedem-measurement 1\n"
      "# outer_diameter_mm = 3.3\n"
      "# wall_mm = 1.6\n"
      "# youngs_modulus_Pa = 1.8e8\n"
      "# mass_per_m_kg = 0.008\n"
      "# support_radius_mm = 2.5\n"
      "# plunger_radius_mm = 2.5\n"
      "# tube_length_mm = 40\n"
      "test,span_mm,rate_mm_s,displacement_mm,force_N,outer_diameter_mm,wall_mm,preload_N\n"
      "s1,17,0.0167,0.0,0.37,4.0,1.9,0.37\n"
      "s1,17,0.0167,0.1,0.90,4.0,1.9,0.37\n"
      "s2,17,0.0167,0.0,0.20,2.8,1.3,0.2\n"
      "s2,17,0.0167,0.1,0.41,2.8,1.3,0.2\n";
  tubedem_measurement *m = parse_ok(own);
  assert_double_equal(m->tests[0].outer_diameter, 4.0e-3, 1e-16);
  assert_double_equal(m->tests[1].wall, 1.3e-3, 1e-16);
  assert_double_equal(m->tests[0].preload, 0.37, 1e-15);
  assert_true(isnan(m->tests[0].youngs_modulus) && isnan(m->tests[1].tube_length));
  assert_double_equal(tubedem_measurement_get_outer_diameter(m, 1), 2.8e-3, 1e-16);
  assert_double_equal(tubedem_measurement_get_youngs_modulus(m, 1), 1.8e8, 1e-6);
  assert_double_equal(tubedem_measurement_get_tube_length(m, 0), 0.04, 1e-16);
  /* the mass per metre follows the wall's area: (2^2 - 0.1^2) / (1.65^2 - 0.05^2) */
  double ratio = (2.0 * 2.0 - 0.1 * 0.1) / (1.65 * 1.65 - 0.05 * 0.05);
  assert_double_equal(tubedem_measurement_get_mass_per_length(m, 0), 0.008 * ratio, 1e-12);
  /* the bending test of a test is made of its own geometry */
  tubedem_bend_def d;
  tubedem_bend_def_init(&d, sizeof d);
  tubedem_error err;
  assert_int_equal(tubedem_bend_def_from_measurement(m, 1, 1, &d, &err), TUBEDEM_OK);
  assert_double_equal(d.tube.outer_diameter, 2.8e-3, 1e-16);
  assert_double_equal(d.tube.wall, 1.3e-3, 1e-16);
  /* written and read back: the same values, the same columns */
  char path[] = "/tmp/tubedem_meas_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(tubedem_measurement_write(m, path, &err), TUBEDEM_OK);
  tubedem_measurement *back = NULL;
  assert_int_equal(tubedem_measurement_read(path, &back, &err), TUBEDEM_OK);
  char *text = slurp(path);
  assert_non_null(strstr(text, ",outer_diameter_mm,wall_mm,preload_N\n"));
  assert_null(strstr(text, "youngs_modulus_Pa,")); /* no test has its own: no column */
  free(text);
  for (size_t i = 0; i < 2; i++) {
    assert_double_equal(back->tests[i].outer_diameter, m->tests[i].outer_diameter, 1e-15);
    assert_double_equal(back->tests[i].wall, m->tests[i].wall, 1e-15);
    assert_double_equal(back->tests[i].preload, m->tests[i].preload, 1e-12);
  }
  tubedem_measurement_destroy(back);
  tubedem_measurement_destroy(m);
  remove(path);
  /* rejected, the line named: a value that changes within a test, a wall as
   * thick as the test's own radius, a negative preload */
  static const struct {
    const char *row2, *where, *expect;
  } bad[] = {
      {"s1,17,0.0167,0.1,0.90,4.1,1.9,0.37\n", "x.csv:11:", "constant within a test"},
      {"s1,17,0.0167,0.1,0.90,4.0,2.0,0.37\n", "x.csv:11:", "constant within a test"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char t[2048];
    const char *cut = strstr(own, "s1,17,0.0167,0.1");
    snprintf(t, sizeof t, "%.*s%s", (int)(cut - own), own, bad[i].row2);
    tubedem_measurement *x = NULL;
    assert_int_equal(tubedem_measurement_parse(t, strlen(t), "x.csv", &x, &err), TUBEDEM_E_PARSE);
    assert_null(x);
    assert_non_null(strstr(err.message, bad[i].where));
    assert_non_null(strstr(err.message, bad[i].expect));
  }
  static const char *const thick =
      "# tubedem-measurement 1\n# outer_diameter_mm = 3.3\n# wall_mm = 1.6\n"
      "# youngs_modulus_Pa = 1.8e8\n# mass_per_m_kg = 0.008\n# support_radius_mm = 2.5\n"
      "# plunger_radius_mm = 2.5\n"
      "test,span_mm,rate_mm_s,displacement_mm,force_N,wall_mm,preload_N\n"
      "s1,17,0.0167,0.0,0.37,1.66,0.3\n";
  tubedem_measurement *x = NULL;
  assert_int_equal(tubedem_measurement_parse(thick, strlen(thick), "t.csv", &x, &err),
                   TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "t.csv:9:"));
  assert_non_null(strstr(err.message, "wall_mm"));
  /* a wall of exactly the radius is a solid rod (a root, a fibre), accepted */
  static const char *const solid =
      "# tubedem-measurement 1\n# outer_diameter_mm = 3.939\n# wall_mm = 1.9695\n"
      "# youngs_modulus_Pa = 1.1e8\n# mass_per_m_kg = 0.012\n# support_radius_mm = 2.5\n"
      "# plunger_radius_mm = 2.5\n"
      "test,span_mm,rate_mm_s,displacement_mm,force_N\n"
      "s1,17,0.0167,0.0,0.37\n";
  if (tubedem_measurement_parse(solid, strlen(solid), "s.csv", &x, &err) != TUBEDEM_OK)
    fail_msg("a solid rod refused: %s", err.message);
  tubedem_measurement_destroy(x);
  x = NULL;
  static const char *const neg =
      "# tubedem-measurement 1\n# outer_diameter_mm = 3.3\n# wall_mm = 1.6\n"
      "# youngs_modulus_Pa = 1.8e8\n# mass_per_m_kg = 0.008\n# support_radius_mm = 2.5\n"
      "# plunger_radius_mm = 2.5\n"
      "test,span_mm,rate_mm_s,displacement_mm,force_N,preload_N\n"
      "s1,17,0.0167,0.0,0.37,-0.3\n";
  assert_int_equal(tubedem_measurement_parse(neg, strlen(neg), "n.csv", &x, &err),
                   TUBEDEM_E_PARSE);
  assert_non_null(strstr(err.message, "n.csv:9:"));
  assert_non_null(strstr(err.message, "preload_N"));
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_read_fields),
      cmocka_unit_test(test_per_test_columns),
      cmocka_unit_test(test_round_trip),
      cmocka_unit_test(test_long_name_round_trip),
      cmocka_unit_test(test_build_and_write),
      cmocka_unit_test(test_rejections),
      cmocka_unit_test(test_crlf_and_missing_file),
      cmocka_unit_test(test_end_line),
      cmocka_unit_test(test_text_values),
      cmocka_unit_test(test_size_limit),
      cmocka_unit_test(test_linear_time),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
