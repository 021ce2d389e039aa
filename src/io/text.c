/* Text parsing shared by the measurement and model file formats. */
#include <ctype.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/text.h"

int tubedem_i_parse_number(const char *s, double *out)
{
  const char *p = s;
  int digits = 0;
  if (*p == '+' || *p == '-')
    p++;
  for (; isdigit((unsigned char)*p); p++)
    digits++;
  if (*p == '.')
    for (p++; isdigit((unsigned char)*p); p++)
      digits++;
  if (!digits)
    return 0;
  if (*p == 'e' || *p == 'E') {
    p++;
    if (*p == '+' || *p == '-')
      p++;
    if (!isdigit((unsigned char)*p))
      return 0;
    while (isdigit((unsigned char)*p))
      p++;
  }
  if (*p)
    return 0;
  double v = strtod(s, NULL);
  if (!isfinite(v)) /* overflow to infinity: "1e999" */
    return 0;
  *out = v;
  return 1;
}

char *tubedem_i_trim(char *s)
{
  while (*s == ' ' || *s == '\t')
    s++;
  size_t n = strlen(s);
  while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r'))
    s[--n] = '\0';
  return s;
}

tubedem_status tubedem_i_line_error(tubedem_error *err, const char *name, int line, const char *fmt,
                                    va_list ap)
{
  char what[TUBEDEM_ERROR_MESSAGE_SIZE];
  vsnprintf(what, sizeof what, fmt, ap);
  return tubedem_error_set(err, TUBEDEM_E_PARSE, "%s:%d: %s", name, line, what);
}
