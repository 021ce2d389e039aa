/*
 * moment_angle.c - moment-angle curves of the four built-in joint laws.
 *
 * One joint of Table 2's copper tube (L = 200 mm, D/t = 12.9: D = 8.24 mm,
 * t = 0.64 mm, seven segments S = 0.2/7 m, N = 20 springs, the library's
 * default parameters kb = 0.945e6 N/m, p_ov = 0.0029, theta_b = 1.21 deg,
 * b = 112.4, theta_b2 = 2.13 deg, b2 = 0.0176) is bent about its body x
 * axis from theta = 0 to 6 deg and back to 0 (theta = alpha / 2, the
 * paper's Eq. 2 angle), committing the law's state at every step, so the
 * unloading branch shows the plastic memory of the buckling laws: their
 * flattening stays, and the unloaded joint is softer than on loading.
 *
 * Writes PREFIX.csv (default moment_angle.csv, in the current directory)
 * and, when gnuplot is on PATH, PREFIX.png. Prints the peak moment of each
 * law.
 *
 *   moment_angle [--out PREFIX] [--help]
 *
 * Exit status: 0 on success (also when gnuplot is missing: the CSV is still
 * written), 1 if a library call, a file or gnuplot fails, 2 for bad options.
 */
#if !defined(_WIN32)
#define _POSIX_C_SOURCE 200809L
#endif
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if !defined(_WIN32)
#include <unistd.h>
#endif

#include <tubedem/tubedem.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

enum { N_LAWS = 4, STEPS_UP = 240 }; /* 0.025 deg per step */

static const char *const law_names[N_LAWS] = {"linear", "ovalisation", "buckling", "combined"};
static const double THETA_MAX_DEG = 6.0;

typedef struct peak {
  double moment, theta_deg;
  double end_delta_mm;
} peak;

static void usage(FILE *f)
{
  fprintf(f,
          "usage: moment_angle [--out PREFIX] [--help]\n"
          "  Bends one joint of Table 2's copper tube (L = 200 mm, D/t = 12.9) to\n"
          "  theta = %.0f deg and back with each built-in joint law; writes PREFIX.csv\n"
          "  and, if gnuplot is on PATH, PREFIX.png (default PREFIX: moment_angle).\n",
          THETA_MAX_DEG);
}

/* Is an executable called `name` in a directory of PATH? */
static int on_path(const char *name)
{
#if defined(_WIN32)
  (void)name;
  return 0;
#else
  const char *path = getenv("PATH");
  if (!path)
    return 0;
  char dir[4096];
  while (*path) {
    size_t len = strcspn(path, ":");
    if (len > 0 && len < sizeof dir - strlen(name) - 2) {
      memcpy(dir, path, len);
      dir[len] = '\0';
      strcat(dir, "/");
      strcat(dir, name);
      if (access(dir, X_OK) == 0)
        return 1;
    }
    path += len;
    if (*path == ':')
      path++;
  }
  return 0;
#endif
}

/* Plot the CSV through gnuplot. Returns 0 on success. */
static int plot(const char *csv, const char *png)
{
#if defined(_WIN32)
  (void)csv;
  (void)png;
  return 1;
#else
  FILE *gp = popen("gnuplot", "w");
  if (!gp)
    return 1;
  fprintf(gp,
          "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) "
          "{ set terminal pngcairo size 1200,900 } else { set terminal png size 1200,900 }\n"
          "set output '%s'\n"
          "set datafile separator ','\n"
          "names = 'linear ovalisation buckling combined'\n"
          "set multiplot layout 2,2 title 'Table 2 copper, L = 200 mm, D/t = 12.9: load to "
          "%.0f deg, unload'\n"
          "set grid\n"
          "set key left top\n"
          "set xlabel 'theta (deg)'\n"
          "set ylabel 'bending moment (N m)'\n"
          "plot for [k=0:3] '%s' skip 1 using 4:(column(1)==k ? column(6) : NaN) "
          "with lines lw 2 dt k+1 title word(names, k+1)\n"
          "set ylabel 'flattening delta (mm)'\n"
          "plot for [k=2:3] '%s' skip 1 using 4:(column(1)==k ? column(7) : NaN) "
          "with lines lw 2 dt k+1 title word(names, k+1)\n"
          "set ylabel 'ovalisation xi (-)'\n"
          "set format y '%%.1e'\n"
          "plot for [k=1:3:2] '%s' skip 1 using 4:(column(1)==k ? column(8) : NaN) "
          "with lines lw 2 dt k+1 title word(names, k+1)\n"
          "set format y '%%g'\n"
          "set ylabel 'stored energy (J)'\n"
          "plot for [k=0:3] '%s' skip 1 using 4:(column(1)==k ? column(9) : NaN) "
          "with lines lw 2 dt k+1 title word(names, k+1)\n"
          "unset multiplot\n",
          png, THETA_MAX_DEG, csv, csv, csv, csv);
  int status = pclose(gp);
  if (status != 0)
    return 1;
  FILE *check = fopen(png, "rb");
  if (!check)
    return 1;
  fclose(check);
  return 0;
#endif
}

