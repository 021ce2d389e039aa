/*
 * The measured-data interchange format (version 1): reader and writer.
 *
 * The reader works on the whole text in memory and builds a fresh object;
 * only when every line has been accepted is it handed to the caller, so a
 * failure leaves nothing half-read. Test names and unknown keys are found
 * through hash indexes kept beside the public struct and the arrays grow by
 * doubling, so n tests or keys read in O(n) time.
 *
 * About 1100 lines, against the project's 600: the reader, the builders
 * (create, add_test, set_extra) and the checks share one set of name, key
 * and range rules and the object's private layout; split, a dozen helpers
 * and that layout would move to an internal header for no reader's gain.
 */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/check.h"
#include "io/c_locale.h"
#include "io/name_index.h"
#include "io/text.h"
#include "tubedem/file.h"
#include "tubedem/measurement.h"

/* ------------------------------------------------------------------------ */
/* Small helpers                                                            */
/* ------------------------------------------------------------------------ */

static char *dup_range(const char *s, size_t n)
{
  char *p = malloc(n + 1);
  if (p) {
    memcpy(p, s, n);
    p[n] = '\0';
  }
  return p;
}

static char *dup_str(const char *s) { return dup_range(s, strlen(s)); }

static int is_ident_char(int c) { return isalnum(c) || c == '_' || c == '-' || c == '.'; }

static int valid_test_name(const char *s)
{
  if (!*s)
    return 0;
  for (; *s; s++)
    if (!is_ident_char((unsigned char)*s))
      return 0;
  return 1;
}

static int valid_key(const char *s)
{
  if (!(isalpha((unsigned char)*s) || *s == '_'))
    return 0;
  for (; *s; s++)
    if (!(isalnum((unsigned char)*s) || *s == '_'))
      return 0;
  return 1;
}


/* A text value (material, an unknown key's value) that the file holds as
 * it is: the reader trims blanks at both ends and ends a line at CR LF, so
 * a value with a control character (a tab apart) or with blanks at an end
 * would not read back as written. NULL when fine, else why not. */
static const char *text_value_error(const char *s)
{
  size_t n = strlen(s);
  if (n && (s[0] == ' ' || s[0] == '\t' || s[n - 1] == ' ' || s[n - 1] == '\t'))
    return "spaces or tabs at its start or end";
  for (; *s; s++)
    if (((unsigned char)*s < 0x20 && *s != '\t') || *s == 0x7f)
      return "a control character (a line break, a carriage return, ...)";
  return NULL;
}

/* ------------------------------------------------------------------------ */
/* Object                                                                   */
/* ------------------------------------------------------------------------ */

/* The library's allocation of a measurement: the public struct first, then
 * the capacities of its arrays and the name indexes. Every measurement
 * comes from tubedem_measurement_create() (the header says so). */
typedef struct meas_obj {
  tubedem_measurement pub;
  size_t cap_tests, cap_extra;
  tubedem_i_index test_ix, extra_ix;
} meas_obj;

static meas_obj *obj_of(tubedem_measurement *m) { return (meas_obj *)(void *)m; }

static const char *test_name_at(const void *ctx, size_t i)
{
  return ((const tubedem_measurement *)ctx)->tests[i].name;
}

static const char *extra_key_at(const void *ctx, size_t i)
{
  return ((const tubedem_measurement *)ctx)->extra[i].key;
}

/* Room for one more element in an array of n with capacity *cap. */
static int grow(void **arr, size_t *cap, size_t n, size_t elem)
{
  if (n < *cap)
    return 1;
  size_t c = *cap ? 2 * *cap : 8;
  if (c > SIZE_MAX / elem)
    return 0;
  void *p = realloc(*arr, c * elem);
  if (!p)
    return 0;
  *arr = p;
  *cap = c;
  return 1;
}

tubedem_status tubedem_measurement_create(tubedem_measurement **out)
{
  if (!out)
    return TUBEDEM_E_INVALID;
  meas_obj *o = calloc(1, sizeof *o);
  if (!o)
    return TUBEDEM_E_NOMEM;
  tubedem_measurement *m = &o->pub;
  m->struct_size = sizeof *m;
  m->poisson = 0.3;
  m->friction_support = 0.4;
  *out = m;
  return TUBEDEM_OK;
}

static void free_test(tubedem_measurement_test *t)
{
  free(t->name);
  free(t->time);
  free(t->displacement);
  free(t->force);
}

void tubedem_measurement_destroy(tubedem_measurement *m)
{
  if (!m)
    return;
  free(m->material);
  for (size_t i = 0; i < m->n_extra; i++) {
    free(m->extra[i].key);
    free(m->extra[i].value);
  }
  free(m->extra);
  for (size_t i = 0; i < m->n_tests; i++)
    free_test(&m->tests[i]);
  free(m->tests);
  tubedem_i_index_free(&obj_of(m)->test_ix);
  tubedem_i_index_free(&obj_of(m)->extra_ix);
  free(obj_of(m));
}

tubedem_status tubedem_measurement_set_material(tubedem_measurement *m, const char *material)
{
  if (!m || (material && text_value_error(material)))
    return TUBEDEM_E_INVALID;
  char *p = NULL;
  if (material && !(p = dup_str(material)))
    return TUBEDEM_E_NOMEM;
  free(m->material);
  m->material = p;
  return TUBEDEM_OK;
}

double tubedem_measurement_get_outer_diameter(const tubedem_measurement *m, size_t i)
{
  if (!m || i >= m->n_tests)
    return NAN;
  return isfinite(m->tests[i].outer_diameter) ? m->tests[i].outer_diameter : m->outer_diameter;
}

