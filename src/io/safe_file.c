/*
 * The one way the library writes a file (tubedem/file.h): a temporary file
 * in the target's folder renamed over the target when complete, or the
 * target itself when it is not a regular file. See file.h for the promise.
 */
#define _GNU_SOURCE /* O_TMPFILE (Linux) */
#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
/* TD_SAFE_FILE_NAMED_ONLY: named temporaries only, as on systems without
 * O_TMPFILE (tests/test_file_named.c builds the unit so). */
#if defined(O_TMPFILE) && !defined(TD_SAFE_FILE_NAMED_ONLY)
#define TD_UNNAMED 1
#else
#define TD_UNNAMED 0
#endif
#include <errno.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "io/c_locale.h"
#include "tubedem/file.h"

enum {
  K_DIRECT,  /* a device, a pipe, stdout: written in place */
  K_UNNAMED, /* O_TMPFILE in the folder, linked under a fresh name at commit */
  K_NAMED    /* a fresh name in the folder, created exclusively */
};

struct tubedem_file {
  FILE *f;
  int kind;
  int dir_fd;        /* the target's folder (not K_DIRECT), -1 otherwise */
  char *path;        /* as given */
  char *base;        /* the target's name inside its folder */
  char tmp[288];     /* K_NAMED: the temporary's name inside the folder */
  int keep_mode;     /* the target existed: give the new file its mode */
  mode_t mode;
  int err_no;        /* the first failure: errno, or EIO when none was set */
  const char *failed;/* ... and the operation */
};

static tubedem_status io_error(tubedem_error *err, const char *path, const char *what, int e)
{
  return tubedem_error_set(err, TUBEDEM_E_IO, "%s: %s: %s", path, what, strerror(e));
}

static void note_failure(tubedem_file *f, const char *what)
{
  if (!f->err_no) {
    f->err_no = errno ? errno : EIO;
    f->failed = what;
  }
}

/* ".BASE.XXXXXX.tmp" with six random letters and digits; BASE cut so that
 * the name stays within a folder entry's 255 bytes. */
static void fresh_name(char *out, size_t cap, const char *base, unsigned attempt)
{
  static atomic_uint counter;
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  uint64_t x = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 30) ^
               ((uint64_t)getpid() << 40) ^ (uint64_t)(uintptr_t)out ^
               ((uint64_t)atomic_fetch_add(&counter, 1u) << 20) ^ attempt;
  /* splitmix64's finaliser spreads the bits */
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  x ^= x >> 31;
  static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  char suffix[7];
  for (int i = 0; i < 6; i++, x /= 36)
    suffix[i] = digits[x % 36];
  suffix[6] = '\0';
  snprintf(out, cap, ".%.200s.%s.tmp", base, suffix);
}

/* The descriptor a path names when it names one: "-" and /dev/stdout for
 * 1, /dev/stderr for 2, /dev/fd/N and /proc/self/fd/N for N; -1 for any
 * other path. These are open descriptors (a shell's redirection), written
 * through as they are, never replaced. */
static int named_descriptor(const char *path)
{
  if (!strcmp(path, "-") || !strcmp(path, "/dev/stdout"))
    return 1;
  if (!strcmp(path, "/dev/stderr"))
    return 2;
  const char *n = !strncmp(path, "/dev/fd/", 8)          ? path + 8
                  : !strncmp(path, "/proc/self/fd/", 14) ? path + 14
                                                         : NULL;
  if (!n || !*n || strspn(n, "0123456789") != strlen(n) || strlen(n) > 6)
    return -1;
  return atoi(n);
}

/* A stream on fd, written in place (the descriptor is closed on failure). */
static tubedem_status direct_stream(tubedem_file *f, int fd, const char *what,
                                    tubedem_error *err)
{
  f->f = fdopen(fd, "wb");
  if (!f->f) {
    int e = errno;
    close(fd);
    return io_error(err, f->path, what, e);
  }
  f->kind = K_DIRECT;
  return TUBEDEM_OK;
}

static tubedem_status open_direct_fd(tubedem_file *f, int which, tubedem_error *err)
{
  if (which == 1)
    fflush(stdout); /* what the program printed before comes first */
  else if (which == 2)
    fflush(stderr);
  int fd = fcntl(which, F_DUPFD_CLOEXEC, 3);
  if (fd < 0)
    return io_error(err, f->path, "cannot use that open descriptor", errno);
  return direct_stream(f, fd, "cannot use that open descriptor", err);
}