/* Run one law along the load-unload path, appending rows to csv. */
static int run_law(int index, const tubedem_joint_def *def, const tubedem_bending_params *params,
                   FILE *csv, peak *pk)
{
  const tubedem_joint_law_type *type = tubedem_joint_law_type_find(law_names[index]);
  tubedem_joint_law *law = NULL;
  tubedem_error err;
  if (!type) {
    fprintf(stderr, "moment_angle: no built-in law '%s'\n", law_names[index]);
    return 1;
  }
  if (tubedem_joint_law_create(type, params, NULL, &law, &err) != TUBEDEM_OK ||
      tubedem_joint_law_check_def(law, def, &err) != TUBEDEM_OK) {
    fprintf(stderr, "moment_angle: law '%s': %s\n", law_names[index], err.message);
    tubedem_joint_law_destroy(law);
    return 1;
  }
  /* state storage for any of the built-ins (the buckling state is largest) */
  tubedem_buckling_state state;
  if (tubedem_joint_law_get_state_size(law) > sizeof state ||
      tubedem_joint_law_init_states(law, def, 1, &state) != TUBEDEM_OK) {
    fprintf(stderr, "moment_angle: law '%s': cannot initialise its state\n", law_names[index]);
    tubedem_joint_law_destroy(law);
    return 1;
  }
  void *st = tubedem_joint_law_get_state_size(law) ? &state : NULL;
  pk->moment = 0;
  pk->theta_deg = 0;
  for (int step = 0; step <= 2 * STEPS_UP; step++) {
    int loading = step <= STEPS_UP;
    double theta = THETA_MAX_DEG * DEG * (loading ? step : 2 * STEPS_UP - step) / STEPS_UP;
    double alpha = 2 * theta;
    tubedem_joint_input in;
    tubedem_joint_output out;
    memset(&in, 0, sizeof in);
    in.rot_a[0] = 1.0;
    in.rot_b[0] = cos(0.5 * alpha);
    in.rot_b[1] = sin(0.5 * alpha);
    tubedem_status s = tubedem_joint_evaluate(law, def, 1, &in, st, st, &out);
    if (s != TUBEDEM_OK) {
      fprintf(stderr, "moment_angle: law '%s' at theta = %g deg: %s\n", law_names[index],
              theta / DEG, tubedem_status_string(s));
      tubedem_joint_law_destroy(law);
      return 1;
    }
    if (out.bend_moment > pk->moment) {
      pk->moment = out.bend_moment;
      pk->theta_deg = out.theta / DEG;
    }
    pk->end_delta_mm = out.delta * 1e3;
    fprintf(csv, "%d,%s,%s,%.6f,%.6f,%.9g,%.9g,%.9g,%.9g\n", index, law_names[index],
            loading ? "load" : "unload", out.theta / DEG, out.alpha / DEG, out.bend_moment,
            out.delta * 1e3, out.xi, out.energy);
  }
  tubedem_joint_law_destroy(law);
  return 0;
}