double tubedem_measurement_get_wall(const tubedem_measurement *m, size_t i)
{
  if (!m || i >= m->n_tests)
    return NAN;
  return isfinite(m->tests[i].wall) ? m->tests[i].wall : m->wall;
}

double tubedem_measurement_get_youngs_modulus(const tubedem_measurement *m, size_t i)
{
  if (!m || i >= m->n_tests)
    return NAN;
  return isfinite(m->tests[i].youngs_modulus) ? m->tests[i].youngs_modulus : m->youngs_modulus;
}

/* The area of a wall t thick of a tube of outer diameter D, over pi. */
static double wall_area(double D, double t) { return 0.25 * D * D - (0.5 * D - t) * (0.5 * D - t); }

double tubedem_measurement_get_mass_per_length(const tubedem_measurement *m, size_t i)
{
  if (!m || i >= m->n_tests)
    return NAN;
  double a0 = wall_area(m->outer_diameter, m->wall);
  double a = wall_area(tubedem_measurement_get_outer_diameter(m, i), tubedem_measurement_get_wall(m, i));
  return a0 > 0 ? m->mass_per_length * a / a0 : m->mass_per_length;
}

double tubedem_measurement_get_tube_length(const tubedem_measurement *m, size_t i)
{
  if (!m || i >= m->n_tests)
    return NAN;
  if (isfinite(m->tests[i].tube_length))
    return m->tests[i].tube_length;
  return m->tube_length > 0 ? m->tube_length
                            : m->tests[i].span + 2.0 * tubedem_measurement_get_outer_diameter(m, i);
}

/* The known header keys; file units in their names. */
enum {
  K_MATERIAL,
  K_D,
  K_WALL,
  K_E,
  K_POISSON,
  K_MASS,
  K_SUPPORT,
  K_PLUNGER,
  K_FRICTION,
  K_LENGTH,
  K_NOISE,
  K_COUNT
};
static const char *const key_names[K_COUNT] = {
    "material",          "outer_diameter_mm", "wall_mm",          "youngs_modulus_Pa",
    "poisson",           "mass_per_m_kg",     "support_radius_mm", "plunger_radius_mm",
    "friction_support",  "tube_length_mm",    "noise_N"};
static const int key_required[K_COUNT] = {0, 1, 1, 1, 0, 1, 1, 1, 0, 0, 0};

static int known_key(const char *key)
{
  for (int k = 0; k < K_COUNT; k++)
    if (!strcmp(key, key_names[k]))
      return k;
  return -1;
}

static size_t find_extra(const tubedem_measurement *m, const char *key)
{
  return tubedem_i_index_find(&obj_of((tubedem_measurement *)m)->extra_ix, key, extra_key_at, m);
}

static tubedem_status add_extra(tubedem_measurement *m, const char *key, const char *value,
                                int line)
{
  size_t at = find_extra(m, key);
  if (at != TUBEDEM_I_NOT_FOUND) {
    char *v = dup_str(value);
    if (!v)
      return TUBEDEM_E_NOMEM;
    free(m->extra[at].value);
    m->extra[at].value = v;
    m->extra[at].line = line;
    return TUBEDEM_OK;
  }
  meas_obj *o = obj_of(m);
  void *arr = m->extra;
  int room = grow(&arr, &o->cap_extra, m->n_extra, sizeof *m->extra);
  m->extra = arr;
  char *k = room ? dup_str(key) : NULL, *v = k ? dup_str(value) : NULL;
  if (v) {
    tubedem_measurement_extra *e = &m->extra[m->n_extra];
    e->key = k;
    e->value = v;
    e->line = line;
    if (tubedem_i_index_add(&o->extra_ix, m->n_extra, extra_key_at, m)) {
      m->n_extra++;
      return TUBEDEM_OK;
    }
  }
  free(k);
  free(v);
  return TUBEDEM_E_NOMEM;
}

tubedem_status tubedem_measurement_set_extra(tubedem_measurement *m, const char *key,
                                             const char *value, tubedem_error *err)
{
  if (!m || !key || !value)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "set_extra: NULL argument");
  if (!valid_key(key) || known_key(key) >= 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "set_extra: key '%s': expected an identifier that is not a known key",
                             key);
  const char *why = text_value_error(value);
  if (why)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "set_extra: value of '%s' has %s: expected text that reads back as "
                             "written",
                             key, why);
  tubedem_status s = add_extra(m, key, value, 0);
  if (s != TUBEDEM_OK)
    return tubedem_error_set(err, s, "set_extra: out of memory");
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* The index of the test named name, or TUBEDEM_I_NOT_FOUND. */
static size_t find_test(const tubedem_measurement *m, const char *name)
{
  return tubedem_i_index_find(&obj_of((tubedem_measurement *)m)->test_ix, name, test_name_at, m);
}

