/*
 * Checkpoint files (checkpoint.h): a header, the world's state blob, a
 * host's bytes, and an FNV-1a 64 checksum over all of it.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/check.h"
#include "core/fnv1a.h"
#include "tubedem/checkpoint.h"
#include "tubedem/file.h"

static const unsigned char ck_magic[8] = {'T', 'D', 'C', 'K', 'P', 'T', '\r', '\n'};
enum { CK_HEADER = 32, CK_TRAILER = 8 };

static void put_u32(unsigned char *p, uint32_t v) { memcpy(p, &v, sizeof v); }
static void put_u64(unsigned char *p, uint64_t v) { memcpy(p, &v, sizeof v); }
static uint32_t get_u32(const unsigned char *p)
{
  uint32_t v;
  memcpy(&v, p, sizeof v);
  return v;
}
static uint64_t get_u64(const unsigned char *p)
{
  uint64_t v;
  memcpy(&v, p, sizeof v);
  return v;
}

tubedem_status tubedem_checkpoint_save_with(const tubedem_world *world, const char *path,
                                            const void *user, size_t user_size, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "world", world));
  TD_TRY(td_check_null(err, "path", path));
  if (user_size > 0 && !user)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "checkpoint: user is NULL with user_size %zu",
                             user_size);
  size_t ws = 0;
  tubedem_world_get_state_size(world, &ws);
  if (ws > SIZE_MAX - CK_HEADER - CK_TRAILER - user_size)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "checkpoint: state too large");
  size_t total = CK_HEADER + ws + user_size + CK_TRAILER;
  unsigned char *buf = malloc(total);
  if (!buf)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "checkpoint: out of memory (%zu bytes)", total);
  memcpy(buf, ck_magic, sizeof ck_magic);
  put_u32(buf + 8, TUBEDEM_CHECKPOINT_VERSION);
  put_u32(buf + 12, 0x01020304u);
  put_u64(buf + 16, ws);
  put_u64(buf + 24, user_size);
  tubedem_status s = tubedem_world_save_state(world, buf + CK_HEADER, ws, NULL);
  if (s != TUBEDEM_OK) {
    free(buf);
    return tubedem_error_set(err, s, "checkpoint: saving the world's state failed");
  }
  if (user_size)
    memcpy(buf + CK_HEADER + ws, user, user_size);
  put_u64(buf + CK_HEADER + ws + user_size, td_fnv1a64(TD_FNV1A64_BASIS, buf, total - CK_TRAILER));

  /* through the safe-write path (file.h): path is either the old file or
   * the complete new one, synced to the disk with its folder */
  tubedem_file *f;
  s = tubedem_file_open(path, &f, err);
  if (s == TUBEDEM_OK) {
    tubedem_file_write(f, buf, total);
    s = tubedem_file_commit(f, err);
  }
  free(buf);
  return s;
}

tubedem_status tubedem_checkpoint_save(const tubedem_world *world, const char *path,
                                       tubedem_error *err)
{
  return tubedem_checkpoint_save_with(world, path, NULL, 0, err);
}

/* Read path and check everything the file itself can tell: magic, byte
 * order, version, sizes, checksum. The header is read first, and no more is
 * read than it promises (plus one byte, to tell an over-long file), so a
 * file of any size or none (/dev/zero) costs at most what its header says.
 * On success *out (the caller frees it) holds the file, *ws_out and *us_out
 * the blobs' sizes. */
