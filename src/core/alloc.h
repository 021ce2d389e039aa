/* Internal: allocation through an optional user allocator. */
#ifndef TUBEDEM_ALLOC_H
#define TUBEDEM_ALLOC_H

#include "tubedem/base.h"

/* Copy *src (or the default allocator when src is NULL or has no alloc). */
void tubedem_i_alloc_init(tubedem_allocator *dst, const tubedem_allocator *src);
/* Zeroed, 64-byte aligned memory, or NULL. size 0 gives NULL. */
void *tubedem_i_alloc(const tubedem_allocator *a, size_t size);
void tubedem_i_free(const tubedem_allocator *a, void *p, size_t size);

#endif
