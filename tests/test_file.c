/*
 * The safe-write path (file.h): a target is the old file or the whole new
 * one, through a full disk, a failed write, a discard and a killed writer;
 * nothing is left beside it; links are not followed; devices, pipes and
 * stdout are written in place and never unlinked; permissions are kept.
 */
#define _GNU_SOURCE /* mknod, makedev, O_TMPFILE */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <fcntl.h>
#include <time.h>

#include <tubedem/tubedem.h>

#include "fs_helpers.h"

static const char *const old_text = "the old content\n";

static void write_all(const char *path, const char *text)
{
  tubedem_file *f = NULL;
  tubedem_error err;
  if (tubedem_file_open(path, &f, &err) != TUBEDEM_OK)
    fail_msg("open %s: %s", path, err.message);
  assert_int_equal(tubedem_file_printf(f, "%s", text), TUBEDEM_OK);
  if (tubedem_file_commit(f, &err) != TUBEDEM_OK)
    fail_msg("commit %s: %s", path, err.message);
}

static void test_new_and_replaced(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *path = fs_join(dir, "out.txt");
  mode_t old_umask = umask(022);
  write_all(path, "first\n");
  struct stat st;
  assert_int_equal(stat(path, &st), 0);
  assert_int_equal(st.st_mode & 0777, 0644); /* 0666 less the umask, as fopen gives */
  char *s = fs_slurp(path, NULL);
  assert_string_equal(s, "first\n");
  free(s);
  /* a replaced file keeps its permissions, and nothing is left beside it */
  assert_int_equal(chmod(path, 0600), 0);
  write_all(path, "second, longer\n");
  assert_int_equal(stat(path, &st), 0);
  assert_int_equal(st.st_mode & 0777, 0600);
  s = fs_slurp(path, NULL);
  assert_string_equal(s, "second, longer\n");
  free(s);
  char other[256];
  assert_int_equal(fs_count(dir, "out.txt", other), 1);
  /* a name without a folder part is in the working directory */
  assert_int_equal(chdir(dir), 0);
  write_all("here.txt", "here\n");
  assert_int_equal(chdir(".."), 0);
  s = fs_slurp(fs_join(dir, "here.txt"), NULL);
  assert_string_equal(s, "here\n");
  free(s);
  umask(old_umask);
  fs_remove_all(dir);
}

static void test_discard_and_sticky_error(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *path = fs_join(dir, "keep.txt");
  fs_put(path, old_text);
  tubedem_file *f = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_file_open(path, &f, &err), TUBEDEM_OK);
  assert_string_equal(tubedem_file_path(f), path);
  assert_int_equal(tubedem_file_printf(f, "%d new lines\n", 3), TUBEDEM_OK);
  tubedem_file_discard(f);
  char *s = fs_slurp(path, NULL);
  assert_string_equal(s, old_text);
  free(s);
  assert_int_equal(fs_count(dir, NULL, NULL), 1);
  tubedem_file_discard(NULL);
  assert_int_equal(tubedem_file_commit(NULL, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_file_open("", &f, &err), TUBEDEM_E_INVALID);
  assert_int_equal(tubedem_file_open(NULL, &f, &err), TUBEDEM_E_INVALID);
  fs_remove_all(dir);
}

/* The child of the full-disk test: write 64 KiB over a 16-byte file with a
 * limit of 4 KiB; exit 0 when the commit failed with a message naming the
 * file, and every write after the first failure failed too. */
static int full_disk_child(void *arg)
{
  const char *path = arg;
  tubedem_file *f = NULL;
  tubedem_error err;
  if (tubedem_file_open(path, &f, &err) != TUBEDEM_OK)
    return 1;
  char line[64];
  memset(line, 'x', 63);
  line[63] = '\n';
  int failed_at = -1;
  for (int i = 0; i < 1024; i++) {
    tubedem_status s = tubedem_file_write(f, line, sizeof line);
    if (s != TUBEDEM_OK && failed_at < 0)
      failed_at = i;
    if (failed_at >= 0 && s == TUBEDEM_OK)
      return 2; /* a write after a failure must fail too */
  }
  if (tubedem_file_commit(f, &err) != TUBEDEM_E_IO)
    return 3;
  if (!strstr(err.message, path) || !strstr(err.message, "as it was"))
    return 4;
  return 0;
}

static void test_full_disk_keeps_the_old_file(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *path = fs_join(dir, "full.txt");
  fs_put(path, old_text);
  assert_int_equal(fs_run_limited(4096, full_disk_child, (void *)path), 0);
  char *s = fs_slurp(path, NULL);
  assert_string_equal(s, old_text);
  free(s);
  char other[256];
  if (fs_count(dir, "full.txt", other) != 1)
    fail_msg("left behind: %s", other);
  fs_remove_all(dir);
}

