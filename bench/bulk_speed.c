/*
 * bulk_speed: the cost of a step of the bulk scene (bulk.h, docs/bulk.md).
 *
 *   bulk_speed [--n N] [--threads LIST] [--runs R] [--steps S] [--seed K]
 *              [--settle-max T] [--deposit T] [--state FILE] [--cold K]
 *              [--vs N2 [--vs-steps S2] [--vs-state FILE2]]
 *
 * Builds the scene with N tubes (default 1000), deposits it until settled
 * (or --settle-max simulated seconds; --deposit T instead stops after T
 * simulated seconds of deposition, the same for every N, for the scaling
 * figure and the side-by-side peer runs), and saves the settled world's state
 * in memory. Then for each thread count in LIST (default "1,2") and each of
 * R runs (default 5) it restores that state, steps S steps (default 2000)
 * and times them. The runs restart from the same state, so every run does
 * the same work; the final states of all thread counts are compared bit for
 * bit (they must be equal). --state FILE saves/loads the settled state as a
 * checkpoint (checkpoint.h), so a second invocation skips the settling.
 *
 * --cold K (K >= 2) then also builds K - 1 more worlds of the same scene,
 * restores the same state in all K and steps them in turn, one step each:
 * every world's step starts with its data pushed out of the caches by the
 * others (K copies of a 1000-tube world, 13 MB each, do not fit in the
 * caches). That is the cost per step of a world of N tubes whose data comes
 * from memory: an estimate of what a world of K N tubes would cost if its
 * step were arranged as K blocks of N tubes, each in cache through all its
 * passes (docs/bulk.md, "What blocking could give").
 *
 * --vs N2 also prepares the scene with N2 tubes the same way (its state in
 * --vs-state FILE2) and times S2 of its steps (default S N / N2, at least
 * 10) right after each run of the first, on the same thread count: the
 * scaling ratio N2 over N per run, both sizes in the same few seconds of
 * the machine. Its figures are prefixed "vs_"; vs_ratio_threads_T is the
 * median of the runs' ratios, vs_ratio_of_fastest_threads_T the fastest
 * run of N2 over the fastest of N. Each run of N starts with the other
 * world's data in the caches (its first step of S pays for it). --cold
 * uses the first size only.
 *
 * Prints CSV lines "name,value,unit" after a header naming the machine:
 * ms per step (median, min, max) per thread count, the stable dt, simulated
 * seconds per wall second, pairs, contacts, memory per tube.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

#include "bench_util.h"


static void cpu_model(char *out, size_t n)
{
  snprintf(out, n, "unknown");
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (!f)
    return;
  char line[512];
  while (fgets(line, sizeof line, f)) {
    if (!strncmp(line, "model name", 10)) {
      char *c = strchr(line, ':');
      if (c) {
        c++;
        while (*c == ' ')
          c++;
        c[strcspn(c, "\n")] = 0;
        snprintf(out, n, "%s", c);
      }
      break;
    }
  }
  fclose(f);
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

/* Restores `state` in worlds bs[0..k) on `threads` threads, steps them in
 * turn, one step each, `steps` times; returns ms per world-step, or NAN
 * (the error printed). */
static double in_turn(tubedem_bulk **bs, int k, int threads, long steps, const unsigned char *state,
                      size_t size)
{
  tubedem_error err;
  for (int i = 0; i < k; i++) {
    tubedem_world *w = tubedem_bulk_get_world(bs[i]);
    tubedem_world_set_threads(w, threads);
    if (tubedem_world_load_state(w, state, size, &err) != TUBEDEM_OK) {
      fprintf(stderr, "bulk_speed: --cold: %s\n", err.message);
      return NAN;
    }
  }
  double t0 = now();
  for (long s = 0; s < steps; s++)
    for (int i = 0; i < k; i++) {
      tubedem_world *w = tubedem_bulk_get_world(bs[i]);
      if (tubedem_world_step(w, 1) != TUBEDEM_OK) {
        fprintf(stderr, "bulk_speed: --cold: %s\n", tubedem_world_last_error(w));
        return NAN;
      }
    }
  return 1e3 * (now() - t0) / ((double)steps * k);
}

