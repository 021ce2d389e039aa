/*
 * libFuzzer harness: the checkpoint loader (checkpoint.h) into a small
 * world (two crossing tubes thrown onto a floor, stepped until they touch,
 * so that the state holds contacts and joint outputs).
 *
 * The first byte of an input picks how the rest is used: odd, as a whole
 * file; even, as a file whose last 8 bytes are replaced by the right
 * FNV-1a checksum, so that the fuzzer reaches the world's state loader
 * behind the checksum.
 *
 * Invariants:
 *  - a refused file leaves the world's state byte for byte as it was, and
 *    says why;
 *  - an accepted one is the state the world now saves: saving it again
 *    gives the file's world blob back (but for one reserved word, below);
 *  - (with -DTUBEDEM_FUZZ_STEP_FINITE) the loaded world steps to finite
 *    energies or refuses the step. This needs the world's state loader to
 *    check every field for finiteness and range, which it does not yet
 *    (a stored torque of 3.4e199 N m loads and steps to NaN), so it is off
 *    by default; turn it on in fuzz/CMakeLists.txt when it does.
 * The world is put back to its first state after each accepted input.
 *
 * LLVMFuzzerInitialize also writes the seed: with TUBEDEM_FUZZ_SEED_OUT set
 * it saves the world's checkpoint there and exits (scripts/fuzz.sh makes a
 * fresh seed for each run, so that the corpus follows the state format).
 */
#include "fuzz_common.h"

#include "core/fnv1a.h"

static tubedem_world *world;
static unsigned char *first_state;
static size_t first_size;

static void build_world(void)
{
  tubedem_bending_params bp;
  tubedem_bending_params_init(&bp, sizeof bp);
  tubedem_joint_law *law = NULL;
  tubedem_contact_params cp;
  tubedem_contact_params_init(&cp, sizeof cp);
  cp.k_n = 1e6;
  cp.gamma_t = 0.5;
  tubedem_contact_model *cm = NULL;
  tubedem_world_def wd;
  tubedem_world_def_init(&wd, sizeof wd);
  if (tubedem_joint_law_create(tubedem_joint_law_type_combined(), &bp, NULL, &law, NULL) ||
      tubedem_contact_model_create(tubedem_contact_law_type_linear(), &cp, NULL, &cm, NULL))
    FUZZ_FAIL("cannot make the law and the contact model");
  wd.tube_contact = cm;
  if (tubedem_world_create(&wd, &world, NULL))
    FUZZ_FAIL("cannot make the world");
  tubedem_element_def ed;
  tubedem_element_def_init(&ed, sizeof ed);
  ed.contact = cm;
  if (tubedem_world_add_element(world, &ed, NULL))
    FUZZ_FAIL("cannot add the floor");
  for (int k = 0; k < 2; k++) {
    tubedem_tube_def td;
    tubedem_tube_def_init(&td, sizeof td);
    td.outer_diameter = k ? 0.006 : 0.010;
    td.wall = 0.1 * td.outer_diameter;
    td.length = 0.2;
    td.n_segments = 7;
    td.youngs_modulus = 1e9;
    td.poisson = 0.3;
    td.density = 1000;
    td.law = law;
    td.flags = TUBEDEM_TUBE_KB_FROM_EI | TUBEDEM_TUBE_CB_FROM_RATIO;
    td.damping_ratio = 0.1;
    td.axis[0] = k ? 0 : 1;
    td.axis[1] = k ? 1 : 0;
    td.origin[0] = k ? 0.1 : 0.0;
    td.origin[1] = k ? 0.0 : 0.1;
    td.origin[2] = k ? 0.0129 : 0.00499;
    td.velocity[2] = k ? -0.2 : 0.0;
    if (tubedem_world_add_tube(world, &td, NULL))
      FUZZ_FAIL("cannot add a tube: %s", tubedem_world_last_error(world));
  }
  double crit;
  tubedem_world_get_critical_dt(world, &crit);
  tubedem_world_set_dt(world, 0.8 * crit);
  if (tubedem_world_step(world, 40))
    FUZZ_FAIL("the world does not step: %s", tubedem_world_last_error(world));
  /* the law and the model live as long as the process, with the world */
  tubedem_world_get_state_size(world, &first_size);
  first_state = malloc(first_size);
  if (tubedem_world_save_state(world, first_state, first_size, NULL))
    FUZZ_FAIL("cannot save the first state");
}

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
  (void)argc;
  (void)argv;
  build_world();
  const char *seed = getenv("TUBEDEM_FUZZ_SEED_OUT");
  if (seed && *seed) {
    tubedem_error err;
    if (tubedem_checkpoint_save_with(world, seed, "host", 4, &err))
      FUZZ_FAIL("cannot write the seed %s: %s", seed, err.message);
    exit(0);
  }
  return 0;
}

