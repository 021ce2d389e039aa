/*
 * The model file (version 1): a calibrated parameter set and its extensions,
 * checked, read and written. Running a test with a model is
 * src/ext/model_bend.c.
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
#include "io/text.h"
#include "tubedem/file.h"
#include "tubedem/host.h"
#include "tubedem/model_file.h"

static const double DEG = 3.14159265358979323846 / 180.0;

tubedem_status tubedem_model_init(tubedem_model *m, size_t struct_size)
{
  if (!m || struct_size < sizeof *m)
    return TUBEDEM_E_INVALID;
  memset(m, 0, sizeof *m);
  m->struct_size = sizeof *m;
  tubedem_bending_params_init(&m->bending, sizeof m->bending);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      m->ext[e][k] = pi.neutral;
    }
  return TUBEDEM_OK;
}

tubedem_status tubedem_model_check(const tubedem_model *m, tubedem_error *err)
{
  if (!m || m->struct_size < sizeof *m)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model is NULL or not initialised");
  const tubedem_bending_params *b = &m->bending;
  if (!(isfinite(b->kb) && b->kb > 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model kb = %g N/m: expected > 0", b->kb);
  if (!(isfinite(b->p_ov) && b->p_ov >= 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model p_ov = %g 1/m^2: expected >= 0",
                             b->p_ov);
  if (!(isfinite(b->theta_b) && b->theta_b >= 0 && isfinite(b->theta_b2) &&
        b->theta_b2 > b->theta_b))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "model theta_b = %g, theta_b2 = %g deg: expected 0 <= theta_b < "
                             "theta_b2",
                             b->theta_b / DEG, b->theta_b2 / DEG);
  if (!(isfinite(b->b) && b->b > 0) || !(isfinite(b->b2) && b->b2 > 0))
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model b = %g, b2 = %g: expected both > 0",
                             b->b, b->b2);
  if (m->extensions >> TUBEDEM_EXT_COUNT)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model extensions mask 0x%x: unknown bits",
                             m->extensions);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(m->extensions & (1u << e)))
      continue;
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      double v = m->ext[e][k];
      if (!(v >= pi.lo && v <= pi.hi))
        return tubedem_error_set(err, TUBEDEM_E_INVALID,
                                 "model %s.%s = %g: expected %g ... %g", tubedem_extension_name(e),
                                 pi.key, v / pi.to_si, pi.lo / pi.to_si, pi.hi / pi.to_si);
    }
  }
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Text                                                                     */
/* ------------------------------------------------------------------------ */



static const char *const base_keys[6] = {"kb_N_m",       "p_ov_per_m2", "theta_b_deg",
                                         "b",            "theta_b2_deg", "b2_rad"};

typedef struct mparse {
  const char *name;
  int line;
  tubedem_error *err;
} mparse;

static tubedem_status merr(mparse *p, const char *fmt, ...) TUBEDEM_PRINTF(2, 3);
static tubedem_status merr(mparse *p, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  tubedem_status s = tubedem_i_line_error(p->err, p->name, p->line, fmt, ap);
  va_end(ap);
  return s;
}

