/*
 * libFuzzer harness: the model-file reader (model_file.h).
 *
 * Invariants: a refused input leaves the model byte for byte as it was and
 * says why; an accepted one is written back, reads back as the same law,
 * extensions and (to 10 significant digits) parameters, and written again
 * gives the same bytes.
 */
#include "fuzz_common.h"

static void same(const tubedem_model *a, const tubedem_model *b)
{
  const tubedem_bending_params *p = &a->bending, *q = &b->bending;
  if (a->extensions != b->extensions)
    FUZZ_FAIL("extensions 0x%x read back as 0x%x", a->extensions, b->extensions);
  const double x[] = {p->kb, p->p_ov, p->theta_b, p->b, p->theta_b2, p->b2};
  const double y[] = {q->kb, q->p_ov, q->theta_b, q->b, q->theta_b2, q->b2};
  for (int k = 0; k < 6; k++)
    if (!fuzz_close(x[k], y[k]))
      FUZZ_FAIL("bending parameter %d: %.17g read back as %.17g", k, x[k], y[k]);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++)
    if (a->extensions & (1u << e))
      for (int k = 0; k < tubedem_extension_param_count(e); k++)
        if (!fuzz_close(a->ext[e][k], b->ext[e][k]))
          FUZZ_FAIL("extension %d parameter %d changed", e, k);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  tubedem_model m, before;
  tubedem_model_init(&m, sizeof m);
  m.bending.kb = 12345.0; /* a value no file sets by chance */
  before = m;
  tubedem_error err;
  tubedem_status s = tubedem_model_parse((const char *)data, size, "fuzz.model", &m, &err);
  if (s != TUBEDEM_OK) {
    if (memcmp(&m, &before, sizeof m) != 0)
      FUZZ_FAIL("a refused input changed the model");
    if ((s != TUBEDEM_E_PARSE && s != TUBEDEM_E_NOMEM) || !err.message[0])
      FUZZ_FAIL("refused with status %d, message '%s'", (int)s, err.message);
    FUZZ_NOTE("refused: %s", err.message);
    return 0;
  }
  FUZZ_NOTE("accepted");
  const char *p1 = fuzz_path("x1.model"), *p2 = fuzz_path("x2.model");
  if (tubedem_model_write(&m, p1, "fuzz", &err) != TUBEDEM_OK)
    FUZZ_FAIL("accepted, but not written back: %s", err.message);
  tubedem_model back;
  tubedem_model_init(&back, sizeof back);
  if (tubedem_model_read(p1, &back, &err) != TUBEDEM_OK)
    FUZZ_FAIL("written, but not read back: %s", err.message);
  same(&m, &back);
  if (tubedem_model_write(&back, p2, "fuzz", &err) != TUBEDEM_OK)
    FUZZ_FAIL("read back, but not written again: %s", err.message);
  fuzz_same_files(p1, p2);
  return 0;
}
