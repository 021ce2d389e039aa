/* Internal: running a stretch of code in the C locale on the calling thread
 * only, so that printf and strtod read and write '.' as the decimal point
 * whatever locale the host program chose (setlocale(LC_ALL, "") in a
 * comma-decimal locale). Other threads are not affected (POSIX uselocale). */
#ifndef TUBEDEM_IO_C_LOCALE_H
#define TUBEDEM_IO_C_LOCALE_H

/* The including file defines _POSIX_C_SOURCE 200809L before any include. */
#if !defined(_POSIX_C_SOURCE) || _POSIX_C_SOURCE < 200809L
#error "define _POSIX_C_SOURCE 200809L before including io/c_locale.h"
#endif
#include <locale.h>
#if defined(__APPLE__)
#include <xlocale.h>
#endif

typedef struct td_locale_scope {
  locale_t saved; /* the thread's locale before tubedem_i_c_locale_enter */
  int active;
} td_locale_scope;

/* Switch this thread to the C locale: 1, or 0 when no C locale object could
 * be made (out of memory; the locale is then unchanged). Pair every
 * successful call with tubedem_i_c_locale_leave(). */
int tubedem_i_c_locale_enter(td_locale_scope *scope);
void tubedem_i_c_locale_leave(td_locale_scope *scope);

#endif
