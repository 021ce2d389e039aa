/*
 * three_point_bend: the paper's combined bending and denting test
 * (Leblicq et al. 2015, Sec. 2.3) for any of its ten Table 1/Table 2
 * configurations, through tubedem_bend_run().
 *
 *   three_point_bend [--config N|LABEL] [--all] [--rate MM_S] [--travel MM]
 *                    [--unload MM] [--pivot centroid|centre] [--out PREFIX] [--vtk EVERY]
 *                    [--quiet]
 *
 * Writes PREFIX.csv (the force-deflection curve) and, when gnuplot is
 * installed, PREFIX.png; prints the peak force and the plunger travel at the
 * peak. --all runs the ten configurations and prints a table.
 */
#define _POSIX_C_SOURCE 200809L /* popen */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <tubedem/tubedem.h>

#define MAX_SAMPLES 200000

static void usage(FILE *f)
{
  fprintf(f,
          "usage: three_point_bend [options]\n"
          "  --config N|LABEL  Table 2 configuration, 0..9 or a label (default 0, Cu200-12.9)\n"
          "  --list            list the configurations and exit\n"
          "  --all             run all ten configurations and print a table\n"
          "  --rate MM_S       plunger speed in mm/s (default 1, the paper's)\n"
          "  --travel MM       plunger travel in mm (default 10)\n"
          "  --unload MM       after the travel, return to this travel (default: no unloading)\n"
          "  --friction MU     Coulomb friction at supports and plunger (default 0.4)\n"
          "  --gamma-t G       Werner-Haff coefficient, N s/m (default 200)\n"
          "  --inertia-scale S mass and inertia multiplied by S >= 1 for the integrator only\n"
          "                    (a larger stable step: the accelerated quasi-static mode)\n"
          "  --dt-fraction F   time step as a fraction of the critical one (default 0.5)\n"
          "  --pivot P         centroid (default) or centre: where the flattened springs act\n"
          "  --out PREFIX      output file prefix (default three_point_bend)\n"
          "  --vtk EVERY       also write PREFIX.pvd and a .vtp frame every EVERY samples\n"
          "                    (tube centreline, radius, xi, delta, contact forces; ParaView)\n"
          "  --quiet           no progress on stderr\n"
          "  --help            this text\n");
}

static int parse_double(const char *opt, const char *s, double *v)
{
  char *end;
  errno = 0;
  double x = strtod(s, &end);
  if (errno || end == s || *end || !isfinite(x)) {
    fprintf(stderr, "three_point_bend: %s '%s': expected a finite number\n", opt, s);
    return 0;
  }
  *v = x;
  return 1;
}

static int find_config(const char *s)
{
  char *end;
  long k = strtol(s, &end, 10);
  if (*s && !*end && k >= 0 && k < TUBEDEM_BEND_TABLE2_COUNT)
    return (int)k;
  for (int i = 0; i < TUBEDEM_BEND_TABLE2_COUNT; i++)
    if (strcmp(s, tubedem_bend_table2_label(i)) == 0)
      return i;
  return -1;
}

typedef struct progress {
  int quiet;
  int last;
  const char *label;
} progress;

static int on_progress(double fraction, void *user)
{
  progress *p = user;
  int pc = (int)(fraction * 100.0);
  if (!p->quiet && pc / 10 != p->last / 10) {
    fprintf(stderr, "\r%s: %3d%%", p->label, pc);
    if (pc >= 100)
      fputc('\n', stderr);
    fflush(stderr);
  }
  p->last = pc;
  return 0;
}

static int write_csv(const char *path, const tubedem_bend_sample *s, size_t n, const char *label)
{
  FILE *f = fopen(path, "w");
  if (!f) {
    fprintf(stderr, "three_point_bend: cannot write %s: %s\n", path, strerror(errno));
    return 0;
  }
  fprintf(f, "# three-point bend, %s (tubedem %s)\n", label, tubedem_version());
  fprintf(f, "travel_mm,force_N,deflection_mm,time_s,kinetic_J,work_J\n");
  for (size_t i = 0; i < n; i++)
    fprintf(f, "%.6f,%.6f,%.6f,%.6f,%.6e,%.6e\n", 1e3 * s[i].travel, s[i].force,
            1e3 * s[i].deflection, s[i].time, s[i].kinetic, s[i].work);
  if (fclose(f) != 0) {
    fprintf(stderr, "three_point_bend: error writing %s\n", path);
    return 0;
  }
  return 1;
}