static tubedem_status open_direct(tubedem_file *f, tubedem_error *err)
{
  /* no O_CREAT, no O_TRUNC: the node exists and stays what it is */
  int fd = open(f->path, O_WRONLY | O_NOCTTY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0)
    return io_error(err, f->path, "cannot open for writing", errno);
  struct stat st;
  if (fstat(fd, &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) {
    /* replaced by a regular file since lstat: start again the safe way */
    close(fd);
    return tubedem_error_set(err, TUBEDEM_E_IO, "%s: changed while being opened; try again",
                             f->path);
  }
  return direct_stream(f, fd, "cannot open for writing", err);
}

/* The folder part of path ("." when none), the name part into *base. */
static char *split_path(const char *path, const char **base)
{
  const char *slash = strrchr(path, '/');
  *base = slash ? slash + 1 : path;
  size_t n = slash ? (size_t)(slash - path) : 1;
  if (slash && n == 0)
    n = 1; /* "/name": the root folder */
  char *dir = malloc(n + 1);
  if (!dir)
    return NULL;
  if (slash)
    memcpy(dir, slash == path ? "/" : path, n);
  else
    dir[0] = '.';
  dir[n] = '\0';
  return dir;
}

static tubedem_status open_temporary(tubedem_file *f, tubedem_error *err)
{
  int fd = -1;
#if TD_UNNAMED
  /* An unnamed file: a process killed before the commit leaves nothing.
   * Naming it at commit goes through /proc/self/fd (linkat without
   * privileges), so use it only where that exists. */
  fd = openat(f->dir_fd, ".", O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
  if (fd >= 0) {
    char proc[64];
    snprintf(proc, sizeof proc, "/proc/self/fd/%d", fd);
    if (access(proc, F_OK) == 0) {
      f->kind = K_UNNAMED;
    } else {
      close(fd);
      fd = -1;
    }
  }
#endif
  for (unsigned attempt = 0; fd < 0 && attempt < 100; attempt++) {
    fresh_name(f->tmp, sizeof f->tmp, f->base, attempt);
    /* O_EXCL never follows a symbolic link, and a taken name is retried */
    fd = openat(f->dir_fd, f->tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0)
      f->kind = K_NAMED;
    else if (errno != EEXIST)
      return io_error(err, f->path, "cannot create a temporary file beside it", errno);
  }
  if (fd < 0)
    return tubedem_error_set(err, TUBEDEM_E_IO,
                             "%s: cannot create a temporary file beside it: 100 names taken",
                             f->path);
  f->f = fdopen(fd, "wb");
  if (!f->f) {
    int e = errno;
    close(fd);
    if (f->kind == K_NAMED)
      unlinkat(f->dir_fd, f->tmp, 0);
    return io_error(err, f->path, "cannot create a temporary file beside it", e);
  }
  return TUBEDEM_OK;
}

static void file_free(tubedem_file *f)
{
  if (f->dir_fd >= 0)
    close(f->dir_fd);
  free(f->path);
  free(f);
}

tubedem_status tubedem_file_open(const char *path, tubedem_file **out, tubedem_error *err)
{
  if (!path || !out)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "file_open: %s is NULL",
                             path ? "out" : "path");
  if (!*path)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "file_open: the path is empty");
  tubedem_file *f = calloc(1, sizeof *f);
  size_t n = strlen(path);
  if (f)
    f->path = malloc(n + 1);
  if (!f || !f->path) {
    free(f);
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "%s: out of memory", path);
  }
  memcpy(f->path, path, n + 1);
  f->dir_fd = -1;
  tubedem_status s = TUBEDEM_OK;
  struct stat st;
  const int fd_named = named_descriptor(path);
  int missing = 0;
  if (fd_named < 0 && lstat(path, &st) != 0) {
    if (errno != ENOENT)
      s = io_error(err, path, "cannot write there", errno);
    missing = 1;
  }
  if (s != TUBEDEM_OK)
    ;
  else if (fd_named >= 0)
    s = open_direct_fd(f, fd_named, err);
  else if (missing)
    ; /* a new file: a temporary below */
  else if (S_ISLNK(st.st_mode))
    s = tubedem_error_set(err, TUBEDEM_E_IO,
                          "%s: a symbolic link: not followed (name the file it points to; "
                          "\"-\" for the standard output)",
                          path);
  else if (S_ISDIR(st.st_mode))
    s = tubedem_error_set(err, TUBEDEM_E_IO, "%s: a folder: expected a file name", path);
  else if (!S_ISREG(st.st_mode))
    s = open_direct(f, err);
  if (s == TUBEDEM_OK && !f->f) {
    /* a regular file or a new name: a temporary beside it */
    if (!missing) {
      f->keep_mode = 1;
      f->mode = st.st_mode & 07777;
    }
    const char *base;
    char *dir = split_path(path, &base);
    if (!dir) {
      s = tubedem_error_set(err, TUBEDEM_E_NOMEM, "%s: out of memory", path);
    } else if (!*base) {
      s = tubedem_error_set(err, TUBEDEM_E_IO, "%s: names a folder: expected a file name", path);
    } else {
      f->base = f->path + (base - path);
      f->dir_fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (f->dir_fd < 0)
        s = tubedem_error_set(err, TUBEDEM_E_IO, "%s: cannot open its folder '%s': %s", path, dir,
                              strerror(errno));
      else
        s = open_temporary(f, err);
    }
    free(dir);
  }
  if (s != TUBEDEM_OK) {
    file_free(f);
    return s;
  }
  *out = f;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

