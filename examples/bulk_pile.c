/*
 * bulk_pile: the bulk scene (bulk.h, docs/bulk.md): N tubes deposited in a
 * box and compressed by a plate to half the pile's height.
 *
 *   bulk_pile [--n N] [--seed K] [--threads T] [--out DIR] [--vtk-every STEPS]
 *             [--checkpoint-every STEPS] [--restart FILE] [--settle-max S]
 *             [--plate-speed M_S] [--quiet]
 *
 * Writes into DIR (default bulk_out, created if missing):
 *   plate.csv      time_s, travel_m, force_N, plate_height_m per sample;
 *   plate.png      force against travel (gnuplot, when it is installed);
 *   pile.pvd, pile_NNNNNN.vtp   VTK frames (raw binary) every --vtk-every steps (0: none;
 *                  default 5000) for ParaView;
 *   pile.tdck      a checkpoint of the scene every --checkpoint-every steps
 *                  (0: none, the default) and at the end of settling;
 *                  --restart FILE continues from one, bit-identically.
 * A progress line (simulated time, phase, steps per second, time left) goes
 * to stderr about once a second; --quiet turns it off.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void usage(void)
{
  fprintf(stderr, "usage: bulk_pile [--n N] [--seed K] [--threads T] [--out DIR] [--vtk-every STEPS]\n"
                  "                 [--checkpoint-every STEPS] [--restart FILE] [--settle-max S]\n"
                  "                 [--plate-speed M_S] [--quiet]\n");
}

static const char *phase_name(int p)
{
  return p == TUBEDEM_BULK_SETTLING ? "settling" : p == TUBEDEM_BULK_COMPRESSING ? "compressing" : "done";
}

static void fmt_time(double s, char *buf, size_t n)
{
  if (!isfinite(s) || s < 0)
    snprintf(buf, n, "?");
  else if (s < 120)
    snprintf(buf, n, "%.0f s", s);
  else if (s < 7200)
    snprintf(buf, n, "%.1f min", s / 60);
  else
    snprintf(buf, n, "%.1f h", s / 3600);
}

static int write_png(const char *dir, int n_tubes)
{
  FILE *g = popen("command -v gnuplot > /dev/null 2>&1 && gnuplot", "w");
  if (!g)
    return 0;
  fprintf(g,
          "set terminal pngcairo size 900,600 noenhanced\n"
          "set output '%s/plate.png'\n"
          "set datafile separator ','\n"
          "set title 'Bulk pile of %d tubes: plate force against travel'\n"
          "set xlabel 'plate travel (mm)'\nset ylabel 'plate force (N)'\nset grid\n"
          "plot '%s/plate.csv' skip 1 using ($2*1000):3 with lines lw 2 title 'mean force over "
          "each sample'\n",
          dir, n_tubes, dir);
  int rc = pclose(g);
  return rc == 0;
}

/* libgomp's default wait policy spins at barriers; on a machine whose cores
 * are busy with other work that makes two threads slower than one (the
 * step has four barriers). Passive waiting costs microseconds per step.
 * Unless the caller chose a policy, re-run with a passive one (the results
 * do not depend on it). */
static void passive_wait_unless_chosen(char **argv)
{
  if (getenv("OMP_WAIT_POLICY"))
    return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) == 0)
    execv("/proc/self/exe", argv);
}

