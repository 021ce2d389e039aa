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

  /* write beside the target, then rename: path is either the old file or
   * the complete new one */
  size_t pl = strlen(path);
  char *tmp = malloc(pl + 8);
  if (!tmp) {
    free(buf);
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "checkpoint: out of memory");
  }
  memcpy(tmp, path, pl);
  memcpy(tmp + pl, ".tmp", 5);
  FILE *f = fopen(tmp, "wb");
  if (!f) {
    s = tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': cannot create '%s'", path, tmp);
  } else {
    size_t n = fwrite(buf, 1, total, f);
    int bad = n != total;
    bad |= fflush(f) != 0;
    bad |= fclose(f) != 0;
    if (bad) {
      remove(tmp);
      s = tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': writing %zu bytes failed", tmp,
                            total);
    } else if (rename(tmp, path) != 0) {
      remove(tmp);
      s = tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint: cannot rename '%s' to '%s'", tmp, path);
    } else {
      tubedem_error_clear(err);
    }
  }
  free(tmp);
  free(buf);
  return s;
}

tubedem_status tubedem_checkpoint_save(const tubedem_world *world, const char *path,
                                       tubedem_error *err)
{
  return tubedem_checkpoint_save_with(world, path, NULL, 0, err);
}

/* The whole file in memory, or an error. */
static tubedem_status read_file(const char *path, unsigned char **out, size_t *size,
                                tubedem_error *err)
{
  FILE *f = fopen(path, "rb");
  if (!f)
    return tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': cannot open", path);
  size_t cap = 1 << 16, n = 0;
  unsigned char *buf = malloc(cap);
  tubedem_status s = TUBEDEM_OK;
  while (buf) {
    if (n == cap) {
      unsigned char *nb = cap < SIZE_MAX / 2 ? realloc(buf, cap * 2) : NULL;
      if (!nb) {
        free(buf);
        buf = NULL;
        break;
      }
      buf = nb;
      cap *= 2;
    }
    size_t got = fread(buf + n, 1, cap - n, f);
    n += got;
    if (got == 0)
      break;
  }
  if (!buf)
    s = tubedem_error_set(err, TUBEDEM_E_NOMEM, "checkpoint '%s': out of memory", path);
  else if (ferror(f)) {
    s = tubedem_error_set(err, TUBEDEM_E_IO, "checkpoint '%s': read error", path);
    free(buf);
  }
  fclose(f);
  if (s == TUBEDEM_OK) {
    *out = buf;
    *size = n;
  }
  return s;
}

/* Read path and check everything the file itself can tell: magic, byte
 * order, version, sizes, checksum. On success *buf (the caller frees it)
 * holds the file, *ws and *us the blobs' sizes. */
static tubedem_status ck_read(const char *path, unsigned char **out, uint64_t *ws_out,
                              uint64_t *us_out, tubedem_error *err)
{
  unsigned char *buf = NULL;
  size_t n = 0;
  TD_TRY(read_file(path, &buf, &n, err));
  tubedem_status s = TUBEDEM_OK;
  uint64_t ws = 0, us = 0;
  if (n < CK_HEADER + CK_TRAILER) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': truncated: %zu bytes, shorter than the %d-byte header "
                          "and checksum",
                          path, n, CK_HEADER + CK_TRAILER);
  } else if (memcmp(buf, ck_magic, sizeof ck_magic) != 0) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE, "checkpoint '%s': not a tubedem checkpoint (bad magic)",
                          path);
  } else if (get_u32(buf + 12) != 0x01020304u) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': written on a machine of the other byte order", path);
  } else if (get_u32(buf + 8) != TUBEDEM_CHECKPOINT_VERSION) {
    s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                          "checkpoint '%s': format version %u, this library reads version %u", path,
                          get_u32(buf + 8), TUBEDEM_CHECKPOINT_VERSION);
  } else {
    ws = get_u64(buf + 16);
    us = get_u64(buf + 24);
    uint64_t body = n - CK_HEADER - CK_TRAILER;
    if (ws > body || us > body - ws) {
      s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                            "checkpoint '%s': truncated: %zu bytes, the header promises %llu", path,
                            n,
                            (unsigned long long)(ws <= UINT64_MAX - us - CK_HEADER - CK_TRAILER
                                                     ? CK_HEADER + ws + us + CK_TRAILER
                                                     : UINT64_MAX));
    } else if (ws + us != body) {
      s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                            "checkpoint '%s': %llu bytes after the checksum (a damaged or "
                            "concatenated file)",
                            path, (unsigned long long)(body - ws - us));
    } else {
      uint64_t stored = get_u64(buf + n - CK_TRAILER);
      uint64_t computed = td_fnv1a64(TD_FNV1A64_BASIS, buf, n - CK_TRAILER);
      if (stored != computed)
        s = tubedem_error_set(err, TUBEDEM_E_PARSE,
                              "checkpoint '%s': checksum mismatch (stored %016llx, computed "
                              "%016llx): the file is corrupt",
                              path, (unsigned long long)stored, (unsigned long long)computed);
    }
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