static void test_symlink_and_folder_refused(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *real = fs_join(dir, "real.txt"), *link = fs_join(dir, "link.txt");
  fs_put(real, old_text);
  assert_int_equal(symlink("real.txt", link), 0);
  tubedem_file *f = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_file_open(link, &f, &err), TUBEDEM_E_IO);
  assert_non_null(strstr(err.message, "symbolic link"));
  assert_null(f);
  /* a dangling link too: nothing is created where it points */
  const char *dangling = fs_join(dir, "dangling.txt");
  assert_int_equal(symlink("nowhere.txt", dangling), 0);
  assert_int_equal(tubedem_file_open(dangling, &f, &err), TUBEDEM_E_IO);
  assert_int_equal(access(fs_join(dir, "nowhere.txt"), F_OK), -1);
  struct stat st;
  assert_int_equal(lstat(link, &st), 0);
  assert_true(S_ISLNK(st.st_mode));
  char *s = fs_slurp(real, NULL);
  assert_string_equal(s, old_text);
  free(s);
  assert_int_equal(tubedem_file_open(dir, &f, &err), TUBEDEM_E_IO);
  assert_non_null(strstr(err.message, "folder"));
  assert_int_equal(tubedem_file_open(fs_join(dir, "no/such/x.txt"), &f, &err), TUBEDEM_E_IO);
  assert_non_null(strstr(err.message, "no/such/x.txt"));
  assert_int_equal(fs_count(dir, NULL, NULL), 3);
  fs_remove_all(dir);
}

/* A device that fails every write (fs_full_device) is reported and kept. */
static void test_device_written_in_place_never_unlinked(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *dev = fs_full_device(dir);
  tubedem_file *f = NULL;
  tubedem_error err;
  assert_int_equal(tubedem_file_open(dev, &f, &err), TUBEDEM_OK);
  for (int i = 0; i < 100; i++)
    tubedem_file_printf(f, "line %d of a file that does not fit\n", i);
  assert_int_equal(tubedem_file_commit(f, &err), TUBEDEM_E_IO);
  assert_non_null(strstr(err.message, dev));
  struct stat st;
  assert_int_equal(lstat(dev, &st), 0);
  assert_true(S_ISCHR(st.st_mode));
  /* /dev/null takes everything */
  write_all("/dev/null", "nothing\n");
  assert_int_equal(lstat("/dev/null", &st), 0);
  assert_true(S_ISCHR(st.st_mode));
  fs_remove_all(dir);
}

/* A named pipe is written in place and stays a pipe. */
static void test_pipe_and_stdout(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *fifo = fs_join(dir, "fifo");
  assert_int_equal(mkfifo(fifo, 0600), 0);
  fflush(NULL);
  pid_t pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    tubedem_file *f = NULL;
    if (tubedem_file_open(fifo, &f, NULL) != TUBEDEM_OK)
      _exit(1);
    tubedem_file_printf(f, "through the pipe %d\n", 42);
    _exit(tubedem_file_commit(f, NULL) == TUBEDEM_OK ? 0 : 2);
  }
  int fd = open(fifo, O_RDONLY);
  assert_true(fd >= 0);
  char buf[128] = {0};
  size_t n = 0;
  ssize_t got;
  while ((got = read(fd, buf + n, sizeof buf - 1 - n)) > 0)
    n += (size_t)got;
  close(fd);
  int st;
  assert_int_equal(waitpid(pid, &st, 0), pid);
  assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  assert_string_equal(buf, "through the pipe 42\n");
  struct stat sb;
  assert_int_equal(lstat(fifo, &sb), 0);
  assert_true(S_ISFIFO(sb.st_mode));

  /* "-": the standard output, after what stdout had buffered; a full one
   * is an error and nothing is unlinked */
  int p[2];
  assert_int_equal(pipe(p), 0);
  fflush(NULL);
  pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    close(p[0]);
    dup2(p[1], 1);
    printf("before ");
    tubedem_file *f = NULL;
    if (tubedem_file_open("-", &f, NULL) != TUBEDEM_OK)
      _exit(1);
    tubedem_file_printf(f, "via stdout\n");
    if (tubedem_file_commit(f, NULL) != TUBEDEM_OK)
      _exit(2);
    /* /dev/stdout and /dev/fd/1 name the same descriptor, written through */
    if (tubedem_file_open("/dev/stdout", &f, NULL) != TUBEDEM_OK)
      _exit(5);
    tubedem_file_printf(f, "and /dev/stdout\n");
    if (tubedem_file_commit(f, NULL) != TUBEDEM_OK)
      _exit(6);
    if (tubedem_file_open("/dev/fd/1", &f, NULL) != TUBEDEM_OK)
      _exit(7);
    tubedem_file_printf(f, "and /dev/fd/1\n");
    if (tubedem_file_commit(f, NULL) != TUBEDEM_OK)
      _exit(8);
    /* stdout to a full device */
    int full = open("/dev/full", O_WRONLY);
    if (full < 0)
      _exit(0);
    dup2(full, 1);
    if (tubedem_file_open("-", &f, NULL) != TUBEDEM_OK)
      _exit(3);
    tubedem_file_printf(f, "lost\n");
    _exit(tubedem_file_commit(f, NULL) == TUBEDEM_E_IO ? 0 : 4);
  }
  close(p[1]);
  memset(buf, 0, sizeof buf);
  n = 0;
  while ((got = read(p[0], buf + n, sizeof buf - 1 - n)) > 0)
    n += (size_t)got;
  close(p[0]);
  assert_int_equal(waitpid(pid, &st, 0), pid);
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
    fail_msg("stdout child: status %d", st);
  assert_string_equal(buf, "before via stdout\nand /dev/stdout\nand /dev/fd/1\n");
  assert_int_equal(lstat("/dev/full", &sb), 0);
  /* stdout redirected to a regular file ("tubedem bend -o - > x.csv", with
   * the program passing /dev/stdout): written in place, the link kept */
  const char *redirected = fs_join(dir, "redirected.txt");
  fflush(NULL);
  pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    int out = open(redirected, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, 1);
    tubedem_file *f = NULL;
    if (tubedem_file_open("/dev/stdout", &f, NULL) != TUBEDEM_OK)
      _exit(1);
    tubedem_file_printf(f, "into the file\n");
    _exit(tubedem_file_commit(f, NULL) == TUBEDEM_OK ? 0 : 2);
  }
  assert_int_equal(waitpid(pid, &st, 0), pid);
  assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  char *got_text = fs_slurp(redirected, NULL);
  assert_string_equal(got_text, "into the file\n");
  free(got_text);
  assert_int_equal(lstat("/dev/stdout", &sb), 0);
  fs_remove_all(dir);
}