int main(int argc, char **argv)
{
  const char *prefix = "moment_angle";
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      usage(stdout);
      return 0;
    } else if (strcmp(argv[i], "--out") == 0) {
      if (i + 1 >= argc || argv[i + 1][0] == '\0') {
        fprintf(stderr, "moment_angle: --out needs a file name prefix\n");
        usage(stderr);
        return 2;
      }
      prefix = argv[++i];
    } else {
      fprintf(stderr, "moment_angle: unknown option '%s'\n", argv[i]);
      usage(stderr);
      return 2;
    }
  }

  size_t plen = strlen(prefix);
  char *csv_name = malloc(plen + 5), *png_name = malloc(plen + 5);
  if (!csv_name || !png_name) {
    fprintf(stderr, "moment_angle: out of memory\n");
    free(csv_name);
    free(png_name);
    return 1;
  }
  snprintf(csv_name, plen + 5, "%s.csv", prefix);
  snprintf(png_name, plen + 5, "%s.png", prefix);

  tubedem_bending_params params; /* the defaults are Table 2's Cu L=200 D/t=12.9 set */
  tubedem_joint_def def;
  if (tubedem_bending_params_init(&params, sizeof params) != TUBEDEM_OK ||
      tubedem_joint_def_init(&def, sizeof def) != TUBEDEM_OK) {
    fprintf(stderr, "moment_angle: initialising the defaults failed\n");
    free(csv_name);
    free(png_name);
    return 1;
  }
  def.outer_radius = 0.5 * 8.24e-3;
  def.wall = 0.64e-3;
  def.segment_length = 0.2 / 7.0;
  def.n_springs = 20;

  FILE *csv = fopen(csv_name, "w");
  if (!csv) {
    fprintf(stderr, "moment_angle: cannot write %s\n", csv_name);
    free(csv_name);
    free(png_name);
    return 1;
  }
  fprintf(csv, "law_index,law,phase,theta_deg,alpha_deg,bend_moment_Nm,delta_mm,xi,energy_J\n");
  peak peaks[N_LAWS];
  int rc = 0;
  for (int k = 0; k < N_LAWS && rc == 0; k++)
    rc = run_law(k, &def, &params, csv, &peaks[k]);
  if (fclose(csv) != 0 && rc == 0) {
    fprintf(stderr, "moment_angle: writing %s failed\n", csv_name);
    rc = 1;
  }
  if (rc != 0) {
    free(csv_name);
    free(png_name);
    return rc;
  }

  printf("Table 2 copper tube, L = 200 mm, D/t = 12.9 (D = 8.24 mm, t = 0.64 mm, N = 20);\n"
         "kb = %g N/m, p_ov = %g, theta_b = %.2f deg, b = %g, theta_b2 = %.2f deg, b2 = %g\n"
         "path: theta 0 -> %.0f -> 0 deg\n\n",
         params.kb, params.p_ov, params.theta_b / DEG, params.b, params.theta_b2 / DEG, params.b2,
         THETA_MAX_DEG);
  printf("%-12s %16s %14s %20s\n", "law", "peak_moment_Nm", "at_theta_deg", "delta_after_mm");
  for (int k = 0; k < N_LAWS; k++)
    printf("%-12s %16.4f %14.3f %20.4f\n", law_names[k], peaks[k].moment, peaks[k].theta_deg,
           peaks[k].end_delta_mm);
  printf("(with Table 2's p_ov, xi stays below 1e-10: ovalisation barely changes the curves;\n"
         " the buckling laws keep their flattening after unloading, and so their softness)\n");
  printf("\nwrote %s\n", csv_name);

  if (!on_path("gnuplot")) {
    fprintf(stderr, "moment_angle: gnuplot not found on PATH: no plot, the CSV has the data\n");
  } else if (strchr(prefix, '\'') != NULL) {
    fprintf(stderr, "moment_angle: the prefix contains a quote, which gnuplot cannot take: "
                    "no plot\n");
  } else if (plot(csv_name, png_name) != 0) {
    fprintf(stderr, "moment_angle: gnuplot failed to write %s\n", png_name);
    rc = 1;
  } else {
    printf("wrote %s\n", png_name);
  }
  free(csv_name);
  free(png_name);
  return rc;
}
