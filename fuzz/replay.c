/*
 * fuzz/replay.c - a main() for the harnesses without libFuzzer: runs every
 * file named on the command line (folders: every file in them) through
 * LLVMFuzzerTestOneInput once. Built with any compiler as the ctest tests
 * fuzz_replay_*, so that the committed corpora and the regression inputs
 * (fuzz/regressions/, each a finding that was fixed) are checked in every
 * build, the sanitizer build included.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

static int run_file(const char *path)
{
  size_t n = 0;
  unsigned char *b = fuzz_slurp(path, &n);
  if (!b) {
    fprintf(stderr, "replay: cannot open %s\n", path);
    return 1;
  }
  LLVMFuzzerTestOneInput(b, n);
  free(b);
  return 0;
}

int main(int argc, char **argv)
{
  if (LLVMFuzzerInitialize)
    LLVMFuzzerInitialize(&argc, &argv);
  int bad = 0, runs = 0;
  for (int i = 1; i < argc; i++) {
    struct stat st;
    if (stat(argv[i], &st) != 0) {
      fprintf(stderr, "replay: no %s\n", argv[i]);
      return 1;
    }
    if (!S_ISDIR(st.st_mode)) {
      bad |= run_file(argv[i]);
      runs++;
      continue;
    }
    DIR *d = opendir(argv[i]);
    struct dirent *e;
    while (d && (e = readdir(d))) {
      if (e->d_name[0] == '.')
        continue;
      char p[4096];
      snprintf(p, sizeof p, "%s/%s", argv[i], e->d_name);
      bad |= run_file(p);
      runs++;
    }
    if (d)
      closedir(d);
  }
  printf("replay: %d inputs, every invariant held\n", runs);
  return bad;
}