int main(int argc, char **argv)
{
  passive_wait_unless_chosen(argv);
  tubedem_bulk_def def;
  tubedem_bulk_def_init(&def, sizeof def);
  const char *out = "bulk_out", *restart = NULL;
  long vtk_every = 5000, ck_every = 0;
  int quiet = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    if (!strcmp(a, "--n") && more)
      def.n_tubes = atoi(argv[++i]);
    else if (!strcmp(a, "--seed") && more)
      def.seed = strtoull(argv[++i], NULL, 10);
    else if (!strcmp(a, "--threads") && more)
      def.threads = atoi(argv[++i]);
    else if (!strcmp(a, "--out") && more)
      out = argv[++i];
    else if (!strcmp(a, "--vtk-every") && more)
      vtk_every = atol(argv[++i]);
    else if (!strcmp(a, "--checkpoint-every") && more)
      ck_every = atol(argv[++i]);
    else if (!strcmp(a, "--restart") && more)
      restart = argv[++i];
    else if (!strcmp(a, "--settle-max") && more)
      def.settle_time_max = atof(argv[++i]);
    else if (!strcmp(a, "--plate-speed") && more)
      def.plate_speed = atof(argv[++i]);
    else if (!strcmp(a, "--quiet"))
      quiet = 1;
    else {
      usage();
      return 2;
    }
  }
  if (vtk_every < 0 || ck_every < 0) {
    usage();
    return 2;
  }
  if (mkdir(out, 0777) != 0 && errno != EEXIST) {
    fprintf(stderr, "bulk_pile: cannot create %s: %s\n", out, strerror(errno));
    return 1;
  }
  tubedem_error err;
  tubedem_bulk *b = NULL;
  if (tubedem_bulk_create(&def, &b, &err) != TUBEDEM_OK) {
    fprintf(stderr, "bulk_pile: %s\n", err.message);
    return 1;
  }
  tubedem_world *w = tubedem_bulk_get_world(b);
  char path[4096];
  snprintf(path, sizeof path, "%s/pile.tdck", out);
  if (restart && tubedem_bulk_checkpoint_load(b, restart, &err) != TUBEDEM_OK) {
    fprintf(stderr, "bulk_pile: %s\n", err.message);
    tubedem_bulk_destroy(b);
    return 1;
  }
  tubedem_bulk_info info;
  tubedem_bulk_get_info(b, &info);
  tubedem_world_stats stats;
  tubedem_world_get_stats(w, &stats);
  printf("bulk pile: %d tubes, box %.3f m, %d layers, top %.4f m; dt %.4g s (%.2f of the critical "
         "%.4g s); %d thread(s); %.0f bytes per tube\n",
         def.n_tubes, info.box_side, info.layers, info.initial_top, info.dt,
         info.dt / info.critical_dt, info.critical_dt, tubedem_world_get_threads(w),
         (double)stats.bytes / def.n_tubes);
  if (restart)
    printf("restarted from %s at t = %.6g s (step %llu, %s)\n", restart, tubedem_world_get_time(w),
           (unsigned long long)tubedem_world_get_step_count(w), phase_name(info.phase));

  tubedem_vtk_series *series = NULL;
  if (vtk_every > 0) {
    snprintf(path, sizeof path, "%s/pile.pvd", out);
    tubedem_vtk_def vd; /* raw binary frames: exact, and quick to write at 10^4 tubes */
    tubedem_vtk_def_init(&vd, sizeof vd);
    vd.format = TUBEDEM_VTK_BINARY;
    if (tubedem_vtk_series_open_with(path, &vd, &series, &err) != TUBEDEM_OK ||
        tubedem_vtk_series_write(series, w, &err) != TUBEDEM_OK) {
      fprintf(stderr, "bulk_pile: %s\n", err.message);
      return 1;
    }
  }
  const double t_wall0 = now(), t_sim0 = tubedem_world_get_time(w);
  const uint64_t steps0 = tubedem_world_get_step_count(w);
  double last_print = t_wall0;
  int last_phase = info.phase;
  /* advance in chunks that end on the output intervals */
  uint64_t chunk = 1000;
  if (vtk_every > 0 && (uint64_t)vtk_every < chunk)
    chunk = (uint64_t)vtk_every;
  if (ck_every > 0 && (uint64_t)ck_every < chunk)
    chunk = (uint64_t)ck_every;
  int rc = 0;
  while (info.phase != TUBEDEM_BULK_DONE) {
    uint64_t done = 0;
    tubedem_status s = tubedem_bulk_advance(b, chunk, &done);
    if (s != TUBEDEM_OK) {
      fprintf(stderr, "\nbulk_pile: step failed: %s\n", tubedem_world_last_error(w));
      rc = 1;
      break;
    }
    tubedem_bulk_get_info(b, &info);
    uint64_t steps = tubedem_world_get_step_count(w);
    if (series && (steps % (uint64_t)vtk_every == 0 || info.phase == TUBEDEM_BULK_DONE) &&
        tubedem_vtk_series_write(series, w, &err) != TUBEDEM_OK) {
      fprintf(stderr, "\nbulk_pile: %s\n", err.message);
      rc = 1;
      break;
    }
    int ck_now = (ck_every > 0 && steps % (uint64_t)ck_every == 0) ||
                 (last_phase == TUBEDEM_BULK_SETTLING && info.phase != TUBEDEM_BULK_SETTLING);
    if (ck_now) {
      snprintf(path, sizeof path, "%s/pile.tdck", out);
      if (tubedem_bulk_checkpoint_save(b, path, &err) != TUBEDEM_OK) {
        fprintf(stderr, "\nbulk_pile: %s\n", err.message);
        rc = 1;
        break;
      }
    }
    if (last_phase == TUBEDEM_BULK_SETTLING && info.phase != TUBEDEM_BULK_SETTLING && !quiet)
      fprintf(stderr, "\n%s at t = %.4f s (RMS speed %.3g m/s), pile height %.4f m; plate to %.4f m\n",
              info.settled ? "settled" : "settling time up", info.settle_time, info.rms_speed,
              info.pile_height, info.plate_target);
    last_phase = info.phase;
    double t = now();
    if (!quiet && (t - last_print >= 1.0 || info.phase == TUBEDEM_BULK_DONE)) {
      last_print = t;
      double rate = (double)(steps - steps0) / (t - t_wall0);
      double dt = tubedem_world_get_dt(w), left;
      const char *bound = "";
      if (info.phase == TUBEDEM_BULK_SETTLING) {
        /* at worst the whole settling time, then the compression from the
         * placed top (the settled pile is lower) */
        double remaining = (def.settle_time_max - tubedem_world_get_time(w)) +
                           (info.initial_top * (1 - def.compress_ratio)) / def.plate_speed;
        left = remaining / dt / rate;
        bound = "<= ";
      } else {
        left = (info.plate_height - info.plate_target) / def.plate_speed / dt / rate;
      }
      char eta[32];
      fmt_time(left, eta, sizeof eta);
      fprintf(stderr, "\rt = %.4f s  %-11s  %6.0f steps/s  %.3g sim s/s  plate %.4f m  ETA %s%s   ",
              tubedem_world_get_time(w), phase_name(info.phase), rate, rate * dt,
              info.plate_height, bound, eta);
    }
  }
  if (!quiet)
    fputc('\n', stderr);
  tubedem_vtk_series_close(series);
  double wall = now() - t_wall0;
  uint64_t steps = tubedem_world_get_step_count(w) - steps0;

  size_t n = info.n_samples;
  tubedem_bulk_sample *x = malloc((n ? n : 1) * sizeof *x);
  tubedem_bulk_get_samples(b, x, n);
  snprintf(path, sizeof path, "%s/plate.csv", out);
  FILE *f = fopen(path, "w");
  double peak = 0, peak_travel = 0;
  if (!f) {
    fprintf(stderr, "bulk_pile: cannot write %s\n", path);
    rc = 1;
  } else {
    fprintf(f, "time_s,travel_m,force_N,plate_height_m\n");
    for (size_t i = 0; i < n; i++) {
      fprintf(f, "%.9g,%.9g,%.9g,%.9g\n", x[i].time, x[i].travel, x[i].force, x[i].height);
      if (x[i].force > peak) {
        peak = x[i].force;
        peak_travel = x[i].travel;
      }
    }
    fclose(f);
  }
  int png = n > 1 && f && write_png(out, def.n_tubes);
  tubedem_world_get_stats(w, &stats);
  printf("%llu steps in %.1f s wall: %.3f ms per step, %.3g simulated s per wall s\n",
         (unsigned long long)steps, wall, steps ? 1e3 * wall / (double)steps : 0.0,
         wall > 0 ? (tubedem_world_get_time(w) - t_sim0) / wall : 0.0);
  if (isfinite(info.pile_height))
    printf("%s at t = %.4f s; pile height %.4f m; plate at %.4f m; %zu samples, largest force "
           "%.4g N at %.2f mm\n",
           info.settled ? "settled" : "settling time up", info.settle_time, info.pile_height,
           info.plate_height, n, peak, 1e3 * peak_travel);
  printf("contacts at the end %zu (Verlet list %zu pairs, %llu builds)\n", stats.contacts,
         stats.pairs, (unsigned long long)stats.pair_builds);
  printf("wrote %s/plate.csv%s%s%s\n", out, png ? ", plate.png" : " (no gnuplot: no PNG)",
         vtk_every > 0 ? ", pile.pvd" : "", ck_every > 0 || isfinite(info.pile_height) ? ", pile.tdck" : "");
  free(x);
  tubedem_bulk_destroy(b);
  return rc;
}