/* --cold K: K worlds of the scene, each restored to `state`. Each run steps
 * the first world alone (warm: its data stays in the caches from step to
 * step) and then all K in turn (cold), one after the other, so that the
 * ratio of the two is measured in the same spell of the machine. Prints
 * for each thread count the medians over `runs` runs of ms per world-step,
 * warm and cold, and of the per-run ratios. */
static int cold_runs(const tubedem_bulk_def *def0, int k, const int *tl, int ntl, int runs, long steps,
                     const unsigned char *state, size_t size)
{
  tubedem_bulk_def def = *def0;
  tubedem_bulk **bs = calloc((size_t)k, sizeof *bs);
  double *warm = malloc(sizeof(double) * (size_t)runs), *cold = malloc(sizeof(double) * (size_t)runs),
         *ratio = malloc(sizeof(double) * (size_t)runs);
  tubedem_error err;
  int rc = 1;
  if (!bs || !warm || !cold || !ratio) {
    fprintf(stderr, "bulk_speed: --cold: out of memory\n");
    goto done;
  }
  for (int i = 0; i < k; i++)
    if (tubedem_bulk_create(&def, &bs[i], &err) != TUBEDEM_OK) {
      fprintf(stderr, "bulk_speed: --cold: %s\n", err.message);
      goto done;
    }
  for (int t = 0; t < ntl; t++) {
    for (int r = 0; r < runs; r++) {
      warm[r] = in_turn(bs, 1, tl[t], steps, state, size);
      cold[r] = in_turn(bs, k, tl[t], steps, state, size);
      if (isnan(warm[r]) || isnan(cold[r]))
        goto done;
      ratio[r] = cold[r] / warm[r];
    }
    int used = tubedem_world_get_threads(tubedem_bulk_get_world(bs[0]));
    printf("ms_per_step_warm_threads_%d,%.4f,ms\n", used, median(warm, runs));
    printf("ms_per_step_cold_%d_worlds_threads_%d,%.4f,ms\n", k, used, median(cold, runs));
    printf("cold_over_warm_threads_%d,%.3f,(median of the runs' ratios)\n", used, median(ratio, runs));
  }
  rc = 0;
done:
  for (int i = 0; bs && i < k; i++)
    tubedem_bulk_destroy(bs[i]);
  free(bs);
  free(warm);
  free(cold);
  free(ratio);
  return rc;
}

/* The scene with n tubes, settled (or deposited for `deposit` s when > 0),
 * from `state_file` when it exists, else settled here and saved there
 * (when given). Prints the scene's figures, each name prefixed by `pfx`.
 * NULL on failure (the error printed). */
static tubedem_bulk *scene(const tubedem_bulk_def *def, double deposit, const char *state_file,
                           const char *pfx)
{
  tubedem_bulk *b = NULL;
  tubedem_error err;
  if (tubedem_bulk_create(def, &b, &err) != TUBEDEM_OK) {
    fprintf(stderr, "bulk_speed: %s\n", err.message);
    return NULL;
  }
  tubedem_world *w = tubedem_bulk_get_world(b);
  tubedem_bulk_info info;
  tubedem_bulk_get_info(b, &info);
  printf("%sdt,%.6g,s\n%scritical_dt,%.6g,s\n%sbox_side,%.6g,m\n", pfx, info.dt, pfx,
         info.critical_dt, pfx, info.box_side);

  if (state_file && access(state_file, R_OK) == 0) {
    if (tubedem_checkpoint_load(w, state_file, &err) != TUBEDEM_OK) {
      fprintf(stderr, "bulk_speed: %s (delete it to settle afresh)\n", err.message);
      tubedem_bulk_destroy(b);
      return NULL;
    }
    fprintf(stderr, "bulk_speed: settled state from %s (t = %g s)\n", state_file,
            tubedem_world_get_time(w));
    return b;
  }
  double t0 = now();
  uint64_t chunk = 2000;
  while (info.phase == TUBEDEM_BULK_SETTLING && !(deposit > 0 && tubedem_world_get_time(w) >= deposit)) {
    uint64_t done = 0, want = chunk;
    if (deposit > 0) {
      /* stop on the first step at or after the deposition time, so that
       * every N stops at the same simulated time */
      double left = ceil((deposit - tubedem_world_get_time(w)) / tubedem_world_get_dt(w));
      if (left < (double)want)
        want = left < 1 ? 1 : (uint64_t)left;
    }
    tubedem_status s = tubedem_bulk_advance(b, want, &done);
    if (s != TUBEDEM_OK) {
      fprintf(stderr, "bulk_speed: settling: %s\n", tubedem_world_last_error(w));
      tubedem_bulk_destroy(b);
      return NULL;
    }
    tubedem_bulk_get_info(b, &info);
    double el = now() - t0;
    fprintf(stderr, "\rsettling: t = %.4f s, %.0f steps/s, max speed %.3g m/s   ",
            tubedem_world_get_time(w), (double)tubedem_world_get_step_count(w) / el, info.max_speed);
  }
  fprintf(stderr, "\n");
  printf("%ssettle_time,%.6g,s\n%ssettled_by_speed,%d,\n%ssettle_wall,%.3f,s\n%spile_height,%.6g,m\n",
         pfx, deposit > 0 ? tubedem_world_get_time(w) : info.settle_time, pfx,
         deposit > 0 ? 0 : info.settled, pfx, now() - t0, pfx,
         deposit > 0 ? tubedem_world_get_max_z(w) : info.pile_height);
  fflush(stdout);
  if (state_file && tubedem_checkpoint_save(w, state_file, &err) != TUBEDEM_OK) {
    fprintf(stderr, "bulk_speed: %s\n", err.message);
    tubedem_bulk_destroy(b);
    return NULL;
  }
  return b;
}

