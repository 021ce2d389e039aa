/*
 * fuzz/fuzz_common.h - what the harnesses share: a scratch folder for the
 * files they write (TUBEDEM_FUZZ_DIR, else TMPDIR, else /tmp; scripts/
 * fuzz.sh points it at a tmpfs so that the writers' fsync costs nothing),
 * whole-file reads, and a failure that names the broken invariant (abort,
 * which libFuzzer records as a finding with the input that caused it).
 */
#ifndef TUBEDEM_FUZZ_COMMON_H
#define TUBEDEM_FUZZ_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

#define FUZZ_FAIL(...)                                                                      \
  do {                                                                                      \
    fprintf(stderr, "fuzz invariant broken: " __VA_ARGS__);                                 \
    fputc('\n', stderr);                                                                    \
    abort();                                                                                \
  } while (0)

/* With TUBEDEM_FUZZ_VERBOSE set, what became of each input (on stderr):
 * to see that a corpus reaches the accepting paths. */
#define FUZZ_NOTE(...)                                                                      \
  do {                                                                                      \
    if (getenv("TUBEDEM_FUZZ_VERBOSE")) {                                                   \
      fprintf(stderr, __VA_ARGS__);                                                         \
      fputc('\n', stderr);                                                                  \
    }                                                                                       \
  } while (0)

/* dir/NAME for this process, the folder made on first use. */
static inline const char *fuzz_path(const char *name)
{
  static char dir[512];
  static char buf[4][600];
  static int next;
  if (!dir[0]) {
    const char *base = getenv("TUBEDEM_FUZZ_DIR");
    if (!base || !*base)
      base = getenv("TMPDIR");
    if (!base || !*base)
      base = "/tmp";
    snprintf(dir, sizeof dir, "%s/tubedem-fuzz-XXXXXX", base);
    if (!mkdtemp(dir))
      FUZZ_FAIL("cannot make a scratch folder in %s", base);
  }
  char *p = buf[next++ % 4];
  snprintf(p, sizeof buf[0], "%s/%s", dir, name);
  return p;
}

/* The whole file, or NULL; *n its size. */
static inline unsigned char *fuzz_slurp(const char *path, size_t *n)
{
  FILE *f = fopen(path, "rb");
  if (!f)
    return NULL;
  size_t cap = 1 << 16, len = 0;
  unsigned char *b = malloc(cap);
  for (;;) {
    if (len == cap)
      b = realloc(b, cap *= 2);
    size_t got = fread(b + len, 1, cap - len, f);
    len += got;
    if (!got)
      break;
  }
  fclose(f);
  *n = len;
  return b;
}

static inline void fuzz_put(const char *path, const void *data, size_t n)
{
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(data, 1, n, f) != n || fclose(f) != 0)
    FUZZ_FAIL("cannot write %s", path);
}

/* The two files hold the same bytes (both readable), or the test fails. */
static inline void fuzz_same_files(const char *p1, const char *p2)
{
  size_t n1 = 0, n2 = 0;
  unsigned char *t1 = fuzz_slurp(p1, &n1), *t2 = fuzz_slurp(p2, &n2);
  if (!t1 || !t2 || n1 != n2 || memcmp(t1, t2, n1) != 0)
    FUZZ_FAIL("written twice, two different texts");
  free(t1);
  free(t2);
}

/* Two numbers equal to the file formats' 10 significant digits. */
static inline int fuzz_close(double a, double b)
{
  return a == b || fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b)) + 1e-300;
}

#endif
