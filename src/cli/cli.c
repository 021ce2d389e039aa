/*
 * What the subcommands of the `tubedem` program share: progress on stderr,
 * usage errors, number options, the JSON writer's helpers and the seeded
 * generator (SplitMix64) of every random draw the program makes.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

int cli_quiet = 0;

void cli_progress(const char *fmt, ...)
{
  if (cli_quiet)
    return;
  va_list ap;
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fflush(stderr);
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
  va_list ap;
  fprintf(stderr, "tubedem %s: ", cmd);
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fprintf(stderr, "\n(try 'tubedem %s --help')\n", cmd);
  return EXIT_USAGE;
}

/* Parse a number option; returns 0 and a usage message on failure. */
/* A plain decimal number: sign, digits with at most one point, an exponent. */
static int decimal_text(const char *s)
{
  if (*s == '+' || *s == '-')
    s++;
  int digits = 0, point = 0;
  for (; *s && *s != 'e' && *s != 'E'; s++) {
    if (*s == '.' && !point)
      point = 1;
    else if (*s >= '0' && *s <= '9')
      digits++;
    else
      return 0;
  }
  if (!digits)
    return 0;
  if (*s) {
    s++;
    if (*s == '+' || *s == '-')
      s++;
    if (!*s)
      return 0;
    for (; *s; s++)
      if (*s < '0' || *s > '9')
        return 0;
  }
  return 1;
}

int cli_number(const char *cmd, const char *opt, const char *text, double *out)
{
  char *end = NULL;
  double v = text && decimal_text(text) ? strtod(text, &end) : NAN;
  if (!text || end == text || (end && *end) || !isfinite(v)) {
    cli_usage_error(cmd, "%s '%s': expected a finite decimal number", opt, text ? text : "");
    return 0;
  }
  *out = v;
  return 1;
}

void *cli_malloc(size_t size)
{
  void *p = malloc(size ? size : 1);
  if (!p) {
    fprintf(stderr, "tubedem: out of memory (%zu bytes)\n", size);
    exit(1);
  }
  return p;
}

void *cli_calloc(size_t n, size_t size)
{
  void *p = calloc(n ? n : 1, size ? size : 1);
  if (!p) {
    fprintf(stderr, "tubedem: out of memory (%zu x %zu bytes)\n", n, size);
    exit(1);
  }
  return p;
}

int cli_same_file(const char *a, const char *b)
{
  struct stat sa, sb;
  if (!a || !b || stat(a, &sa) != 0 || stat(b, &sb) != 0)
    return 0;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int cli_refuse_overwrite(const char *cmd, const char *output, const char *what,
                         const char *const *inputs)
{
  if (!output || !strcmp(output, "-"))
    return 0;
  for (size_t i = 0; inputs[i]; i++)
    if (inputs[i][0] && cli_same_file(output, inputs[i]))
      return cli_usage_error(cmd, "%s '%s' is the input '%s': expected another file (an input is "
                                  "never overwritten)",
                             what, output, inputs[i]);
  return 0;
}

uint64_t cli_rng_next(uint64_t *state)
{
  /* SplitMix64 (Steele, Lea and Flood 2014): the same seed gives the same
   * draws on every platform */
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double cli_rng_uniform(uint64_t *state)
{
  return ((double)(cli_rng_next(state) >> 11) + 0.5) * 0x1.0p-53;
}

double cli_rng_gauss(uint64_t *state)
{
  /* Box-Muller */
  double u = cli_rng_uniform(state), v = cli_rng_uniform(state);
  return sqrt(-2.0 * log(u)) * cos(2.0 * 3.14159265358979323846 * v);
}

void json_string(tubedem_file *f, const char *s)
{
  tubedem_file_write(f, "\"", 1);
  for (; s && *s; s++) {
    unsigned char c = (unsigned char)*s;
    if (c == '"' || c == '\\')
      tubedem_file_printf(f, "\\%c", c);
    else if (c < 0x20)
      tubedem_file_printf(f, "\\u%04x", c);
    else
      tubedem_file_write(f, &c, 1);
  }
  tubedem_file_write(f, "\"", 1);
}

void json_number(tubedem_file *f, double v)
{
  if (isfinite(v))
    tubedem_file_printf(f, "%.10g", v);
  else
    tubedem_file_printf(f, "null");
}

tubedem_file *cli_file_open(const char *cmd, const char *path)
{
  tubedem_file *f = NULL;
  tubedem_error err;
  if (tubedem_file_open(path, &f, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem %s: %s\n", cmd, err.message);
    return NULL;
  }
  return f;
}

int cli_file_commit(const char *cmd, tubedem_file *f)
{
  tubedem_error err;
  if (tubedem_file_commit(f, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem %s: %s\n", cmd, err.message);
    return -1;
  }
  return 0;
}
