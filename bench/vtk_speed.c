/*
 * vtk_speed: the time to write one VTK frame of a 10000-tube scene, and its
 * size, in each format (vtk.h: ASCII, appended raw binary, appended base64).
 *
 *   vtk_speed [--tubes N] [--runs R] [--dir DIR]
 *
 * The scene is the bulk pile's placement (tubedem_bulk_create: N tubes of 8
 * segments, 9 points each) stepped once so that the frame carries the
 * floor contacts. Each format is written R times (default 7) to DIR
 * (default: a fresh folder in TMPDIR, removed afterwards), the formats in
 * turn within each round so that a slow spell of the machine touches all;
 * a write is the whole call, the safe-write path's sync of the file and its
 * folder included. Prints CSV: format, bytes, bytes per tube, median, least
 * and largest ms per frame, and the median's ratio to ASCII's.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

#include "bench_util.h"

static int usage(void)
{
  fprintf(stderr, "usage: vtk_speed [--tubes N] [--runs R] [--dir DIR]\n");
  return 2;
}

int main(int argc, char **argv)
{
  long tubes = 10000, runs = 7;
  const char *dir = NULL;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    if (!strcmp(a, "--tubes") && more) {
      if (!bench_whole(argv[++i], 1, 1000000, &tubes))
        return fprintf(stderr, "vtk_speed: --tubes '%s': expected 1 to 1000000\n", argv[i]), 2;
    } else if (!strcmp(a, "--runs") && more) {
      if (!bench_whole(argv[++i], 1, 1000, &runs))
        return fprintf(stderr, "vtk_speed: --runs '%s': expected 1 to 1000\n", argv[i]), 2;
    } else if (!strcmp(a, "--dir") && more) {
      dir = argv[++i];
    } else {
      return usage();
    }
  }
  char made[512] = "";
  if (!dir) {
    const char *t = getenv("TMPDIR");
    snprintf(made, sizeof made, "%s/vtk_speed.XXXXXX", t && *t ? t : "/tmp");
    if (!mkdtemp(made))
      return fprintf(stderr, "vtk_speed: cannot make a folder %s\n", made), 1;
    dir = made;
  }
  tubedem_bulk_def bd;
  tubedem_bulk_def_init(&bd, sizeof bd);
  bd.n_tubes = (int)tubes;
  tubedem_bulk *b = NULL;
  tubedem_error err;
  if (tubedem_bulk_create(&bd, &b, &err) != TUBEDEM_OK)
    return fprintf(stderr, "vtk_speed: %s\n", err.message), 1;
  tubedem_world *w = tubedem_bulk_get_world(b);
  if (tubedem_world_step(w, 1) != TUBEDEM_OK)
    return fprintf(stderr, "vtk_speed: %s\n", tubedem_world_last_error(w)), 1;

  static const char *const names[3] = {"ascii", "raw", "base64"};
  static const int formats[3] = {TUBEDEM_VTK_ASCII, TUBEDEM_VTK_BINARY, TUBEDEM_VTK_BASE64};
  double *t[3];
  long long bytes[3] = {0, 0, 0};
  char path[3][600];
  for (int f = 0; f < 3; f++) {
    t[f] = malloc((size_t)runs * sizeof(double));
    snprintf(path[f], sizeof path[f], "%s/frame_%s.vtp", dir, names[f]);
  }
  tubedem_vtk_def vd;
  tubedem_vtk_def_init(&vd, sizeof vd);
  for (long r = 0; r < runs; r++)
    for (int f = 0; f < 3; f++) {
      vd.format = formats[f];
      double t0 = now();
      if (tubedem_vtk_write_frame_with(w, path[f], &vd, &err) != TUBEDEM_OK)
        return fprintf(stderr, "vtk_speed: %s\n", err.message), 1;
      t[f][r] = now() - t0;
      struct stat st;
      if (stat(path[f], &st) == 0)
        bytes[f] = (long long)st.st_size;
    }
  printf("format,bytes,bytes_per_tube,median_ms,min_ms,max_ms,median_vs_ascii\n");
  double med[3];
  for (int f = 0; f < 3; f++) {
    med[f] = median(t[f], (int)runs); /* sorts: [0] least, [runs-1] largest */
    printf("%s,%lld,%.1f,%.2f,%.2f,%.2f,%.3f\n", names[f], bytes[f], (double)bytes[f] / (double)tubes,
           1e3 * med[f], 1e3 * t[f][0], 1e3 * t[f][runs - 1], med[f] / med[0]);
  }
  fprintf(stderr, "vtk_speed: %ld tubes, %zu contacts, %ld runs, files in %s\n", tubes,
          tubedem_world_get_contact_count(w), runs, made[0] ? "a temporary folder" : dir);
  for (int f = 0; f < 3; f++) {
    if (made[0])
      unlink(path[f]);
    free(t[f]);
  }
  if (made[0])
    rmdir(made);
  tubedem_bulk_destroy(b);
  return 0;
}