static tubedem_status ck_read(const char *path, unsigned char **out, uint64_t *ws_out,
                              uint64_t *us_out, tubedem_error *err)
{
  FILE *f = fopen(path, "rb");
  if (!f)
    return tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': cannot open", path);
  unsigned char head[CK_HEADER];
  size_t n = fread(head, 1, sizeof head, f);
  tubedem_status s = TUBEDEM_OK;
  uint64_t ws = 0, us = 0, total = 0;
  if (ferror(f)) {
    s = tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': read error", path);
  } else if (n >= sizeof ck_magic && memcmp(head, ck_magic, sizeof ck_magic) != 0) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE, "checkpoint '%s': not a tubedem checkpoint (bad magic)",
                          path);
  } else if (n < CK_HEADER) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': truncated: %zu bytes, shorter than the %d-byte header "
                          "and checksum",
                          path, n, CK_HEADER + CK_TRAILER);
  } else if (get_u32(head + 12) != 0x01020304u) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': written on a machine of the other byte order", path);
  } else if (get_u32(head + 8) != TUBEDEM_CHECKPOINT_VERSION) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': format version %u, this library reads version %u", path,
                          get_u32(head + 8), TUBEDEM_CHECKPOINT_VERSION);
  } else {
    ws = get_u64(head + 16);
    us = get_u64(head + 24);
    const uint64_t fixed = CK_HEADER + CK_TRAILER;
    if (ws > UINT64_MAX - fixed || us > UINT64_MAX - fixed - ws || fixed + ws + us > SIZE_MAX - 1)
      s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                            "checkpoint '%s': the header promises a world state of %llu bytes "
                            "and %llu bytes of host data: more than a file can hold (a damaged "
                            "header)",
                            path, (unsigned long long)ws, (unsigned long long)us);
    else
      total = fixed + ws + us;
  }
  unsigned char *buf = NULL;
  if (s == TUBEDEM_OK) {
    /* grow by doubling up to total + 1 bytes: memory follows what is there */
    size_t cap = 0;
    const size_t want = (size_t)total + 1;
    while (s == TUBEDEM_OK) {
      if (n >= cap) { /* first the header read above, then each full buffer */
        if (cap == want)
          break;
        size_t c = cap ? (cap < want / 2 ? 2 * cap : want) : (want < 65536 ? want : 65536);
        unsigned char *nb = realloc(buf, c);
        if (!nb) {
          s = tubedem_error_set(err, TUBEDEM_E_NOMEM, "checkpoint '%s': out of memory", path);
          break;
        }
        if (!buf)
          memcpy(nb, head, CK_HEADER);
        buf = nb;
        cap = c;
      }
      size_t got = fread(buf + n, 1, cap - n, f);
      n += got;
      if (got == 0) {
        if (ferror(f))
          s = tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': read error", path);
        break;
      }
    }
  }
  fclose(f);
  if (s == TUBEDEM_OK && n < total)
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': truncated: %zu bytes, the header promises %llu", path,
                          n, (unsigned long long)total);
  else if (s == TUBEDEM_OK && n > total)
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': longer than the %llu bytes its header promises (a "
                          "damaged or concatenated file)",
                          path, (unsigned long long)total);
  if (s == TUBEDEM_OK) {
    uint64_t stored = get_u64(buf + n - CK_TRAILER);
    uint64_t computed = td_fnv1a64(TD_FNV1A64_BASIS, buf, n - CK_TRAILER);
    if (stored != computed)
      s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                            "checkpoint '%s': checksum mismatch (stored %016llx, computed "
                            "%016llx): the file is corrupt",
                            path, (unsigned long long)stored, (unsigned long long)computed);
  }
  if (s != TUBEDEM_OK) {
    free(buf);
    return s;
  }
  *out = buf;
  *ws_out = ws;
  *us_out = us;
  return TUBEDEM_OK;
}

tubedem_status tubedem_checkpoint_read_user(const char *path, void *user, size_t user_cap,
                                            size_t *user_size, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "path", path));
  if (user_cap > 0 && !user)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "checkpoint: user is NULL with user_cap %zu",
                             user_cap);
  unsigned char *buf;
  uint64_t ws, us;
  TD_TRY(ck_read(path, &buf, &ws, &us, err));
  if (user_size)
    *user_size = (size_t)us;
  tubedem_status s = TUBEDEM_OK;
  if (us > user_cap)
    s = tubedem_error_set(err, TUBEDEM_E_INVALID,
                          "checkpoint '%s': holds %llu bytes of host data, the buffer has %zu", path,
                          (unsigned long long)us, user_cap);
  else if (us)
    memcpy(user, buf + CK_HEADER + ws, (size_t)us);
  free(buf);
  if (s == TUBEDEM_OK)
    tubedem_error_clear(err);
  return s;
}

tubedem_status tubedem_checkpoint_load_with(tubedem_world *world, const char *path, void *user,
                                            size_t user_cap, size_t *user_size, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "world", world));
  TD_TRY(td_check_null(err, "path", path));
  if (user_cap > 0 && !user)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "checkpoint: user is NULL with user_cap %zu",
                             user_cap);
  unsigned char *buf;
  uint64_t ws, us;
  TD_TRY(ck_read(path, &buf, &ws, &us, err));
  tubedem_status s = TUBEDEM_OK;
  if (us > user_cap)
    s = tubedem_error_set(err, TUBEDEM_E_INVALID,
                          "checkpoint '%s': holds %llu bytes of host data, the buffer has %zu", path,
                          (unsigned long long)us, user_cap);
  if (s == TUBEDEM_OK) {
    tubedem_error e;
    s = tubedem_world_load_state(world, buf + CK_HEADER, (size_t)ws, &e);
    if (s != TUBEDEM_OK)
      tubedem_error_set(err, s, "checkpoint '%s': %s", path, e.message);
  }
  if (s == TUBEDEM_OK) {
    if (us)
      memcpy(user, buf + CK_HEADER + ws, (size_t)us);
    if (user_size)
      *user_size = (size_t)us;
    tubedem_error_clear(err);
  }
  free(buf);
  return s;
}

tubedem_status tubedem_checkpoint_load(tubedem_world *world, const char *path, tubedem_error *err)
{
  return tubedem_checkpoint_load_with(world, path, NULL, 0, NULL, err);
}