static tubedem_status model_parse(const char *text, size_t len, const char *name,
                                  tubedem_model *out, tubedem_error *err)
{
  mparse p = {name ? name : "(text)", 0, err};
  tubedem_model m;
  tubedem_model_init(&m, sizeof m);
  int seen_base[6] = {0}, seen_law = 0, seen_ext_list = 0;
  int seen_ext[TUBEDEM_EXT_COUNT][TUBEDEM_EXT_MAX_PARAMS] = {{0}};
  double vals[6] = {0};
  size_t pos = 0;
  char line[1024];
  tubedem_status st = TUBEDEM_OK;
  while (pos < len) {
    size_t end = pos;
    while (end < len && text[end] != '\n')
      end++;
    p.line++;
    size_t n = end - pos;
    if (n >= sizeof line) {
      return merr(&p, "a line of %zu characters: expected at most %zu", n, sizeof line - 1);
    }
    memcpy(line, text + pos, n);
    line[n] = '\0';
    pos = end + 1;
    if (strlen(line) != n)
      return merr(&p, "a NUL byte: expected text");
    if (p.line == 1) {
      char *t = tubedem_i_trim(line);
      /* a later version is named as written: its digits, not an int they
       * may not fit (99999999999 was reported as 1215752191) */
      static const char head[] = "# tubedem-model ";
      const char *v = t + sizeof head - 1;
      size_t nd = strspn(v, "0123456789");
      const char *r = v + strspn(v, "0"); /* the digits past leading zeros */
      if (!strncmp(t, head, sizeof head - 1) && nd && !v[nd] &&
          (strlen(r) > 1 || (r[0] > '0' + TUBEDEM_MODEL_FORMAT_VERSION && r[0] <= '9')))
        return merr(&p, "model format version %.40s: this library reads version %d", v,
                    TUBEDEM_MODEL_FORMAT_VERSION);
      if (strcmp(t, "# tubedem-model 1") != 0)
        return merr(&p, "first line '%.60s': expected exactly '# tubedem-model 1'", t);
      continue;
    }
    char *s = tubedem_i_trim(line);
    if (!*s || *s == '#')
      continue;
    char *eq = strchr(s, '=');
    if (!eq)
      return merr(&p, "'%.60s': expected 'key = value'", s);
    *eq = '\0';
    char *key = tubedem_i_trim(s), *value = tubedem_i_trim(eq + 1);
    if (!*value)
      return merr(&p, "key '%s' has an empty value: expected a value", key);
    if (!strcmp(key, "law")) {
      if (seen_law++)
        return merr(&p, "key 'law' repeats: expected each key once");
      if (strcmp(value, "combined") != 0)
        return merr(&p, "law = %s: expected 'combined' (the only law of version 1)", value);
      continue;
    }
    if (!strcmp(key, "extensions")) {
      if (seen_ext_list++)
        return merr(&p, "key 'extensions' repeats: expected each key once");
      if (!strcmp(value, "none"))
        continue;
      char *save = value;
      for (;;) {
        char *comma = strchr(save, ',');
        if (comma)
          *comma = '\0';
        char *id = tubedem_i_trim(save);
        int e = tubedem_extension_find(id);
        if (e < 0)
          return merr(&p, "extension '%s': expected one of rig_compliance, seating, "
                          "plastic_hinge, viscoelastic, pre_peak_yield, support_friction, "
                          "plastic_denting",
                      id);
        if (m.extensions & (1u << e))
          return merr(&p, "extension '%s' listed twice", id);
        m.extensions |= 1u << e;
        if (!comma)
          break;
        save = comma + 1;
      }
      continue;
    }
    double v;
    int bk = -1;
    for (int k = 0; k < 6; k++)
      if (!strcmp(key, base_keys[k]))
        bk = k;
    if (bk >= 0) {
      if (seen_base[bk]++)
        return merr(&p, "key '%s' repeats: expected each key once", key);
      if (!tubedem_i_parse_number(value, &v))
        return merr(&p, "%s = '%.40s': expected a finite decimal number", key, value);
      vals[bk] = v;
      continue;
    }
    char *dot = strchr(key, '.');
    if (dot) {
      *dot = '\0';
      int e = tubedem_extension_find(key);
      const char *pk = dot + 1;
      int k = -1;
      tubedem_extension_param_info pi;
      for (int j = 0; e >= 0 && j < tubedem_extension_param_count(e); j++) {
        tubedem_extension_param(e, j, &pi);
        if (!strcmp(pi.key, pk))
          k = j;
      }
      if (e < 0 || k < 0) {
        *dot = '.';
        return merr(&p, "unknown key '%s': expected a key of model format 1", key);
      }
      tubedem_extension_param(e, k, &pi);
      if (seen_ext[e][k]++)
        return merr(&p, "key '%s.%s' repeats: expected each key once", key, pk);
      if (!tubedem_i_parse_number(value, &v))
        return merr(&p, "%s.%s = '%.40s': expected a finite decimal number", key, pk, value);
      if (!(v * pi.to_si >= pi.lo && v * pi.to_si <= pi.hi))
        return merr(&p, "%s.%s = %s: expected %g ... %g", key, pk, value, pi.lo / pi.to_si,
                    pi.hi / pi.to_si);
      m.ext[e][k] = v * pi.to_si;
      continue;
    }
    return merr(&p, "unknown key '%s': expected a key of model format 1", key);
  }
  p.line++;
  if (p.line == 1)
    return merr(&p, "empty file: expected the first line '# tubedem-model 1'");
  if (!seen_law)
    return merr(&p, "end of file: missing 'law = combined'");
  for (int k = 0; k < 6; k++)
    if (!seen_base[k])
      return merr(&p, "end of file: missing key '%s'", base_keys[k]);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    for (int k = 0; k < tubedem_extension_param_count(e); k++)
      if (seen_ext[e][k] && !(m.extensions & (1u << e)))
        return merr(&p, "end of file: parameters of '%s' given but it is not in 'extensions'",
                    tubedem_extension_name(e));
  m.bending.kb = vals[0];
  m.bending.p_ov = vals[1];
  m.bending.theta_b = vals[2] * DEG;
  m.bending.b = vals[3];
  m.bending.theta_b2 = vals[4] * DEG;
  m.bending.b2 = vals[5];
  tubedem_error e2;
  st = tubedem_model_check(&m, &e2);
  if (st != TUBEDEM_OK)
    return tubedem_error_set(err, TUBEDEM_E_PARSE, "%s: %s", p.name, e2.message);
  *out = m;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

tubedem_status tubedem_model_parse(const char *text, size_t len, const char *name,
                                   tubedem_model *out, tubedem_error *err)
{
  if (!out || out->struct_size < sizeof *out || (!text && len))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "model_parse: NULL argument or model not initialised");
  /* numbers in the C locale, whatever the caller's */
  td_locale_scope loc;
  if (!tubedem_i_c_locale_enter(&loc))
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "%s: out of memory (the C locale)",
                             name ? name : "(text)");
  tubedem_status s = model_parse(text, len, name, out, err);
  tubedem_i_c_locale_leave(&loc);
  return s;
}

