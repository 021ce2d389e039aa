#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "tubedem/base.h"

const char *tubedem_status_string(tubedem_status status)
{
  switch (status) {
  case TUBEDEM_OK: return "success";
  case TUBEDEM_E_INVALID: return "invalid argument";
  case TUBEDEM_E_NOMEM: return "out of memory";
  case TUBEDEM_E_UNSUPPORTED: return "operation not supported by this object";
  case TUBEDEM_E_ABI: return "plug-in table of an unknown size or ABI version";
  case TUBEDEM_E_LOCKED: return "world is locked while it steps";
  case TUBEDEM_E_UNSTABLE: return "time step above the stable limit";
  case TUBEDEM_E_NUMERIC: return "non-finite result";
  case TUBEDEM_E_IO: return "input/output error";
  case TUBEDEM_E_PARSE: return "malformed input";
  case TUBEDEM_E_STALE: return "stale handle";
  case TUBEDEM_E_CALLBACK: return "stopped by a callback";
  }
  return "unknown status";
}

const char *tubedem_version(void) { return TUBEDEM_VERSION_STRING; }

int tubedem_version_number(void) { return TUBEDEM_VERSION_NUMBER; }

tubedem_status tubedem_error_set(tubedem_error *err, tubedem_status status, const char *format, ...)
{
  if (err) {
    err->status = status;
    va_list ap;
    va_start(ap, format);
    vsnprintf(err->message, sizeof err->message, format, ap);
    va_end(ap);
  }
  return status;
}

void tubedem_error_clear(tubedem_error *err)
{
  if (err) {
    err->status = TUBEDEM_OK;
    err->message[0] = '\0';
  }
}
