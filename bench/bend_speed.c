/*
 * bend_speed: the cost of the three-point bending test.
 *
 *   bend_speed [--runs N] [--travel MM] [--rate MM_S] [--paper-only] [--full]
 *
 * 1. The paper's settings (Cu200-12.9, seven segments, 20 springs per joint,
 *    dt = 1e-6 s, 1 mm/s): microseconds per step over --travel mm of
 *    travel (default 1 mm = 1e6 steps), and the time the paper's 30 mm
 *    (3e7 steps) would take at that rate. That rate is the loading's, before
 *    the buckle: afterwards the central joints are flattened and bent beyond
 *    the series' range, and a step costs more, so the estimate is low.
 *    --full: also the whole 30 mm curve once, timed (about half a minute).
 *    --rate: the plunger's speed for both, mm/s (default 1, the paper's;
 *    10 goes through the same regimes ten times faster, for A/B rounds
 *    short enough to sit within one of a VM's speed spells).
 * 2. The accelerated quasi-static mode (inertia_scale 1000, 10 mm/s, the
 *    default dt fraction): wall time of the whole 10 mm curve, and its peak
 *    force against a reference run at 10 mm/s with true inertia (which is
 *    within 0.2% of the paper's 1 mm/s, see docs/validation.md).
 *
 * Each figure is the median of --runs runs (default 5). Prints CSV lines
 * "name,value,unit" after a header naming the machine. --paper-only: part
 * 1 alone (for instruction counts of the step at the paper's settings:
 * valgrind --tool=callgrind bend_speed --runs 1 --travel 0.05 --paper-only).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <tubedem/tubedem.h>

#include "bench_util.h"


static int run(const tubedem_bend_def *def, double *seconds, tubedem_bend_result *res)
{
  tubedem_error err;
  double t0 = now();
  tubedem_status s = tubedem_bend_run(def, NULL, 0, NULL, res, &err);
  *seconds = now() - t0;
  if (s != TUBEDEM_OK) {
    fprintf(stderr, "bend_speed: %s\n", err.message);
    return 0;
  }
  return 1;
}

int main(int argc, char **argv)
{
  int runs = 5, paper_only = 0, full = 0;
  double travel_mm = 1.0, rate_mm_s = 1.0;
  for (int i = 1; i < argc; i++) {
    long v;
    if (!strcmp(argv[i], "--runs") && i + 1 < argc)
      runs = bench_whole(argv[++i], 1, 99, &v) ? (int)v : -1;
    else if (!strcmp(argv[i], "--travel") && i + 1 < argc)
      travel_mm = bench_real(argv[++i], &travel_mm) ? travel_mm : NAN;
    else if (!strcmp(argv[i], "--rate") && i + 1 < argc)
      rate_mm_s = bench_real(argv[++i], &rate_mm_s) ? rate_mm_s : NAN;
    else if (!strcmp(argv[i], "--paper-only"))
      paper_only = 1;
    else if (!strcmp(argv[i], "--full"))
      full = 1;
    else {
      fprintf(stderr, "usage: bend_speed [--runs N] [--travel MM] [--rate MM_S] [--paper-only] [--full]\n");
      return 2;
    }
  }
  if (runs < 1 || runs > 99 || !(travel_mm > 0) || !(rate_mm_s > 0 && rate_mm_s <= 1000)) {
    fprintf(stderr, "bend_speed: --runs takes a whole number 1..99, --travel a number of mm > 0, "
                    "--rate a number of mm/s in (0, 1000]\n");
    return 2;
  }
  char host[256] = "unknown";
  gethostname(host, sizeof host - 1);
  printf("# bend_speed, tubedem %s, host %s, %ld cores online, median of %d runs\n",
         tubedem_version(), host, sysconf(_SC_NPROCESSORS_ONLN), runs);
  printf("name,value,unit\n");

  double t[99];
  tubedem_bend_result res;
  tubedem_bend_def def;

  /* 1. paper's settings */
  tubedem_bend_def_init(&def, sizeof def);
  tubedem_bend_def_table2(&def, 0);
  def.dt = 1e-6;
  def.rate = 1e-3 * rate_mm_s;
  def.max_travel = 1e-3 * travel_mm;
  def.sample_travel = 1e-5;
  uint64_t steps = 0;
  for (int r = 0; r < runs; r++) {
    if (!run(&def, &t[r], &res))
      return 1;
    steps = res.steps;
  }
  double tp = median(t, runs);
  double us = 1e6 * tp / (double)steps;
  printf("plunger_rate,%g,mm/s\n", rate_mm_s); /* 1: the paper's */
  printf("paper_settings_us_per_step,%.4f,us\n", us);
  /* 30 mm at the rate and dt above: 3e7 steps at the paper's */
  printf("paper_settings_30mm_estimate,%.2f,s\n", us * 1e-6 * (0.03 / def.rate / def.dt));
  printf("paper_settings_steps,%llu,steps\n", (unsigned long long)steps);
  if (full) {
    /* the figure itself: the whole curve, loading, buckle and all */
    def.max_travel = 0.03;
    double tf;
    if (!run(&def, &tf, &res))
      return 1;
    printf("paper_curve_30mm_time,%.2f,s\n", tf);
    printf("paper_curve_us_per_step,%.4f,us\n", 1e6 * tf / (double)res.steps);
    printf("paper_curve_steps,%llu,steps\n", (unsigned long long)res.steps);
  }
  if (paper_only)
    return 0;

  /* 2. accelerated mode against a reference */
  tubedem_bend_def_init(&def, sizeof def);
  tubedem_bend_def_table2(&def, 0);
  def.rate = 1e-2;
  def.max_travel = 0.01;
  double tref;
  if (!run(&def, &tref, &res))
    return 1;
  double peak_ref = res.peak_force;
  def.tube.inertia_scale = 1000.0;
  for (int r = 0; r < runs; r++)
    if (!run(&def, &t[r], &res))
      return 1;
  double ta = median(t, runs);
  printf("reference_peak_force,%.4f,N\n", peak_ref);
  printf("accelerated_peak_force,%.4f,N\n", res.peak_force);
  printf("accelerated_peak_error,%.4f,%%\n", 100.0 * fabs(res.peak_force - peak_ref) / peak_ref);
  printf("accelerated_curve_time,%.4f,s\n", ta);
  printf("accelerated_steps,%llu,steps\n", (unsigned long long)res.steps);
  return 0;
}