tubedem_status tubedem_measurement_add_test(tubedem_measurement *m, const char *name, double span,
                                            double rate, size_t n, const double *time,
                                            const double *displacement, const double *force,
                                            tubedem_error *err)
{
  if (!m || !name || !displacement || !force)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "add_test: NULL argument");
  if (!valid_test_name(name))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "add_test: name '%s': expected letters, digits, '_', '-', '.'", name);
  if (find_test(m, name) != TUBEDEM_I_NOT_FOUND)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "add_test: test '%s' exists already", name);
  if (!(isfinite(span) && span > 0) || !(isfinite(rate) && rate > 0) || n == 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "add_test '%s': span = %g m, rate = %g m/s, n = %zu: expected "
                             "span > 0, rate > 0, n >= 1",
                             name, span, rate, n);
  for (size_t i = 0; i < n; i++) {
    if (!isfinite(displacement[i]) || !isfinite(force[i]) || (time && !isfinite(time[i])))
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "add_test '%s': sample %zu is not finite", name, i);
    if (time && i > 0 && time[i] < time[i - 1])
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "add_test '%s': time[%zu] = %g s < time[%zu] = %g s: expected "
                               "time order",
                               name, i, time[i], i - 1, time[i - 1]);
  }
  tubedem_measurement_test t;
  memset(&t, 0, sizeof t);
  t.name = dup_str(name);
  t.span = span;
  t.rate = rate;
  t.n = n;
  t.outer_diameter = t.wall = t.youngs_modulus = t.tube_length = t.preload = NAN;
  t.displacement = malloc(n * sizeof(double));
  t.force = malloc(n * sizeof(double));
  if (time)
    t.time = malloc(n * sizeof(double));
  meas_obj *o = obj_of(m);
  int ok = t.name && t.displacement && t.force && (!time || t.time);
  if (ok) {
    void *arr = m->tests;
    ok = grow(&arr, &o->cap_tests, m->n_tests, sizeof *m->tests);
    m->tests = arr;
  }
  if (ok) {
    m->tests[m->n_tests] = t;
    ok = tubedem_i_index_add(&o->test_ix, m->n_tests, test_name_at, m);
  }
  if (!ok) {
    free_test(&t);
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "add_test: out of memory");
  }
  memcpy(t.displacement, displacement, n * sizeof(double));
  memcpy(t.force, force, n * sizeof(double));
  if (time)
    memcpy(t.time, time, n * sizeof(double));
  m->n_tests++;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Checking                                                                 */
/* ------------------------------------------------------------------------ */

/* Range check of one header value (SI); name is the file's key. */
static const char *header_range_error(int k, double v, const tubedem_measurement *m)
{
  switch (k) {
  case K_D:
  case K_E:
  case K_MASS:
  case K_SUPPORT:
  case K_PLUNGER:
  case K_LENGTH:
  case K_NOISE:
    return v > 0 ? NULL : "a value > 0";
  case K_WALL:
    if (!(v > 0))
      return "a value > 0";
    if (m->outer_diameter > 0 && !(v <= 0.5 * m->outer_diameter))
      return "a wall at most the outer radius (outer_diameter_mm / 2; equal: a solid rod)";
    return NULL;
  case K_POISSON:
    return (v > -1 && v < 0.5) ? NULL : "-1 < value < 0.5";
  case K_FRICTION:
    return v >= 0 ? NULL : "a value >= 0";
  default:
    return NULL;
  }
}

/* What is wrong with test i's own values (NULL: nothing); NaN is "none". */
static const char *per_test_error(const tubedem_measurement *m, size_t i)
{
  const tubedem_measurement_test *t = &m->tests[i];
  const double D = tubedem_measurement_get_outer_diameter(m, i);
  if (!isnan(t->outer_diameter) && !(isfinite(t->outer_diameter) && t->outer_diameter > 0))
    return "outer_diameter_mm: expected a finite value > 0";
  if (!isnan(t->wall) && !(isfinite(t->wall) && t->wall > 0 && t->wall <= 0.5 * D))
    return "wall_mm: expected a wall at most the outer radius (outer_diameter_mm / 2; equal: a "
           "solid rod)";
  if (isnan(t->wall) && !(m->wall <= 0.5 * D))
    return "outer_diameter_mm: expected at least twice the header's wall_mm";
  if (!isnan(t->youngs_modulus) && !(isfinite(t->youngs_modulus) && t->youngs_modulus > 0))
    return "youngs_modulus_Pa: expected a finite value > 0";
  if (!isnan(t->tube_length) && !(isfinite(t->tube_length) && t->tube_length > t->span))
    return "tube_length_mm: expected longer than span_mm";
  if (!isnan(t->preload) && !(isfinite(t->preload) && t->preload >= 0))
    return "preload_N: expected a finite value >= 0";
  return NULL;
}

