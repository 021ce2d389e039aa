/*
 * tests/fs_helpers.h - file-system helpers for the tests of the library's
 * writers: a scratch folder, whole-file reads and writes, the folder's
 * listing (to see that nothing is left behind), and running a writer in a
 * child process under a file-size limit (a full disk: RLIMIT_FSIZE with
 * SIGXFSZ ignored makes write() fail with EFBIG past the limit).
 *
 * Header-only (static functions); the including file defines _GNU_SOURCE
 * (mknod, makedev) or _POSIX_C_SOURCE 200809L and includes cmocka.h first.
 */
#ifndef TUBEDEM_TEST_FS_HELPERS_H
#define TUBEDEM_TEST_FS_HELPERS_H

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* A fresh folder in the working directory (the test's build folder). */
static inline char *fs_scratch(const char *tag)
{
  static char buf[8][256];
  static int next;
  char *p = buf[next++ % 8];
  snprintf(p, sizeof buf[0], "scratch_%s_XXXXXX", tag);
  if (!mkdtemp(p))
    fail_msg("mkdtemp %s: %s", p, strerror(errno));
  return p;
}

/* dir/name in a static buffer (a few in rotation). */
static inline const char *fs_join(const char *dir, const char *name)
{
  static char buf[8][512];
  static int next;
  char *p = buf[next++ % 8];
  snprintf(p, sizeof buf[0], "%s/%s", dir, name);
  return p;
}

/* The whole file (NUL-terminated, *len its size), or NULL if it cannot be read. */
static inline char *fs_slurp(const char *path, size_t *len)
{
  FILE *f = fopen(path, "rb");
  if (!f)
    return NULL;
  size_t cap = 4096, n = 0;
  char *s = malloc(cap);
  for (;;) {
    if (n + 1 >= cap)
      s = realloc(s, cap *= 2);
    size_t got = fread(s + n, 1, cap - 1 - n, f);
    n += got;
    if (!got)
      break;
  }
  fclose(f);
  s[n] = '\0';
  if (len)
    *len = n;
  return s;
}

static inline void fs_put(const char *path, const char *text)
{
  FILE *f = fopen(path, "wb");
  if (!f)
    fail_msg("create %s: %s", path, strerror(errno));
  fputs(text, f);
  if (fclose(f) != 0)
    fail_msg("write %s", path);
}

/* The number of entries in dir other than . and ..; the first other than
 * `keep` (may be NULL) is copied to *other (256 bytes) if given. */
static inline int fs_count(const char *dir, const char *keep, char *other)
{
  DIR *d = opendir(dir);
  if (!d)
    fail_msg("opendir %s: %s", dir, strerror(errno));
  int n = 0;
  if (other)
    other[0] = '\0';
  struct dirent *e;
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
      continue;
    n++;
    if (other && !other[0] && (!keep || strcmp(e->d_name, keep) != 0))
      snprintf(other, 256, "%s", e->d_name);
  }
  closedir(d);
  return n;
}

/* Remove dir and the files in it (no subfolders). */
static inline void fs_remove_all(const char *dir)
{
  DIR *d = opendir(dir);
  if (!d)
    return;
  struct dirent *e;
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
      unlink(fs_join(dir, e->d_name));
  closedir(d);
  rmdir(dir);
}

#ifdef _GNU_SOURCE
#include <sys/sysmacros.h>

/* A character device that fails every write (/dev/full's numbers), made in
 * dir where the test may (root), so that a regression that unlinks it
 * removes the copy; else /dev/full itself, which a test without those
 * rights cannot remove either. */
static inline const char *fs_full_device(const char *dir)
{
  const char *dev = fs_join(dir, "full");
  return mknod(dev, S_IFCHR | 0666, makedev(1, 7)) == 0 ? dev : "/dev/full";
}
#endif

/* Run fn(arg) in a child process whose files may not grow past limit bytes;
 * fn's return value is the child's exit status (0..255). Returns it, or
 * fails the test if the child died otherwise. */
static inline int fs_run_limited(long limit, int (*fn)(void *), void *arg)
{
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0)
    fail_msg("fork: %s", strerror(errno));
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);
    struct rlimit rl;
    getrlimit(RLIMIT_FSIZE, &rl);
    rl.rlim_cur = (rlim_t)limit;
    if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
      _exit(200);
    _exit(fn(arg) & 0xff);
  }
  int st = 0;
  if (waitpid(pid, &st, 0) != pid || !WIFEXITED(st))
    fail_msg("the limited child did not exit normally (status %d)", st);
  if (WEXITSTATUS(st) == 200)
    fail_msg("setrlimit(RLIMIT_FSIZE) failed in the child");
  return WEXITSTATUS(st);
}

#endif
