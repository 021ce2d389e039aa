/*
 * libFuzzer harness: the measurement reader (measurement.h).
 *
 * Invariants, for any input:
 *  - a refused input leaves *out untouched and says why (TUBEDEM_E_PARSE or
 *    TUBEDEM_E_NOMEM, a message);
 *  - an accepted one is written back by tubedem_measurement_write() (the
 *    writer takes whatever the reader takes), reads back with
 *    TUBEDEM_MEASUREMENT_REQUIRE_END as the same tests, names, text values
 *    and counts, with numbers equal to 10 significant digits, and written
 *    again gives the same bytes.
 */
#include "fuzz_common.h"

static void same(const tubedem_measurement *a, const tubedem_measurement *b)
{
  if (a->n_tests != b->n_tests || a->n_extra != b->n_extra)
    FUZZ_FAIL("counts: %zu tests, %zu keys, read back %zu, %zu", a->n_tests, a->n_extra,
              b->n_tests, b->n_extra);
  if ((a->material == NULL) != (b->material == NULL) ||
      (a->material && strcmp(a->material, b->material) != 0))
    FUZZ_FAIL("material changed");
  const double ha[] = {a->outer_diameter, a->wall, a->youngs_modulus, a->poisson,
                       a->mass_per_length, a->support_radius, a->plunger_radius,
                       a->friction_support, a->tube_length, a->noise};
  const double hb[] = {b->outer_diameter, b->wall, b->youngs_modulus, b->poisson,
                       b->mass_per_length, b->support_radius, b->plunger_radius,
                       b->friction_support, b->tube_length, b->noise};
  for (size_t k = 0; k < sizeof ha / sizeof ha[0]; k++)
    if (!fuzz_close(ha[k], hb[k]))
      FUZZ_FAIL("header value %zu: %.17g read back as %.17g", k, ha[k], hb[k]);
  for (size_t i = 0; i < a->n_extra; i++)
    if (strcmp(a->extra[i].key, b->extra[i].key) || strcmp(a->extra[i].value, b->extra[i].value))
      FUZZ_FAIL("key %zu changed", i);
  for (size_t i = 0; i < a->n_tests; i++) {
    const tubedem_measurement_test *s = &a->tests[i], *t = &b->tests[i];
    if (strcmp(s->name, t->name) || s->n != t->n || !fuzz_close(s->span, t->span) ||
        !fuzz_close(s->rate, t->rate))
      FUZZ_FAIL("test %zu changed", i);
    for (size_t j = 0; j < s->n; j++)
      if (!fuzz_close(s->displacement[j], t->displacement[j]) ||
          !fuzz_close(s->force[j], t->force[j]) ||
          (s->time && t->time && !fuzz_close(s->time[j], t->time[j])))
        FUZZ_FAIL("test %zu sample %zu changed", i, j);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  tubedem_measurement *const sentinel = (tubedem_measurement *)(uintptr_t)0x10;
  tubedem_measurement *m = sentinel;
  tubedem_error err;
  tubedem_status s = tubedem_measurement_parse((const char *)data, size, "fuzz.csv", &m, &err);
  if (s != TUBEDEM_OK) {
    if (m != sentinel)
      FUZZ_FAIL("a refused input changed *out");
    if ((s != TUBEDEM_E_PARSE && s != TUBEDEM_E_NOMEM) || err.status != s || !err.message[0])
      FUZZ_FAIL("refused with status %d, message '%s'", (int)s, err.message);
    FUZZ_NOTE("refused: %s", err.message);
    return 0;
  }
  FUZZ_NOTE("accepted");
  const char *p1 = fuzz_path("m1.csv"), *p2 = fuzz_path("m2.csv");
  if (tubedem_measurement_write(m, p1, &err) != TUBEDEM_OK)
    FUZZ_FAIL("accepted, but not written back: %s", err.message);
  tubedem_measurement *back = NULL;
  if (tubedem_measurement_read_with(p1, TUBEDEM_MEASUREMENT_REQUIRE_END, &back, &err) !=
      TUBEDEM_OK)
    FUZZ_FAIL("written, but not read back: %s", err.message);
  same(m, back);
  if (tubedem_measurement_write(back, p2, &err) != TUBEDEM_OK)
    FUZZ_FAIL("read back, but not written again: %s", err.message);
  fuzz_same_files(p1, p2);
  tubedem_measurement_destroy(back);
  tubedem_measurement_destroy(m);
  return 0;
}