tubedem_status tubedem_measurement_check(const tubedem_measurement *m, tubedem_error *err)
{
  if (!m)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement is NULL");
  const double vals[K_COUNT] = {0,
                                m->outer_diameter,
                                m->wall,
                                m->youngs_modulus,
                                m->poisson,
                                m->mass_per_length,
                                m->support_radius,
                                m->plunger_radius,
                                m->friction_support,
                                m->tube_length > 0 ? m->tube_length : 1,
                                m->noise > 0 ? m->noise : 1};
  for (int k = 1; k < K_COUNT; k++) {
    const char *why = isfinite(vals[k]) ? header_range_error(k, vals[k], m) : "a finite value";
    if (why)
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement %s = %g (SI): expected %s",
                               key_names[k], vals[k], why);
  }
  if (m->tube_length < 0 || m->noise < 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "measurement tube_length or noise < 0: expected > 0, or 0 for absent");
  if (m->n_tests == 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement has no tests");
  const char *why = m->material ? text_value_error(m->material) : NULL;
  if (why)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "measurement material has %s: expected text that reads back as written",
                             why);
  for (size_t i = 0; i < m->n_extra; i++) {
    const tubedem_measurement_extra *e = &m->extra[i];
    if (!e->key || !e->value || !valid_key(e->key) || known_key(e->key) >= 0)
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement extra key %zu is malformed", i);
    if ((why = text_value_error(e->value)))
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "measurement key '%s' has %s: expected text that reads back as "
                               "written",
                               e->key, why);
  }
  /* names checked afresh (the caller may have changed them): an index of
   * its own, so that the check is linear too */
  tubedem_i_index seen = {NULL, 0, 0};
  tubedem_status st = TUBEDEM_OK;
  for (size_t i = 0; i < m->n_tests && st == TUBEDEM_OK; i++) {
    const char *name = m->tests[i].name;
    if (!name || !valid_test_name(name))
      st = tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement test %zu is malformed", i);
    else if (tubedem_i_index_find(&seen, name, test_name_at, m) != TUBEDEM_I_NOT_FOUND)
      st = tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement test name '%s' repeats", name);
    else if (!tubedem_i_index_add(&seen, i, test_name_at, m))
      st = tubedem_error_set(err, TUBEDEM_E_NOMEM, "measurement check: out of memory");
  }
  tubedem_i_index_free(&seen);
  if (st != TUBEDEM_OK)
    return st;
  for (size_t i = 0; i < m->n_tests; i++) {
    const tubedem_measurement_test *t = &m->tests[i];
    if (!t->name || !valid_test_name(t->name) || t->n == 0 || !(t->span > 0) || !(t->rate > 0) ||
        !isfinite(t->span) || !isfinite(t->rate) || !t->displacement || !t->force)
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement test %zu is malformed", i);
    if (m->tube_length > 0 && !isfinite(t->tube_length) && !(m->tube_length > t->span))
      return tubedem_error_set(err, TUBEDEM_E_INVALID,
                               "tube_length %g m: expected longer than test '%s''s span %g m",
                               m->tube_length, t->name, t->span);
    const char *pt = per_test_error(m, i);
    if (pt)
      return tubedem_error_set(err, TUBEDEM_E_INVALID, "test '%s': %s", t->name, pt);
    for (size_t j = 0; j < t->n; j++) {
      if (!isfinite(t->displacement[j]) || !isfinite(t->force[j]) ||
          (t->time && !isfinite(t->time[j])))
        return tubedem_error_set(err, TUBEDEM_E_INVALID, "test '%s' sample %zu is not finite",
                                 t->name, j);
      if (t->time && j > 0 && t->time[j] < t->time[j - 1])
        return tubedem_error_set(err, TUBEDEM_E_INVALID,
                                 "test '%s' sample %zu: time %g s before the previous %g s",
                                 t->name, j, t->time[j], t->time[j - 1]);
    }
  }
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Parsing                                                                  */
/* ------------------------------------------------------------------------ */

enum { C_TEST, C_SPAN, C_RATE, C_TIME, C_DISP, C_FORCE, C_OD, C_WALL, C_E, C_LEN, C_PRE, C_COUNT };
static const char *const col_names[C_COUNT] = {
    "test",    "span_mm",           "rate_mm_s",      "time_s",   "displacement_mm", "force_N",
    "outer_diameter_mm", "wall_mm", "youngs_modulus_Pa", "tube_length_mm", "preload_N"};
/* The optional per-test columns, C_OD to C_PRE: their factor to SI. */
static const double col_si[C_COUNT] = {0, 0, 0, 0, 0, 0, 1e-3, 1e-3, 1.0, 1e-3, 1.0};
enum { C_FIRST_OWN = C_OD, N_OWN = C_COUNT - C_OD };

/* A growing array of doubles. */
typedef struct dvec {
  double *v;
  size_t n, cap;
} dvec;

static int dvec_push(dvec *a, double x)
{
  if (a->n == a->cap) {
    size_t c = a->cap ? 2 * a->cap : 256;
    double *p = realloc(a->v, c * sizeof *p);
    if (!p)
      return 0;
    a->v = p;
    a->cap = c;
  }
  a->v[a->n++] = x;
  return 1;
}

typedef struct parser {
  const char *name;
  tubedem_error *err;
  tubedem_measurement *m;
  unsigned flags;
  int line;
  int end_line; /* the line of "# end", 0 before it */
  /* the test being read */
  char *cur;
  double cur_span, cur_rate;
  double cur_own[N_OWN]; /* the test's per-test columns, SI; NaN where absent */
  int cur_first;
  dvec t, d, f;
} parser;

#define PERR(P, ...) perr((P), __VA_ARGS__)
static tubedem_status perr(parser *p, const char *fmt, ...) TUBEDEM_PRINTF(2, 3);

static tubedem_status perr(parser *p, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  tubedem_status s = tubedem_i_line_error(p->err, p->name, p->line, fmt, ap);
  va_end(ap);
  return s;
}

/* Close the test being read: copy its samples into the object. */
static tubedem_status flush_test(parser *p, int has_time)
{
  if (!p->cur)
    return TUBEDEM_OK;
  tubedem_status s = tubedem_measurement_add_test(p->m, p->cur, p->cur_span, p->cur_rate, p->d.n,
                                                  has_time ? p->t.v : NULL, p->d.v, p->f.v, NULL);
  if (s != TUBEDEM_OK)
    return s == TUBEDEM_E_NOMEM ? tubedem_error_set(p->err, s, "%s: out of memory", p->name)
                                : PERR(p, "test '%s' rejected", p->cur);
  tubedem_measurement_test *t = &p->m->tests[p->m->n_tests - 1];
  t->first_line = p->cur_first;
  t->outer_diameter = p->cur_own[C_OD - C_FIRST_OWN];
  t->wall = p->cur_own[C_WALL - C_FIRST_OWN];
  t->youngs_modulus = p->cur_own[C_E - C_FIRST_OWN];
  t->tube_length = p->cur_own[C_LEN - C_FIRST_OWN];
  t->preload = p->cur_own[C_PRE - C_FIRST_OWN];
  const char *why = per_test_error(p->m, p->m->n_tests - 1);
  if (why) {
    /* reported at the test's first row, where its values were read */
    p->line = p->cur_first;
    return PERR(p, "test '%s': %s", t->name, why);
  }
  free(p->cur);
  p->cur = NULL;
  p->t.n = p->d.n = p->f.n = 0;
  return TUBEDEM_OK;
}

