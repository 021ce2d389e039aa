/* bench/bench_util.h - what every benchmark needs: a monotonic clock, the
 * median of repeated runs and strict parsing of option values. Header-only (static functions), for the programs in bench/. */
#ifndef TUBEDEM_BENCH_UTIL_H
#define TUBEDEM_BENCH_UTIL_H

#include <stdlib.h>
#include <time.h>

/* Seconds on the monotonic clock (needs _POSIX_C_SOURCE >= 199309L). */
static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int bench_cmp(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* The median of v[0..n), n >= 1; sorts v. */
static double median(double *v, int n)
{
  qsort(v, (size_t)n, sizeof *v, bench_cmp);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* An option's value, all of s: a whole number in [lo, hi], or a finite
 * real number; 1 if it is one (*out set), 0 if not (*out unchanged). */
static inline int bench_whole(const char *s, long lo, long hi, long *out)
{
  char *end;
  long v = strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < lo || v > hi)
    return 0;
  *out = v;
  return 1;
}

static inline int bench_real(const char *s, double *out)
{
  char *end;
  double v = strtod(s, &end);
  if (end == s || *end != '\0' || !(v - v == 0.0))
    return 0;
  *out = v;
  return 1;
}

#endif
