/*
 * FNV-1a, 64 bits (Fowler, Noll and Vo), inline and incremental: the
 * checkpoint files' checksum (io/checkpoint.c) and the world state's
 * structure fingerprint (world/state.c). Bytes fed in several calls give
 * the hash of their concatenation:
 *
 *   uint64_t h = td_fnv1a64(TD_FNV1A64_BASIS, a, na);
 *   h = td_fnv1a64(h, b, nb);
 */
#ifndef TUBEDEM_CORE_FNV1A_H
#define TUBEDEM_CORE_FNV1A_H

#include <stddef.h>
#include <stdint.h>

#define TD_FNV1A64_BASIS 0xcbf29ce484222325ull /* the offset basis: the hash of no bytes */

static inline uint64_t td_fnv1a64(uint64_t h, const void *data, size_t size)
{
  const unsigned char *p = data;
  for (size_t i = 0; i < size && p; i++)
    h = (h ^ p[i]) * 0x100000001b3ull; /* the FNV prime */
  return h;
}

#endif