static tubedem_status parse_text(parser *p, const char *text, size_t len)
{
  tubedem_measurement *m = p->m;
  int seen[K_COUNT] = {0};
  int col[C_COUNT];
  int ncols = 0, in_table = 0;
  for (int c = 0; c < C_COUNT; c++)
    col[c] = -1;
  char **fields = NULL;
  char *buf = NULL;
  tubedem_status st = TUBEDEM_OK;
  size_t pos = 0;
  p->line = 0;
  /* The file must not be empty. */
  if (len == 0) {
    p->line = 1;
    return PERR(p, "empty file: expected the first line '# tubedem-measurement 1'");
  }
  while (pos < len && st == TUBEDEM_OK) {
    size_t end = pos;
    while (end < len && text[end] != '\n')
      end++;
    int has_newline = end < len;
    p->line++;
    size_t n = end - pos;
    if (n && text[pos + n - 1] == '\r')
      n--; /* CRLF files from spreadsheet exports */
    free(buf);
    buf = dup_range(text + pos, n);
    if (!buf) {
      st = tubedem_error_set(p->err, TUBEDEM_E_NOMEM, "%s: out of memory", p->name);
      break;
    }
    if (memchr(text + pos, '\0', n)) {
      st = PERR(p, "a NUL byte: expected text");
      break;
    }
    pos = end + 1;
    if (p->line == 1) {
      if (strcmp(buf, "# tubedem-measurement 1") != 0) {
        st = PERR(p, "first line '%.60s': expected exactly '# tubedem-measurement 1'", buf);
        break;
      }
      continue;
    }
    if (p->end_line) {
      st = PERR(p, "a line after '# end' (line %d): expected the end of the file there",
                p->end_line);
      break;
    }
    if (!has_newline) {
      st = PERR(p, "the last line has no end of line: the file looks truncated (expected every "
                   "line, the last too, to end with a newline)");
      break;
    }
    char *s = tubedem_i_trim(buf);
    if (!strcmp(s, "# end")) {
      p->end_line = p->line; /* the writer's last line: the file is whole */
      continue;
    }
    if (*s == '#') {
      /* "# key = value" before the table; any other '#' line is a comment. */
      char *body = tubedem_i_trim(s + 1);
      char *eq = strchr(body, '=');
      if (!eq)
        continue;
      *eq = '\0';
      char *key = tubedem_i_trim(body), *value = tubedem_i_trim(eq + 1);
      if (!valid_key(key))
        continue; /* prose that happens to hold '=' */
      if (in_table) {
        st = PERR(p, "header key '%s' after the column row: expected keys before the table", key);
        break;
      }
      int k = known_key(key);
      const char *bad_text = k < 0 || k == K_MATERIAL ? text_value_error(value) : NULL;
      if (bad_text) {
        st = PERR(p, "the value of '%s' has %s: expected text", key, bad_text);
        break;
      }
      if (k < 0) {
        size_t at = find_extra(m, key);
        if (at != TUBEDEM_I_NOT_FOUND) {
          st = PERR(p, "key '%s' repeats (first on line %d): expected one line per key", key,
                    m->extra[at].line);
          break;
        }
        if (add_extra(m, key, value, p->line) != TUBEDEM_OK)
          st = tubedem_error_set(p->err, TUBEDEM_E_NOMEM, "%s: out of memory", p->name);
        continue;
      }
      if (seen[k]) {
        st = PERR(p, "key '%s' repeats (first on line %d): expected one line per key", key,
                  seen[k]);
        break;
      }
      seen[k] = p->line;
      if (k == K_MATERIAL) {
        if (tubedem_measurement_set_material(m, value) != TUBEDEM_OK)
          st = tubedem_error_set(p->err, TUBEDEM_E_NOMEM, "%s: out of memory", p->name);
        continue;
      }
      double v;
      if (!*value) {
        st = PERR(p, "key '%s' has an empty value: expected a number", key);
        break;
      }
      if (!tubedem_i_parse_number(value, &v)) {
        st = PERR(p, "%s = '%.40s': expected a finite decimal number", key, value);
        break;
      }
      /* file units to SI */
      double si = v;
      if (k == K_D || k == K_WALL || k == K_SUPPORT || k == K_PLUNGER || k == K_LENGTH)
        si = v * 1e-3;
      const char *why = header_range_error(k, si, m);
      if (!why && k == K_D && m->wall > 0 && !(m->wall < 0.5 * si))
        why = "an outer radius larger than wall_mm";
      if (why) {
        st = PERR(p, "%s = %s: expected %s", key, value, why);
        break;
      }
      switch (k) {
      case K_D: m->outer_diameter = si; break;
      case K_WALL: m->wall = si; break;
      case K_E: m->youngs_modulus = si; break;
      case K_POISSON: m->poisson = si; break;
      case K_MASS: m->mass_per_length = si; break;
      case K_SUPPORT: m->support_radius = si; break;
      case K_PLUNGER: m->plunger_radius = si; break;
      case K_FRICTION: m->friction_support = si; break;
      case K_LENGTH: m->tube_length = si; break;
      case K_NOISE: m->noise = si; break;
      default: break;
      }
      continue;
    }
    if (!*s) {
      st = PERR(p, "an empty line: expected a header line, the column row or a data row");
      break;
    }
    /* split on commas */
    int nf = 1;
    for (char *c = s; *c; c++)
      nf += *c == ',';
    free(fields);
    fields = malloc((size_t)nf * sizeof *fields);
    if (!fields) {
      st = tubedem_error_set(p->err, TUBEDEM_E_NOMEM, "%s: out of memory", p->name);
      break;
    }
    {
      int i = 0;
      char *c = s;
      fields[i++] = c;
      for (; *c; c++)
        if (*c == ',') {
          *c = '\0';
          fields[i++] = c + 1;
        }
      for (i = 0; i < nf; i++)
        fields[i] = tubedem_i_trim(fields[i]);
    }
    if (!in_table) {
      /* the column row; every required key must have come by now */
      for (int k = 0; k < K_COUNT; k++)
        if (key_required[k] && !seen[k]) {
          st = PERR(p, "missing header key '%s': expected '# %s = value' before the column row",
                    key_names[k], key_names[k]);
          break;
        }
      if (st != TUBEDEM_OK)
        break;
      ncols = nf;
      for (int i = 0; i < nf; i++) {
        for (int c = 0; c < C_COUNT; c++)
          if (!strcmp(fields[i], col_names[c])) {
            if (col[c] >= 0) {
              st = PERR(p, "column '%s' appears twice: expected each column once", col_names[c]);
              break;
            }
            col[c] = i;
          }
        if (st != TUBEDEM_OK)
          break;
      }
      for (int c = 0; c < C_COUNT && st == TUBEDEM_OK; c++)
        if (c != C_TIME && c < C_FIRST_OWN && col[c] < 0)
          st = PERR(p, "no column '%s': expected the columns test, span_mm, rate_mm_s, "
                       "displacement_mm, force_N in any order (time_s and the per-test "
                       "outer_diameter_mm, wall_mm, youngs_modulus_Pa, tube_length_mm, "
                       "preload_N optional)",
                    col_names[c]);
      in_table = 1;
      continue;
    }
    if (nf != ncols) {
      st = PERR(p, "%d fields: expected %d, as in the column row", nf, ncols);
      break;
    }
    for (int i = 0; i < nf; i++)
      if (!*fields[i]) {
        st = PERR(p, "field %d is empty: expected a value", i + 1);
        break;
      }
    if (st != TUBEDEM_OK)
      break;
    const char *name = fields[col[C_TEST]];
    if (!valid_test_name(name)) {
      st = PERR(p, "test '%.40s': expected an identifier (letters, digits, '_', '-', '.')", name);
      break;
    }
    double v[C_COUNT] = {0};
    for (int c = 1; c < C_COUNT; c++) {
      if (col[c] < 0)
        continue;
      if (!tubedem_i_parse_number(fields[col[c]], &v[c])) {
        st = PERR(p, "%s = '%.40s': expected a finite decimal number", col_names[c],
                  fields[col[c]]);
        break;
      }
    }
    if (st != TUBEDEM_OK)
      break;
    if (!(v[C_SPAN] > 0) || !(v[C_RATE] > 0)) {
      st = PERR(p, "span_mm = %g, rate_mm_s = %g: expected both > 0", v[C_SPAN], v[C_RATE]);
      break;
    }
    double span = v[C_SPAN] * 1e-3, rate = v[C_RATE] * 1e-3;
    if (!p->cur || strcmp(p->cur, name) != 0) {
      size_t prev = find_test(m, name);
      if (prev != TUBEDEM_I_NOT_FOUND) {
        st = PERR(p, "test '%s' again, after its rows that started on line %d: expected the rows "
                     "of one test to be contiguous",
                  name, m->tests[prev].first_line);
        break;
      }
      if ((st = flush_test(p, col[C_TIME] >= 0)) != TUBEDEM_OK)
        break;
      if (m->tube_length > 0 && !(m->tube_length > span)) {
        st = PERR(p, "span_mm = %g: expected shorter than tube_length_mm = %g", v[C_SPAN],
                  m->tube_length * 1e3);
        break;
      }
      p->cur = dup_str(name);
      if (!p->cur) {
        st = tubedem_error_set(p->err, TUBEDEM_E_NOMEM, "%s: out of memory", p->name);
        break;
      }
      p->cur_span = span;
      p->cur_rate = rate;
      for (int c = C_FIRST_OWN; c < C_COUNT; c++)
        p->cur_own[c - C_FIRST_OWN] = col[c] >= 0 ? v[c] * col_si[c] : NAN;
      p->cur_first = p->line;
    } else {
      /* the same text for the same value is not required, the same value is */
      if (span != p->cur_span || rate != p->cur_rate) {
        st = PERR(p, "span_mm = %g, rate_mm_s = %g in test '%s': expected %g and %g as on line "
                     "%d (constant within a test)",
                  v[C_SPAN], v[C_RATE], name, p->cur_span * 1e3, p->cur_rate * 1e3,
                  p->cur_first);
        break;
      }
      for (int c = C_FIRST_OWN; c < C_COUNT && st == TUBEDEM_OK; c++)
        if (col[c] >= 0 && v[c] * col_si[c] != p->cur_own[c - C_FIRST_OWN])
          st = PERR(p, "%s = %g in test '%s': expected %g as on line %d (constant within a test)",
                    col_names[c], v[c], name, p->cur_own[c - C_FIRST_OWN] / col_si[c],
                    p->cur_first);
      if (st != TUBEDEM_OK)
        break;
      if (col[C_TIME] >= 0 && v[C_TIME] < p->t.v[p->t.n - 1]) {
        st = PERR(p, "time_s = %g in test '%s': expected >= %g of the previous row (rows in time "
                     "order)",
                  v[C_TIME], name, p->t.v[p->t.n - 1]);
        break;
      }
    }
    if (!dvec_push(&p->d, v[C_DISP] * 1e-3) || !dvec_push(&p->f, v[C_FORCE]) ||
        (col[C_TIME] >= 0 && !dvec_push(&p->t, v[C_TIME]))) {
      st = tubedem_error_set(p->err, TUBEDEM_E_NOMEM, "%s: out of memory", p->name);
      break;
    }
  }
  free(buf);
  free(fields);
  if (st != TUBEDEM_OK)
    return st;
  p->line++;
  if (!in_table) {
    for (int k = 0; k < K_COUNT; k++)
      if (key_required[k] && !seen[k])
        return PERR(p, "end of file: missing header key '%s' and the table (expected "
                       "'# %s = value', then the column row and data rows)",
                    key_names[k], key_names[k]);
    return PERR(p, "end of file: expected the column row and data rows");
  }
  if (!p->cur)
    return PERR(p, "end of file after the column row: expected at least one data row");
  if (!p->end_line && (p->flags & TUBEDEM_MEASUREMENT_REQUIRE_END))
    return PERR(p, "end of file without the line '# end': the file may be cut short (a file "
                   "written by tubedem ends with it)");
  m->complete = p->end_line > 0;
  return flush_test(p, col[C_TIME] >= 0);
}

