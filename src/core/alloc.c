#define _POSIX_C_SOURCE 200112L
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"

enum { TD_ALIGN = 64 };

static void *default_alloc(size_t size, size_t align, void *user)
{
  (void)user;
  void *p = NULL;
  if (posix_memalign(&p, align < sizeof(void *) ? sizeof(void *) : align, size) != 0)
    return NULL;
  return p;
}

static void default_free(void *p, size_t size, void *user)
{
  (void)size;
  (void)user;
  free(p);
}

void tubedem_i_alloc_init(tubedem_allocator *dst, const tubedem_allocator *src)
{
  if (src && src->alloc && src->free) {
    *dst = *src;
  } else {
    dst->alloc = default_alloc;
    dst->free = default_free;
    dst->user_data = NULL;
  }
}

void *tubedem_i_alloc(const tubedem_allocator *a, size_t size)
{
  if (size == 0)
    return NULL;
  void *p = a->alloc(size, TD_ALIGN, a->user_data);
  if (p)
    memset(p, 0, size);
  return p;
}

void tubedem_i_free(const tubedem_allocator *a, void *p, size_t size)
{
  if (p)
    a->free(p, size, a->user_data);
}
