/* The C locale for the library's number formatting and parsing (c_locale.h). */
#define _POSIX_C_SOURCE 200809L
#include "io/c_locale.h"

#include <stdatomic.h>
#include <stddef.h>

/* One C locale object for the process, made on first use and never freed
 * (it is immutable, and uselocale() only installs it per thread). Two
 * threads racing to make it both succeed; the loser frees its own. */
static _Atomic(locale_t) c_locale_obj;

static locale_t c_locale(void)
{
  locale_t l = atomic_load_explicit(&c_locale_obj, memory_order_acquire);
  if (l)
    return l;
  locale_t made = newlocale(LC_ALL_MASK, "C", (locale_t)0);
  if (!made)
    return (locale_t)0;
  locale_t expected = (locale_t)0;
  if (atomic_compare_exchange_strong_explicit(&c_locale_obj, &expected, made,
                                              memory_order_acq_rel, memory_order_acquire))
    return made;
  freelocale(made);
  return expected;
}

int tubedem_i_c_locale_enter(td_locale_scope *scope)
{
  scope->active = 0;
  locale_t c = c_locale();
  if (!c)
    return 0;
  locale_t old = uselocale(c);
  if (!old)
    return 0;
  scope->saved = old;
  scope->active = 1;
  return 1;
}

void tubedem_i_c_locale_leave(td_locale_scope *scope)
{
  if (scope->active)
    uselocale(scope->saved);
  scope->active = 0;
}