tubedem_status tubedem_measurement_parse_with(const char *text, size_t len, const char *name,
                                              unsigned flags, tubedem_measurement **out,
                                              tubedem_error *err)
{
  if (!out || (!text && len))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement_parse: NULL argument");
  if (flags & ~(unsigned)TUBEDEM_MEASUREMENT_REQUIRE_END)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement_parse: flags 0x%x: unknown bits",
                             flags);
  parser p;
  memset(&p, 0, sizeof p);
  p.name = name ? name : "(text)";
  p.err = err;
  p.flags = flags;
  if (len > TUBEDEM_MEASUREMENT_MAX_BYTES)
    return tubedem_error_set(err, TUBEDEM_E_PARSE,
                             "%s: %zu bytes: expected at most %llu (the format's limit, "
                             "TUBEDEM_MEASUREMENT_MAX_BYTES)",
                             p.name, len, (unsigned long long)TUBEDEM_MEASUREMENT_MAX_BYTES);
  td_locale_scope loc;
  if (!tubedem_i_c_locale_enter(&loc))
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "%s: out of memory (the C locale)", p.name);
  tubedem_status s = tubedem_measurement_create(&p.m);
  if (s != TUBEDEM_OK)
    s = tubedem_error_set(err, s, "%s: out of memory", p.name);
  else
    s = parse_text(&p, text ? text : "", len);
  tubedem_i_c_locale_leave(&loc);
  free(p.cur);
  free(p.t.v);
  free(p.d.v);
  free(p.f.v);
  if (s != TUBEDEM_OK) {
    tubedem_measurement_destroy(p.m);
    return s;
  }
  *out = p.m;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