/* A writer killed at any moment: the target is the old file or the whole
 * new one, never a part; with unnamed temporaries (O_TMPFILE) nothing is
 * left in the folder either. */
enum { KILL_LINES = 400000 };

static void killed_writer(const char *path)
{
  tubedem_file *f = NULL;
  if (tubedem_file_open(path, &f, NULL) != TUBEDEM_OK)
    _exit(1);
  for (int i = 0; i < KILL_LINES; i++)
    tubedem_file_printf(f, "%d %.17g\n", i, i * 0.1);
  tubedem_file_printf(f, "end\n");
  _exit(tubedem_file_commit(f, NULL) == TUBEDEM_OK ? 0 : 2);
}

static int whole_new(const char *s)
{
  size_t n = strlen(s);
  return n > 4 && !strcmp(s + n - 4, "end\n") && !strncmp(s, "0 0\n1 0.1000000000000000", 24);
}

static void test_killed_writer(void **state)
{
  (void)state;
  const char *dir = fs_scratch("file");
  const char *path = fs_join(dir, "killed.txt");
#if defined(O_TMPFILE) && !defined(TD_SAFE_FILE_NAMED_ONLY)
  int unnamed = 0;
  {
    int fd = open(dir, O_TMPFILE | O_WRONLY, 0600);
    if (fd >= 0) {
      unnamed = access("/proc/self/fd", F_OK) == 0;
      close(fd);
    }
  }
#else
  const int unnamed = 0;
#endif
  /* how long a whole write takes here, to spread the kills over it */
  struct timespec t0, t1;
  fflush(NULL);
  clock_gettime(CLOCK_MONOTONIC, &t0);
  pid_t pid = fork();
  if (pid == 0)
    killed_writer(path);
  int st;
  assert_int_equal(waitpid(pid, &st, 0), pid);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  double whole = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  int mid_write = 0;
  for (int k = 0; k < 12; k++) {
    fs_put(path, old_text);
    fflush(NULL);
    pid = fork();
    if (pid == 0)
      killed_writer(path);
    double wait = whole * (0.05 + 0.08 * k);
    struct timespec ts = {(time_t)wait, (long)(1e9 * (wait - (double)(time_t)wait))};
    nanosleep(&ts, NULL);
    kill(pid, SIGKILL);
    assert_int_equal(waitpid(pid, &st, 0), pid);
    char *s = fs_slurp(path, NULL);
    assert_non_null(s);
    int old = !strcmp(s, old_text);
    if (!old && !whole_new(s))
      fail_msg("kill %d: the target holds %zu bytes, neither the old file nor the new", k,
               strlen(s));
    if (WIFSIGNALED(st) && old)
      mid_write++;
    free(s);
    char other[256];
    int n = fs_count(dir, "killed.txt", other);
    if (unnamed && n != 1)
      fail_msg("kill %d: left behind: %s", k, other);
    if (!unnamed && n > 1)
      unlink(fs_join(dir, other)); /* a named temporary may stay: tidy for the next round */
  }
  print_message("%d of 12 kills landed while writing (whole write %.3f s, unnamed temporaries: "
                "%s)\n",
                mid_write, whole, unnamed ? "yes" : "no");
  assert_true(mid_write >= 3);
  fs_remove_all(dir);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_new_and_replaced),
      cmocka_unit_test(test_discard_and_sticky_error),
      cmocka_unit_test(test_full_disk_keeps_the_old_file),
      cmocka_unit_test(test_symlink_and_folder_refused),
      cmocka_unit_test(test_device_written_in_place_never_unlinked),
      cmocka_unit_test(test_pipe_and_stdout),
      cmocka_unit_test(test_killed_writer),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