/* gnuplot draws the PNG; without it the CSV still stands. */
static void plot(const char *csv, const char *png, const char *label, double peak_f, double peak_d)
{
  if (system("command -v gnuplot >/dev/null 2>&1") != 0) {
    fprintf(stderr, "three_point_bend: gnuplot not found: wrote %s, no plot\n", csv);
    return;
  }
  FILE *g = popen("gnuplot", "w");
  if (!g) {
    fprintf(stderr, "three_point_bend: cannot run gnuplot: no plot\n");
    return;
  }
  fprintf(g,
          "set terminal pngcairo size 900,600 noenhanced\n"
          "set output '%s'\n"
          "set datafile separator ','\n"
          "set title 'Three-point bend, %s (tubedem)'\n"
          "set xlabel 'plunger travel (mm)'\nset ylabel 'plunger force (N)'\n"
          "set grid\nset key top left\n"
          "set label 1 sprintf('peak %%.1f N at %%.2f mm', %g, %g) at %g, %g offset 1,1\n"
          "plot '%s' skip 2 using 1:2 with lines lw 2 title 'simulation', "
          "'-' using 1:2 with points pt 7 ps 1.5 title 'peak'\n%g,%g\ne\n",
          png, label, peak_f, 1e3 * peak_d, 1e3 * peak_d, peak_f, csv, 1e3 * peak_d, peak_f);
  if (pclose(g) != 0)
    fprintf(stderr, "three_point_bend: gnuplot failed: no plot\n");
}

typedef struct vtk_out {
  tubedem_vtk_series *series;
  int every, count;
} vtk_out;

static int on_frame(const tubedem_world *world, const tubedem_bend_sample *sample, void *user)
{
  (void)sample;
  vtk_out *v = user;
  if (v->count++ % v->every != 0)
    return 0;
  tubedem_error err;
  if (tubedem_vtk_series_write(v->series, world, &err) != TUBEDEM_OK) {
    fprintf(stderr, "three_point_bend: %s\n", err.message);
    return 1;
  }
  return 0;
}

static vtk_out *opt_vtk = NULL;
static double opt_friction = 0.4, opt_gamma_t = 200.0, opt_dt_fraction = 0.5, opt_inertia = 1.0;

static int run_one(int config, double rate, double travel, double unload, int pivot, int quiet,
                   tubedem_bend_sample *samples, size_t *n, tubedem_bend_result *res)
{
  tubedem_bend_def def;
  tubedem_bend_def_init(&def, sizeof def);
  tubedem_bend_def_table2(&def, config);
  def.friction_support = def.friction_plunger = opt_friction;
  def.gamma_t = opt_gamma_t;
  def.dt_fraction = opt_dt_fraction;
  def.tube.inertia_scale = opt_inertia;
  if (opt_vtk) {
    def.frame = on_frame;
    def.frame_user_data = opt_vtk;
  }
  def.rate = rate;
  def.max_travel = travel;
  def.unload_travel = unload;
  def.bending.pivot = pivot;
  progress p = {quiet, -1, tubedem_bend_table2_label(config)};
  def.progress = on_progress;
  def.progress_user_data = &p;
  tubedem_error err;
  tubedem_status s = tubedem_bend_run(&def, samples, MAX_SAMPLES, n, res, &err);
  if (s != TUBEDEM_OK) {
    fprintf(stderr, "three_point_bend: %s\n", err.message);
    return 0;
  }
  return 1;
}