/* A world's whole state as a malloc'ed blob (*size set); NULL when out of
 * memory (the error printed). */
static unsigned char *state_blob(const tubedem_world *w, size_t *size)
{
  *size = 0;
  tubedem_world_get_state_size(w, size);
  unsigned char *p = malloc(*size);
  if (!p) {
    fprintf(stderr, "bulk_speed: out of memory for a state (%zu bytes)\n", *size);
    return NULL;
  }
  tubedem_world_save_state(w, p, *size, NULL);
  return p;
}

/* One timed run: `state` restored into w, then `steps` steps; ms per step,
 * or NAN (the error printed). */
static double timed_run(tubedem_world *w, const unsigned char *state, size_t size, long steps)
{
  tubedem_error err;
  if (tubedem_world_load_state(w, state, size, &err) != TUBEDEM_OK) {
    fprintf(stderr, "bulk_speed: %s\n", err.message);
    return NAN;
  }
  double t0 = now();
  if (tubedem_world_step(w, (uint64_t)steps) != TUBEDEM_OK) {
    fprintf(stderr, "bulk_speed: %s\n", tubedem_world_last_error(w));
    return NAN;
  }
  return 1e3 * (now() - t0) / (double)steps;
}

/* Whether w's state equals the blob *ref; the first call (*ref NULL) takes
 * w's state as the reference. -1 when out of memory. */
static int same_as(const tubedem_world *w, unsigned char **ref, size_t *ref_size)
{
  size_t sz = 0;
  unsigned char *mine = state_blob(w, &sz);
  if (!mine)
    return -1;
  if (!*ref) {
    *ref = mine;
    *ref_size = sz;
    return 1;
  }
  int same = sz == *ref_size && memcmp(*ref, mine, sz) == 0;
  free(mine);
  return same;
}

/* Whether paths a and b name one existing file (links and spellings such
 * as "./x" and "x" included). */
