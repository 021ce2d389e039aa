/* Internal: a hash index from names to positions in the caller's array, so
 * that looking a test name or a header key up while reading costs O(1) and
 * a file of n tests or keys parses in linear time. The index holds
 * positions only; the caller's key function gives the name at a position. */
#ifndef TUBEDEM_IO_NAME_INDEX_H
#define TUBEDEM_IO_NAME_INDEX_H

#include <stddef.h>
#include <stdint.h>

typedef const char *(*tubedem_i_key_fn)(const void *ctx, size_t pos);

typedef struct tubedem_i_index {
  size_t *slot; /* position + 1, 0 for an empty slot; cap a power of two */
  size_t cap, n;
} tubedem_i_index;

#define TUBEDEM_I_NOT_FOUND SIZE_MAX

/* The position whose name is key, or TUBEDEM_I_NOT_FOUND. */
size_t tubedem_i_index_find(const tubedem_i_index *ix, const char *key, tubedem_i_key_fn name,
                            const void *ctx);

/* Add pos (whose name is not in the index yet): 1, or 0 when out of memory
 * (the index unchanged). The table doubles at half load. */
int tubedem_i_index_add(tubedem_i_index *ix, size_t pos, tubedem_i_key_fn name, const void *ctx);

void tubedem_i_index_free(tubedem_i_index *ix);

#endif
