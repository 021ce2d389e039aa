/* Internal: argument checks that report the argument, its value and what was
 * expected, in one style across the library. Each returns TUBEDEM_OK or sets
 * err and returns TUBEDEM_E_INVALID. */
#ifndef TUBEDEM_CHECK_H
#define TUBEDEM_CHECK_H

#include <math.h>

#include "tubedem/base.h"

static inline tubedem_status td_check_nonneg(tubedem_error *err, const char *what, double v,
                                             const char *unit)
{
  if (!isfinite(v) || v < 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "%s = %g %s: expected a finite value >= 0",
                             what, v, unit);
  return TUBEDEM_OK;
}

static inline tubedem_status td_check_pos(tubedem_error *err, const char *what, double v,
                                          const char *unit)
{
  if (!isfinite(v) || v <= 0)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "%s = %g %s: expected a finite value > 0",
                             what, v, unit);
  return TUBEDEM_OK;
}

static inline tubedem_status td_check_null(tubedem_error *err, const char *what, const void *p)
{
  if (!p)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "%s is NULL", what);
  return TUBEDEM_OK;
}

#define TD_TRY(expr)                     \
  do {                                   \
    tubedem_status td_try_s_ = (expr);   \
    if (td_try_s_ != TUBEDEM_OK)         \
      return td_try_s_;                  \
  } while (0)

#endif
