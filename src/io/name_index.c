/* Name index (name_index.h): open addressing with linear probing over
 * FNV-1a 64 hashes of the names. */
#include "io/name_index.h"

#include <stdlib.h>
#include <string.h>

#include "core/fnv1a.h"

static size_t hash_of(const char *s)
{
  return (size_t)td_fnv1a64(TD_FNV1A64_BASIS, s, strlen(s));
}

size_t tubedem_i_index_find(const tubedem_i_index *ix, const char *key, tubedem_i_key_fn name,
                            const void *ctx)
{
  if (!ix->cap)
    return TUBEDEM_I_NOT_FOUND;
  for (size_t i = hash_of(key) & (ix->cap - 1);; i = (i + 1) & (ix->cap - 1)) {
    size_t p = ix->slot[i];
    if (!p)
      return TUBEDEM_I_NOT_FOUND;
    if (!strcmp(name(ctx, p - 1), key))
      return p - 1;
  }
}

static void place(size_t *slot, size_t cap, size_t h, size_t pos)
{
  size_t i = h & (cap - 1);
  while (slot[i])
    i = (i + 1) & (cap - 1);
  slot[i] = pos + 1;
}

int tubedem_i_index_add(tubedem_i_index *ix, size_t pos, tubedem_i_key_fn name, const void *ctx)
{
  if (2 * (ix->n + 1) > ix->cap) {
    size_t cap = ix->cap ? 2 * ix->cap : 16;
    if (cap > SIZE_MAX / sizeof(size_t))
      return 0;
    size_t *slot = calloc(cap, sizeof *slot);
    if (!slot)
      return 0;
    for (size_t i = 0; i < ix->cap; i++)
      if (ix->slot[i])
        place(slot, cap, hash_of(name(ctx, ix->slot[i] - 1)), ix->slot[i] - 1);
    free(ix->slot);
    ix->slot = slot;
    ix->cap = cap;
  }
  place(ix->slot, ix->cap, hash_of(name(ctx, pos)), pos);
  ix->n++;
  return 1;
}

void tubedem_i_index_free(tubedem_i_index *ix)
{
  free(ix->slot);
  ix->slot = NULL;
  ix->cap = ix->n = 0;
}