tubedem_status tubedem_file_write(tubedem_file *f, const void *data, size_t size)
{
  if (!f || (size && !data))
    return TUBEDEM_E_INVALID;
  if (f->err_no)
    return TUBEDEM_E_IO;
  errno = 0;
  if (size && fwrite(data, 1, size, f->f) != size) {
    note_failure(f, "write");
    return TUBEDEM_E_IO;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_file_vprintf(tubedem_file *f, const char *format, va_list args)
{
  if (!f || !format)
    return TUBEDEM_E_INVALID;
  if (f->err_no)
    return TUBEDEM_E_IO;
  td_locale_scope loc;
  if (!tubedem_i_c_locale_enter(&loc)) {
    errno = ENOMEM;
    note_failure(f, "set up the C locale");
    return TUBEDEM_E_IO;
  }
  errno = 0;
  int n = vfprintf(f->f, format, args);
  tubedem_i_c_locale_leave(&loc);
  if (n < 0) {
    note_failure(f, "write");
    return TUBEDEM_E_IO;
  }
  return TUBEDEM_OK;
}

tubedem_status tubedem_file_printf(tubedem_file *f, const char *format, ...)
{
  va_list ap;
  va_start(ap, format);
  tubedem_status s = tubedem_file_vprintf(f, format, ap);
  va_end(ap);
  return s;
}

const char *tubedem_file_path(const tubedem_file *f) { return f ? f->path : ""; }

void tubedem_file_discard(tubedem_file *f)
{
  if (!f)
    return;
  if (f->f)
    fclose(f->f);
  if (f->kind == K_NAMED)
    unlinkat(f->dir_fd, f->tmp, 0);
  file_free(f);
}

/* Give the unnamed temporary a fresh name in the folder. */
static int link_unnamed(tubedem_file *f)
{
#if TD_UNNAMED
  char proc[64];
  snprintf(proc, sizeof proc, "/proc/self/fd/%d", fileno(f->f));
  for (unsigned attempt = 0; attempt < 100; attempt++) {
    fresh_name(f->tmp, sizeof f->tmp, f->base, attempt);
    if (linkat(AT_FDCWD, proc, f->dir_fd, f->tmp, AT_SYMLINK_FOLLOW) == 0)
      return 1;
    if (errno != EEXIST)
      return 0;
  }
  errno = EEXIST;
#else
  (void)f;
  errno = ENOSYS;
#endif
  return 0;
}

tubedem_status tubedem_file_commit(tubedem_file *f, tubedem_error *err)
{
  if (!f)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "file_commit: file is NULL");
  errno = 0;
  if (!f->err_no && fflush(f->f) != 0)
    note_failure(f, "write");
  if (f->kind == K_DIRECT) {
    errno = 0;
    if (fclose(f->f) != 0)
      note_failure(f, "close");
    f->f = NULL;
    tubedem_status s = TUBEDEM_OK;
    if (f->err_no)
      s = io_error(err, f->path, f->failed, f->err_no);
    else
      tubedem_error_clear(err);
    file_free(f);
    return s;
  }
  int fd = fileno(f->f);
  errno = 0;
  if (!f->err_no && fsync(fd) != 0)
    note_failure(f, "sync to the disk");
  errno = 0;
  if (!f->err_no && f->keep_mode && fchmod(fd, f->mode) != 0)
    note_failure(f, "set the permissions");
  errno = 0;
  if (!f->err_no && f->kind == K_UNNAMED) {
    if (link_unnamed(f))
      f->kind = K_NAMED; /* from here on it has a name to remove on failure */
    else
      note_failure(f, "name the temporary file");
  }
  errno = 0;
  if (fclose(f->f) != 0)
    note_failure(f, "close");
  f->f = NULL;
  errno = 0;
  if (!f->err_no && renameat(f->dir_fd, f->tmp, f->dir_fd, f->base) != 0)
    note_failure(f, "rename the temporary file over it");
  tubedem_status s = TUBEDEM_OK;
  if (f->err_no) {
    if (f->kind == K_NAMED)
      unlinkat(f->dir_fd, f->tmp, 0);
    s = tubedem_error_set(err, TUBEDEM_E_IO, "%s: %s failed (%s); the file is as it was",
                          f->path, f->failed, strerror(f->err_no));
  } else if (errno = 0, fsync(f->dir_fd) != 0 && errno != EINVAL && errno != ENOTSUP) {
    /* the rename reaches the disk with the folder (file systems that cannot
     * sync a folder say EINVAL: they have nothing to sync) */
    s = tubedem_error_set(err, TUBEDEM_E_IO,
                          "%s: written, but syncing its folder failed (%s): the new file may "
                          "not survive a power cut",
                          f->path, strerror(errno));
  } else {
    tubedem_error_clear(err);
  }
  file_free(f);
  return s;
}