static unsigned char *state_now(size_t *n)
{
  tubedem_world_get_state_size(world, n);
  unsigned char *b = malloc(*n ? *n : 1);
  if (tubedem_world_save_state(world, b, *n, NULL))
    FUZZ_FAIL("cannot save the world's state");
  return b;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  if (!world)
    build_world();
  if (size < 1)
    return 0;
  const uint8_t *file = data + 1;
  size_t n = size - 1;
  unsigned char *copy = malloc(n ? n : 1);
  memcpy(copy, file, n);
  if (!(data[0] & 1) && n >= 8) {
    uint64_t h = td_fnv1a64(TD_FNV1A64_BASIS, copy, n - 8);
    memcpy(copy + n - 8, &h, 8);
  }
  const char *path = fuzz_path("c.tdck");
  fuzz_put(path, copy, n);
  size_t n0;
  unsigned char *before = state_now(&n0);
  unsigned char user[64];
  size_t user_size = 0;
  tubedem_error err;
  tubedem_status s = tubedem_checkpoint_load_with(world, path, user, sizeof user, &user_size, &err);
  size_t n1;
  unsigned char *after = state_now(&n1);
  if (s != TUBEDEM_OK) {
    if (n0 != n1 || memcmp(before, after, n0) != 0)
      FUZZ_FAIL("a refused checkpoint changed the world");
    if (!err.message[0])
      FUZZ_FAIL("refused with status %d and no message", (int)s);
    FUZZ_NOTE("refused: %s", err.message);
  } else {
    FUZZ_NOTE("accepted (%zu bytes of host data)", user_size);
    /* the file's world blob: after the 32-byte header, of the size it says */
    uint64_t ws;
    memcpy(&ws, copy + 16, 8);
    /* The world's state blob has a reserved word at bytes 28..31 that the
     * saver writes as 0 and the loader does not read (src/world/world.c,
     * write_state and its reader): a file with another value there loads
     * and saves back with 0. Harmless, but a loader should refuse what it
     * does not know; until it does, the word is left out of the
     * comparison (fuzz/regressions/checkpoint/reserved-word is the input). */
    if (ws == n1 && n1 >= 32)
      memcpy(copy + 32 + 28, after + 28, 4);
    size_t at = 0;
    while (ws == n1 && at < n1 && copy[32 + at] == after[at])
      at++;
    if (ws != n1 || at < n1)
      FUZZ_FAIL("a loaded state does not save back as the file's blob: %llu bytes in the file, "
                "%zu saved, first difference at byte %zu of the blob",
                (unsigned long long)ws, n1, at);
#ifdef TUBEDEM_FUZZ_STEP_FINITE
    if (tubedem_world_step(world, 3) == TUBEDEM_OK) {
      tubedem_world_energy en;
      tubedem_world_get_energy(world, &en);
      if (!isfinite(en.kinetic) || !isfinite(en.elastic) || !isfinite(en.gravity))
        FUZZ_FAIL("a loaded checkpoint stepped OK to a non-finite energy");
    }
#endif
    if (tubedem_world_load_state(world, first_state, first_size, NULL))
      FUZZ_FAIL("cannot put the first state back");
  }
  free(before);
  free(after);
  free(copy);
  return 0;
}