tubedem_status tubedem_model_read(const char *path, tubedem_model *model, tubedem_error *err)
{
  if (!path || !model)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model_read: NULL argument");
  FILE *f = fopen(path, "rb");
  if (!f)
    return tubedem_error_set(err, TUBEDEM_E_IO, "%s: cannot open: %s", path, strerror(errno));
  char buf[65536];
  size_t len = fread(buf, 1, sizeof buf, f);
  int bad = ferror(f), more = !feof(f) && fgetc(f) != EOF;
  fclose(f);
  if (bad)
    return tubedem_error_set(err, TUBEDEM_E_IO, "%s: read error", path);
  if (more)
    return tubedem_error_set(err, TUBEDEM_E_PARSE, "%s: longer than %zu bytes: not a model file",
                             path, sizeof buf);
  return tubedem_model_parse(buf, len, path, model, err);
}

tubedem_status tubedem_model_write(const tubedem_model *m, const char *path, const char *comment,
                                   tubedem_error *err)
{
  if (!path)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "model_write: path is NULL");
  tubedem_status s = tubedem_model_check(m, err);
  if (s != TUBEDEM_OK)
    return s;
  tubedem_file *f;
  TD_TRY(tubedem_file_open(path, &f, err));
  /* each call's failure is kept by the file and reported by the commit */
  tubedem_file_printf(f, "# tubedem-model 1\n");
  if (comment) {
    const char *c = comment;
    while (*c) {
      const char *nl = strchr(c, '\n');
      size_t n = nl ? (size_t)(nl - c) : strlen(c);
      tubedem_file_printf(f, "# %.*s\n", (int)n, c);
      c += n + (nl ? 1 : 0);
    }
  }
  const tubedem_bending_params *b = &m->bending;
  tubedem_file_printf(f, "law = combined\n");
  tubedem_file_printf(f, "kb_N_m = %.10g\n", b->kb);
  tubedem_file_printf(f, "p_ov_per_m2 = %.10g\n", b->p_ov);
  tubedem_file_printf(f, "theta_b_deg = %.10g\n", b->theta_b / DEG);
  tubedem_file_printf(f, "b = %.10g\n", b->b);
  tubedem_file_printf(f, "theta_b2_deg = %.10g\n", b->theta_b2 / DEG);
  tubedem_file_printf(f, "b2_rad = %.10g\n", b->b2);
  tubedem_file_printf(f, "extensions = ");
  int any = 0;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if (m->extensions & (1u << e))
      tubedem_file_printf(f, "%s%s", any++ ? ", " : "", tubedem_extension_name(e));
  tubedem_file_printf(f, "%s\n", any ? "" : "none");
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(m->extensions & (1u << e)))
      continue;
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      tubedem_file_printf(f, "%s.%s = %.10g\n", tubedem_extension_name(e), pi.key,
                          m->ext[e][k] / pi.to_si);
    }
  }
  return tubedem_file_commit(f, err);
}