tubedem_status tubedem_measurement_parse(const char *text, size_t len, const char *name,
                                         tubedem_measurement **out, tubedem_error *err)
{
  return tubedem_measurement_parse_with(text, len, name, 0, out, err);
}

tubedem_status tubedem_measurement_read_with(const char *path, unsigned flags,
                                             tubedem_measurement **out, tubedem_error *err)
{
  if (!path || !out)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement_read: NULL argument");
  FILE *f = fopen(path, "rb");
  if (!f)
    return tubedem_error_set(err, TUBEDEM_E_IO, "%s: cannot open: %s", path, strerror(errno));
  /* at most one byte past the limit: enough to know the file is too long,
   * whatever it is (/dev/zero) */
  const size_t limit = (size_t)TUBEDEM_MEASUREMENT_MAX_BYTES + 1;
  char *text = NULL;
  size_t len = 0, cap = 0;
  for (;;) {
    if (len == cap) {
      size_t c = cap ? 2 * cap : 65536;
      if (c > limit)
        c = limit;
      if (c == cap)
        break;
      char *t = realloc(text, c);
      if (!t) {
        free(text);
        fclose(f);
        return tubedem_error_set(err, TUBEDEM_E_NOMEM, "%s: out of memory", path);
      }
      text = t;
      cap = c;
    }
    size_t got = fread(text + len, 1, cap - len, f);
    len += got;
    if (got == 0)
      break;
  }
  int bad = ferror(f);
  fclose(f);
  if (bad) {
    free(text);
    return tubedem_error_set(err, TUBEDEM_E_IO, "%s: read error", path);
  }
  if (len >= limit) {
    free(text);
    return tubedem_error_set(err, TUBEDEM_E_PARSE,
                             "%s: longer than %llu bytes: expected a measurement file within the "
                             "format's limit (TUBEDEM_MEASUREMENT_MAX_BYTES)",
                             path, (unsigned long long)TUBEDEM_MEASUREMENT_MAX_BYTES);
  }
  tubedem_status s = tubedem_measurement_parse_with(text, len, path, flags, out, err);
  free(text);
  return s;
}