static int same_file(const char *a, const char *b)
{
  struct stat sa, sb;
  return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* Whether --state and --vs-state name two files (either NULL: yes); 0 with
 * the error printed when not. Checked before settling and again after the
 * first size's state is saved: two spellings of one file that did not exist
 * yet are the same file then. */
static int states_apart(const char *state_file, const char *vs_state)
{
  if (!state_file || !vs_state || (strcmp(state_file, vs_state) && !same_file(state_file, vs_state)))
    return 1;
  fprintf(stderr, "bulk_speed: --vs-state '%s': the same file as --state '%s'; the two sizes need a state each\n",
          vs_state, state_file);
  return 0;
}

/* A state file option's value: one that can be read, or created where it
 * is to be saved, so that a settling of minutes is not lost at its end.
 * 0 with the error printed when not (NULL: no file, fine). */
static int state_usable(const char *opt, const char *path)
{
  if (!path)
    return 1;
  if (!*path) {
    fprintf(stderr, "bulk_speed: %s '': expected a file name\n", opt);
    return 0;
  }
  if (access(path, F_OK) == 0) {
    if (access(path, R_OK) != 0) {
      fprintf(stderr, "bulk_speed: %s '%s': the file exists but cannot be read\n", opt, path);
      return 0;
    }
    return 1;
  }
  /* try to create it (checkpoint.h saves through PATH.tmp, then renames) */
  char tmp[4096];
  if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp", path) >= sizeof tmp) {
    fprintf(stderr, "bulk_speed: %s '%s': path too long\n", opt, path);
    return 0;
  }
  int existed = access(tmp, F_OK) == 0;
  FILE *f = fopen(tmp, "ab");
  if (!f) {
    fprintf(stderr, "bulk_speed: %s '%s': no such file, and '%s' cannot be created (the state is saved there after settling)\n",
            opt, path, tmp);
    return 0;
  }
  fclose(f);
  if (!existed)
    remove(tmp);
  return 1;
}

/* The median of v[0..n) (sorts v), its least and greatest values. */
static double median_lo_hi(double *v, int n, double *lo, double *hi)
{
  double m = median(v, n);
  *lo = v[0];
  *hi = v[n - 1];
  return m;
}

/* The world's counts and memory, each name prefixed by `pfx`. */
static void print_stats(const tubedem_world *w, int n_tubes, const char *pfx)
{
  tubedem_world_stats st;
  tubedem_world_get_stats(w, &st);
  printf("%ssegments,%zu,\n%spairs,%zu,\n%scontacts,%zu,\n%spair_builds_last_run,%llu,\n%sskin,%.3g,m\n",
         pfx, st.segments, pfx, st.pairs, pfx, st.contacts, pfx, (unsigned long long)st.pair_builds, pfx,
         st.skin);
  printf("%sbytes_per_tube,%.0f,B\n", pfx, (double)st.bytes / n_tubes);
}