int main(int argc, char **argv)
{
  int config = 0, all = 0, quiet = 0, pivot = TUBEDEM_PIVOT_CENTROID;
  double rate = 1.0, travel = 10.0, unload = -1.0;
  const char *out = "three_point_bend";
  int vtk_every = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!strcmp(a, "--list")) {
      for (int k = 0; k < TUBEDEM_BEND_TABLE2_COUNT; k++)
        printf("%d %s\n", k, tubedem_bend_table2_label(k));
      return 0;
    } else if (!strcmp(a, "--all")) {
      all = 1;
    } else if (!strcmp(a, "--quiet")) {
      quiet = 1;
    } else if (v && !strcmp(a, "--config")) {
      config = find_config(v);
      if (config < 0) {
        fprintf(stderr, "three_point_bend: --config '%s': expected 0..9 or a label (see --list)\n", v);
        return 2;
      }
      i++;
    } else if (v && !strcmp(a, "--rate")) {
      if (!parse_double(a, v, &rate))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--travel")) {
      if (!parse_double(a, v, &travel))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--unload")) {
      if (!parse_double(a, v, &unload))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--friction")) {
      if (!parse_double(a, v, &opt_friction))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--gamma-t")) {
      if (!parse_double(a, v, &opt_gamma_t))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--inertia-scale")) {
      if (!parse_double(a, v, &opt_inertia))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--dt-fraction")) {
      if (!parse_double(a, v, &opt_dt_fraction))
        return 2;
      i++;
    } else if (v && !strcmp(a, "--pivot")) {
      if (!strcmp(v, "centroid"))
        pivot = TUBEDEM_PIVOT_CENTROID;
      else if (!strcmp(v, "centre"))
        pivot = TUBEDEM_PIVOT_CENTRE;
      else {
        fprintf(stderr, "three_point_bend: --pivot '%s': expected centroid or centre\n", v);
        return 2;
      }
      i++;
    } else if (v && !strcmp(a, "--vtk")) {
      char *end;
      long k = strtol(v, &end, 10);
      if (*end || k < 1 || k > 1000000) {
        fprintf(stderr, "three_point_bend: --vtk '%s': expected a whole number of samples >= 1\n", v);
        return 2;
      }
      vtk_every = (int)k;
      i++;
    } else if (v && !strcmp(a, "--out")) {
      out = v;
      i++;
    } else {
      fprintf(stderr, "three_point_bend: unknown or incomplete option '%s'\n", a);
      usage(stderr);
      return 2;
    }
  }
  if (!(rate > 0) || !(travel > 0)) {
    fprintf(stderr, "three_point_bend: --rate and --travel must be > 0\n");
    return 2;
  }
  tubedem_bend_sample *samples = malloc(MAX_SAMPLES * sizeof *samples);
  if (!samples) {
    fprintf(stderr, "three_point_bend: out of memory\n");
    return 1;
  }
  int ok = 1;
  vtk_out vtk = {NULL, vtk_every, 0};
  if (vtk_every > 0) {
    if (all) {
      fprintf(stderr, "three_point_bend: --vtk works with one configuration, not --all\n");
      free(samples);
      return 2;
    }
    char pvd[1024];
    snprintf(pvd, sizeof pvd, "%s.pvd", out);
    tubedem_error err;
    if (tubedem_vtk_series_open(pvd, &vtk.series, &err) != TUBEDEM_OK) {
      fprintf(stderr, "three_point_bend: %s\n", err.message);
      free(samples);
      return 1;
    }
    opt_vtk = &vtk;
  }
  int first = all ? 0 : config, last = all ? TUBEDEM_BEND_TABLE2_COUNT - 1 : config;
  if (all)
    printf("%-12s %10s %12s %10s %12s\n", "config", "peak_N", "travel_mm", "4Mp/L_N", "max_delta_mm");
  for (int c = first; c <= last && ok; c++) {
    size_t n = 0;
    tubedem_bend_result res;
    ok = run_one(c, 1e-3 * rate, 1e-3 * travel, unload >= 0 ? 1e-3 * unload : -1.0, pivot, quiet,
                 samples, &n, &res);
    if (!ok)
      break;
    const char *label = tubedem_bend_table2_label(c);
    char csv[1024], png[1024];
    if (all) {
      snprintf(csv, sizeof csv, "%s_%s.csv", out, label);
      snprintf(png, sizeof png, "%s_%s.png", out, label);
    } else {
      snprintf(csv, sizeof csv, "%s.csv", out);
      snprintf(png, sizeof png, "%s.png", out);
    }
    ok = write_csv(csv, samples, n, label);
    if (!ok)
      break;
    double dmax = 0;
    for (int j = 0; j < res.n_joints; j++)
      if (res.delta[j] > dmax)
        dmax = res.delta[j];
    if (all) {
      /* the plastic collapse moment with a nominal yield stress: copper 250 MPa, PVC 50 MPa */
      tubedem_bend_def def;
      tubedem_bend_def_init(&def, sizeof def);
      tubedem_bend_def_table2(&def, c);
      double D = def.tube.outer_diameter, t = def.tube.wall;
      double sy = def.tube.youngs_modulus > 10e9 ? 250e6 : 50e6;
      double mp = sy * (D * D * D - pow(D - 2 * t, 3)) / 6.0;
      printf("%-12s %10.1f %12.2f %10.1f %12.3f\n", label, res.peak_force, 1e3 * res.peak_travel,
             4.0 * mp / def.span, 1e3 * dmax);
    } else {
      printf("configuration: %s\n", label);
      printf("peak force: %.2f N\n", res.peak_force);
      printf("deflection at peak: %.3f mm (plunger travel)\n", 1e3 * res.peak_travel);
      printf("largest flattening: %.3f mm; max kinetic/work: %.2e; %llu steps of %.3g s\n", 1e3 * dmax,
             res.max_kinetic_ratio, (unsigned long long)res.steps, res.dt);
      printf("wrote %s\n", csv);
    }
    plot(csv, png, label, res.peak_force, res.peak_travel);
  }
  if (vtk.series) {
    printf("wrote %s.pvd with %zu frames\n", out, tubedem_vtk_series_get_count(vtk.series));
    tubedem_vtk_series_close(vtk.series);
  }
  free(samples);
  return ok ? 0 : 1;
}