tubedem_status tubedem_measurement_read(const char *path, tubedem_measurement **out,
                                        tubedem_error *err)
{
  return tubedem_measurement_read_with(path, 0, out, err);
}

/* ------------------------------------------------------------------------ */
/* Writing                                                                  */
/* ------------------------------------------------------------------------ */

tubedem_status tubedem_measurement_write(const tubedem_measurement *m, const char *path,
                                         tubedem_error *err)
{
  if (!path)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "measurement_write: path is NULL");
  tubedem_status s = tubedem_measurement_check(m, err);
  if (s != TUBEDEM_OK)
    return s;
  tubedem_file *f;
  TD_TRY(tubedem_file_open(path, &f, err));
  tubedem_file_printf(f, "# tubedem-measurement 1\n");
  if (m->material)
    tubedem_file_printf(f, "# material = %s\n", m->material);
  tubedem_file_printf(f, "# outer_diameter_mm = %.10g\n", m->outer_diameter * 1e3);
  tubedem_file_printf(f, "# wall_mm = %.10g\n", m->wall * 1e3);
  tubedem_file_printf(f, "# youngs_modulus_Pa = %.10g\n", m->youngs_modulus);
  tubedem_file_printf(f, "# poisson = %.10g\n", m->poisson);
  tubedem_file_printf(f, "# mass_per_m_kg = %.10g\n", m->mass_per_length);
  tubedem_file_printf(f, "# support_radius_mm = %.10g\n", m->support_radius * 1e3);
  tubedem_file_printf(f, "# plunger_radius_mm = %.10g\n", m->plunger_radius * 1e3);
  tubedem_file_printf(f, "# friction_support = %.10g\n", m->friction_support);
  if (m->tube_length > 0)
    tubedem_file_printf(f, "# tube_length_mm = %.10g\n", m->tube_length * 1e3);
  if (m->noise > 0)
    tubedem_file_printf(f, "# noise_N = %.10g\n", m->noise);
  for (size_t i = 0; i < m->n_extra; i++)
    tubedem_file_printf(f, "# %s = %s\n", m->extra[i].key, m->extra[i].value);
  int has_time = 1;
  for (size_t i = 0; i < m->n_tests; i++)
    has_time &= m->tests[i].time != NULL;
  /* the per-test columns: a geometry column when any test has its own value
   * (the others are written with the header's, which reads back the same),
   * preload_N when every test has one (an absent preload is estimated) */
  int own[N_OWN] = {0};
  for (size_t i = 0; i < m->n_tests; i++) {
    const tubedem_measurement_test *t = &m->tests[i];
    own[C_OD - C_FIRST_OWN] |= !isnan(t->outer_diameter);
    own[C_WALL - C_FIRST_OWN] |= !isnan(t->wall);
    own[C_E - C_FIRST_OWN] |= !isnan(t->youngs_modulus);
    own[C_LEN - C_FIRST_OWN] |= !isnan(t->tube_length);
  }
  own[C_PRE - C_FIRST_OWN] = 1;
  for (size_t i = 0; i < m->n_tests; i++)
    own[C_PRE - C_FIRST_OWN] &= !isnan(m->tests[i].preload);
  tubedem_file_printf(f, "%s", has_time ? "test,span_mm,rate_mm_s,time_s,displacement_mm,force_N"
                                        : "test,span_mm,rate_mm_s,displacement_mm,force_N");
  for (int c = C_FIRST_OWN; c < C_COUNT; c++)
    if (own[c - C_FIRST_OWN])
      tubedem_file_printf(f, ",%s", col_names[c]);
  tubedem_file_printf(f, "\n");
  /* every write is checked by the file (a failure sticks and the commit
   * reports it); stop early once one has failed */
  s = TUBEDEM_OK;
  for (size_t i = 0; i < m->n_tests && s == TUBEDEM_OK; i++) {
    const tubedem_measurement_test *t = &m->tests[i];
    const double span = t->span * 1e3, rate = t->rate * 1e3;
    const double vals[N_OWN] = {tubedem_measurement_get_outer_diameter(m, i) * 1e3,
                                tubedem_measurement_get_wall(m, i) * 1e3,
                                tubedem_measurement_get_youngs_modulus(m, i),
                                tubedem_measurement_get_tube_length(m, i) * 1e3, t->preload};
    for (size_t j = 0; j < t->n && s == TUBEDEM_OK; j++) {
      if (has_time)
        s = tubedem_file_printf(f, "%s,%.10g,%.10g,%.10g,%.10g,%.10g", t->name, span, rate,
                                t->time[j], t->displacement[j] * 1e3, t->force[j]);
      else
        s = tubedem_file_printf(f, "%s,%.10g,%.10g,%.10g,%.10g", t->name, span, rate,
                                t->displacement[j] * 1e3, t->force[j]);
      for (int c = 0; c < N_OWN && s == TUBEDEM_OK; c++)
        if (own[c])
          s = tubedem_file_printf(f, ",%.10g", vals[c]);
      if (s == TUBEDEM_OK)
        s = tubedem_file_printf(f, "\n");
    }
  }
  /* the last line: a reader can tell the file is whole */
  tubedem_file_printf(f, "# end\n");
  return tubedem_file_commit(f, err);
}