int main(int argc, char **argv)
{
  passive_wait_unless_chosen(argv);
  setvbuf(stdout, NULL, _IOLBF, 0); /* figures appear as they are measured */
  int n_tubes = 1000, runs = 5;
  long steps = 2000;
  unsigned long long seed = 1;
  double settle_max = 1.0, deposit = 0;
  int cold = 0, vs = 0;
  long vs_steps = 0;
  const char *threads_list = "1,2", *state_file = NULL, *vs_state = NULL;
  for (int i = 1; i < argc; i++) {
    const char *o = argv[i], *a = i + 1 < argc ? argv[i + 1] : NULL;
    long v;
    static const char *const valued[] = {"--n",      "--threads",    "--runs",  "--steps", "--seed",
                                         "--settle-max", "--deposit", "--state", "--cold", "--vs",
                                         "--vs-steps", "--vs-state"};
    if (!a)
      for (size_t k = 0; k < sizeof valued / sizeof *valued; k++)
        if (!strcmp(o, valued[k])) {
          fprintf(stderr, "bulk_speed: %s: expected a value after it\n", o);
          return 2;
        }
    int ok = a != NULL;
    if (ok && !strcmp(o, "--n"))
      ok = bench_whole(a, 1, 1000000, &v) && (n_tubes = (int)v, 1);
    else if (ok && !strcmp(o, "--threads"))
      threads_list = a;
    else if (ok && !strcmp(o, "--runs"))
      ok = bench_whole(a, 1, 99, &v) && (runs = (int)v, 1);
    else if (ok && !strcmp(o, "--steps"))
      ok = bench_whole(a, 1, 100000000, &steps);
    else if (ok && !strcmp(o, "--seed"))
      ok = bench_whole(a, 0, 2147483647, &v) && (seed = (unsigned long long)v, 1);
    else if (ok && !strcmp(o, "--settle-max"))
      ok = bench_real(a, &settle_max) && settle_max > 0;
    else if (ok && !strcmp(o, "--deposit"))
      ok = bench_real(a, &deposit) && deposit >= 0;
    else if (ok && !strcmp(o, "--state"))
      state_file = a;
    else if (ok && !strcmp(o, "--cold"))
      ok = bench_whole(a, 2, 64, &v) && (cold = (int)v, 1);
    else if (ok && !strcmp(o, "--vs"))
      ok = bench_whole(a, 1, 1000000, &v) && (vs = (int)v, 1);
    else if (ok && !strcmp(o, "--vs-steps"))
      ok = bench_whole(a, 1, 100000000, &vs_steps);
    else if (ok && !strcmp(o, "--vs-state"))
      vs_state = a;
    else {
      fprintf(stderr, "usage: bulk_speed [--n N] [--threads 1,2] [--runs R] [--steps S] [--seed K] "
                      "[--settle-max T] [--deposit T] [--state FILE] [--cold K] "
                      "[--vs N2 [--vs-steps S2] [--vs-state FILE2]]\n");
      return 2;
    }
    if (!ok) {
      fprintf(stderr, "bulk_speed: %s '%s': expected %s\n", o, a,
              !strcmp(o, "--cold")         ? "a whole number of worlds from 2 to 64"
              : !strcmp(o, "--runs")       ? "a whole number from 1 to 99"
              : !strcmp(o, "--settle-max") ? "simulated seconds > 0"
              : !strcmp(o, "--deposit")    ? "simulated seconds >= 0"
              : !strcmp(o, "--seed")       ? "a whole number from 0 to 2147483647"
              : !strcmp(o, "--n") || !strcmp(o, "--vs") ? "a whole number of tubes from 1 to 1000000"
                                           : "a whole number of steps from 1 to 100000000");
      return 2;
    }
    i++;
  }
  if (!vs && (vs_steps || vs_state)) {
    fprintf(stderr, "bulk_speed: %s: only with --vs N2\n", vs_steps ? "--vs-steps" : "--vs-state");
    return 2;
  }
  if (!state_usable("--state", state_file) || !state_usable("--vs-state", vs_state))
    return 2;
  if (vs && !states_apart(state_file, vs_state))
    return 2;
  if (vs && !vs_steps) {
    /* about the same wall time for both sizes */
    double s2 = (double)steps * n_tubes / vs;
    vs_steps = s2 < 10 ? 10 : s2 > 100000000 ? 100000000 : (long)s2;
  }
  int tl[16], ntl = 0;
  for (const char *p = threads_list; *p && ntl < 16;) {
    long t;
    char *end;
    t = strtol(p, &end, 10);
    if (end == p || (*end != ',' && *end != '\0') || t < 1 || t > 256) {
      fprintf(stderr, "bulk_speed: --threads '%s': expected thread counts from 1 to 256, comma-separated\n",
              threads_list);
      return 2;
    }
    tl[ntl++] = (int)t;
    if (!*end)
      break;
    p = end + 1;
  }
  if (ntl < 1) {
    fprintf(stderr, "bulk_speed: --threads '%s': expected at least one thread count\n", threads_list);
    return 2;
  }
  char host[256] = "unknown", cpu[256];
  gethostname(host, sizeof host - 1);
  cpu_model(cpu, sizeof cpu);
  double load[3] = {NAN, NAN, NAN};
  FILE *la = fopen("/proc/loadavg", "r");
  if (la) {
    if (fscanf(la, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3)
      load[0] = NAN;
    fclose(la);
  }
  printf("# bulk_speed, tubedem %s, host %s, cpu '%s', %ld cores online, load average %.2f at "
         "start, OMP_WAIT_POLICY %s, N = %d, median of %d runs of %ld steps\n",
         tubedem_version(), host, cpu, sysconf(_SC_NPROCESSORS_ONLN), load[0],
         getenv("OMP_WAIT_POLICY") ? getenv("OMP_WAIT_POLICY") : "(default)", n_tubes, runs,
         steps);
  if (vs)
    printf("# vs: N2 = %d, %ld steps per run, each run right after one of N = %d\n", vs, vs_steps,
           n_tubes);

  tubedem_bulk_def def;
  tubedem_bulk_def_init(&def, sizeof def);
  def.n_tubes = n_tubes;
  def.seed = seed;
  def.threads = tl[ntl - 1] > 0 ? tl[ntl - 1] : 0; /* settle with the most threads asked for */
  def.settle_time_max = deposit > 0 ? deposit + 1.0 : settle_max;
  tubedem_bulk *b = scene(&def, deposit, state_file, "");
  if (!b)
    return 1;
  tubedem_world *w = tubedem_bulk_get_world(b);
  if (vs && !states_apart(state_file, vs_state))
    return 2;
  tubedem_bulk_def vdef = def;
  vdef.n_tubes = vs;
  tubedem_bulk *vb = vs ? scene(&vdef, deposit, vs_state, "vs_") : NULL;
  if (vs && !vb)
    return 1;
  tubedem_world *vw = vb ? tubedem_bulk_get_world(vb) : NULL;
  size_t size = 0, vsize = 0;
  unsigned char *settled = state_blob(w, &size), *vsettled = vw ? state_blob(vw, &vsize) : NULL;
  double *ms = malloc(sizeof(double) * (size_t)runs), *vms = malloc(sizeof(double) * (size_t)runs),
         *ratio = malloc(sizeof(double) * (size_t)runs);
  if (!settled || (vw && !vsettled) || !ms || !vms || !ratio) {
    fprintf(stderr, "bulk_speed: out of memory\n");
    return 1;
  }
  double ms1 = NAN, ms_best_multi = NAN;
  int identical = 1;
  /* the final state of each thread count's last run, compared across
   * thread counts (its length varies with the contact count, so it is
   * compared too) */
  unsigned char *final0 = NULL, *vfinal0 = NULL;
  size_t final0_size = 0, vfinal0_size = 0;
  for (int k = 0; k < ntl; k++) {
    tubedem_world_set_threads(w, tl[k]);
    if (vw)
      tubedem_world_set_threads(vw, tl[k]);
    for (int r = 0; r < runs; r++) {
      /* --vs: the other size right after, so that both see the same spell
       * of the machine */
      ms[r] = timed_run(w, settled, size, steps);
      if (isnan(ms[r]))
        return 1;
      if (vw) {
        vms[r] = timed_run(vw, vsettled, vsize, vs_steps);
        if (isnan(vms[r]))
          return 1;
        ratio[r] = vms[r] / ms[r];
      }
    }
    int same = same_as(w, &final0, &final0_size);
    if (same >= 0 && vw) {
      int vsame = same_as(vw, &vfinal0, &vfinal0_size);
      same = vsame < 0 ? vsame : same && vsame;
    }
    if (same < 0)
      return 1;
    identical = identical && same;
    int used = tubedem_world_get_threads(w);
    double lo, hi, med = median_lo_hi(ms, runs, &lo, &hi);
    printf("ms_per_step_threads_%d,%.4f,ms (min %.4f max %.4f)\n", used, med, lo, hi);
    printf("sim_s_per_wall_s_threads_%d,%.4g,s/s\n", used, tubedem_world_get_dt(w) / (1e-3 * med));
    if (vw) {
      double vlo, vhi, vmed = median_lo_hi(vms, runs, &vlo, &vhi), rlo, rhi;
      double rmed = median_lo_hi(ratio, runs, &rlo, &rhi);
      printf("vs_ms_per_step_threads_%d,%.4f,ms (min %.4f max %.4f)\n", used, vmed, vlo, vhi);
      printf("vs_ratio_threads_%d,%.3f,(median of the runs' ratios %d over %d tubes; min %.3f max %.3f)\n",
             used, rmed, vs, n_tubes, rlo, rhi);
      printf("vs_ratio_of_fastest_threads_%d,%.3f,\n", used, vlo / lo);
    }
    if (used == 1)
      ms1 = med;
    else if (!(ms_best_multi <= med))
      ms_best_multi = med;
  }
  if (isfinite(ms1) && isfinite(ms_best_multi))
    printf("speedup_multi_vs_1,%.3f,\n", ms1 / ms_best_multi);
  if (cold >= 2 && cold_runs(&def, cold, tl, ntl, runs, steps, settled, size) != 0)
    return 1;
  printf("identical_across_threads,%d,\n", identical);
  print_stats(w, n_tubes, "");
  if (vw)
    print_stats(vw, vs, "vs_");
  free(ms);
  free(vms);
  free(ratio);
  free(settled);
  free(vsettled);
  free(final0);
  free(vfinal0);
  tubedem_bulk_destroy(b);
  tubedem_bulk_destroy(vb);
  return identical ? 0 : 3;
}
