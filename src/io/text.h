/* Internal: the text parsing that the library's file formats share. */
#ifndef TUBEDEM_IO_TEXT_H
#define TUBEDEM_IO_TEXT_H

/* A plain decimal number, [+-]digits[.digits][(e|E)[+-]digits], with at
 * least one digit in the mantissa, finite, and nothing after it: 1 and *out
 * set, or 0 and *out untouched. strtod alone would also take "nan", "inf",
 * hexadecimal and locale-dependent forms, which the formats forbid. The
 * caller runs it inside a C-locale scope (io/c_locale.h), as the readers
 * do for their whole parse, so that '.' is the decimal point. */
int tubedem_i_parse_number(const char *s, double *out);

/* Trim spaces, tabs and a trailing carriage return in place; returns the
 * first character kept. */
char *tubedem_i_trim(char *s);

#include <stdarg.h>

#include "tubedem/base.h"

/* TUBEDEM_E_PARSE with the message "NAME:LINE: <fmt formatted>", the form
 * every file error of the library takes. */
tubedem_status tubedem_i_line_error(tubedem_error *err, const char *name, int line, const char *fmt,
                                    va_list ap);

#endif
