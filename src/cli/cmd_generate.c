/*
 * tubedem generate: synthetic measurement files for the hidden-effect tests
 * and the benchmark. The "truth" is the simulator with one extension (the
 * hidden effect) or none, predicted on a testing machine's samples (a fixed
 * displacement step from a fixed sampling rate, crosshead displacement) as
 * the fit predicts them, with Gaussian transducer noise and a 0.01 N
 * resolution. Seeded: the same command writes the same file.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fit.h"

static const char *const gen_help =
    "usage: tubedem generate --cause ID -o FILE [OPTIONS]\n"
    "\n"
    "Write a synthetic measurement file: PVC tubes 16 x 1.49 mm (Table 1), one\n"
    "set of bending parameters for both spans, tests at spans 200 and 300 mm\n"
    "and rates 1 and 10 mm/s, loading and unloading, plus one hidden effect and\n"
    "force noise. For tests and benchmarks of 'fit' and 'diagnose'.\n"
    "\n"
    "  --cause ID       none, or one of rig_compliance, seating, plastic_hinge,\n"
    "                   viscoelastic, pre_peak_yield, support_friction,\n"
    "                   plastic_denting (with a default strength each)\n"
    "  --strength X     the hidden effect's first parameter, in the model-file\n"
    "                   unit of its key (see docs/diagnose.md). Default: per cause\n"
    "  --seed N         noise seed. Default 1\n"
    "  --noise N        force noise standard deviation, N. Default 0.5\n"
    "  --travel MM      largest displacement. Default 8\n"
    "  --step MM        displacement between samples. Default 0.05\n"
    "  --per-span K     tests per span (rates alternate 1, 10 mm/s). Default 2\n"
    "  --no-unload      loading only\n"
    "  --no-noise-key   do not write noise_N in the header (default: written)\n"
    "  -o FILE          output (required)\n"
    "  -h, --help       this help\n";

/* The truth of the synthetic specimens: a PVC set close to Table 2's
 * PVC200-10.7 and PVC300-10.7 (whose kb agree), one set for both spans. */
static void truth_model(tubedem_model *m)
{
  const double deg = 3.14159265358979323846 / 180.0;
  tubedem_model_init(m, sizeof *m);
  m->bending.kb = 2.45e5;
  m->bending.p_ov = 0.003;
  m->bending.theta_b = 0.60 * deg;
  m->bending.b = 115.0;
  m->bending.theta_b2 = 1.02 * deg;
  m->bending.b2 = 0.030;
}

/* Default strengths, SI: each clearly above the noise of 0.5 N on a peak of
 * 70-110 N, none extreme for a real machine. */
static void hidden_effect(tubedem_model *m, int ext, int have_strength, double strength)
{
  if (ext < 0)
    return;
  m->extensions |= 1u << ext;
  switch (ext) {
  case TUBEDEM_EXT_RIG_COMPLIANCE: m->ext[ext][0] = 4e-6; break; /* 4 mm/kN */
  case TUBEDEM_EXT_SEATING:
    m->ext[ext][0] = 0.4e-3; /* 0.4 mm of toe, taken up by 3 N */
    m->ext[ext][1] = 3.0;
    break;
  case TUBEDEM_EXT_PLASTIC_HINGE: m->ext[ext][0] = 0.35; break;
  case TUBEDEM_EXT_VISCOELASTIC: m->ext[ext][0] = 0.06; break; /* x1.15 per decade of rate */
  case TUBEDEM_EXT_PRE_PEAK_YIELD:
    m->ext[ext][0] = 3.5;
    break; /* N m; F span / 4 at the peak ~5.3 N m */
  case TUBEDEM_EXT_SUPPORT_FRICTION: m->ext[ext][0] = 1.0; break;
  case TUBEDEM_EXT_PLASTIC_DENTING:
    m->ext[ext][0] = 40.0; /* N */
    m->ext[ext][1] = 0.3;
    break;
  default: break;
  }
  if (have_strength) {
    tubedem_extension_param_info pi;
    tubedem_extension_param(ext, 0, &pi);
    m->ext[ext][0] = strength * pi.to_si;
  }
}

static uint64_t rng_state;

int cmd_generate(int argc, char **argv)
{
  const char *out_path = NULL, *cause = NULL;
  double seed = 1, noise = 0.5, travel = 8, step = 0.05, per_span = 2, strength = 0;
  int have_strength = 0, unload = 1, noise_key = 1;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(gen_help, stdout);
      return 0;
    } else if (!strcmp(a, "--no-unload"))
      unload = 0;
    else if (!strcmp(a, "--no-noise-key"))
      noise_key = 0;
    else if (!strcmp(a, "--quiet"))
      cli_quiet = 1;
    else if (!strcmp(a, "-o") && more)
      out_path = argv[++i];
    else if (!strcmp(a, "--cause") && more)
      cause = argv[++i];
    else if (more &&
             (!strcmp(a, "--seed") || !strcmp(a, "--noise") || !strcmp(a, "--travel") ||
              !strcmp(a, "--step") || !strcmp(a, "--per-span") || !strcmp(a, "--strength"))) {
      double v;
      if (!cli_number("generate", a, argv[++i], &v))
        return EXIT_USAGE;
      if (!strcmp(a, "--seed"))
        seed = v;
      else if (!strcmp(a, "--noise"))
        noise = v;
      else if (!strcmp(a, "--travel"))
        travel = v;
      else if (!strcmp(a, "--step"))
        step = v;
      else if (!strcmp(a, "--per-span"))
        per_span = v;
      else {
        strength = v;
        have_strength = 1;
      }
    } else
      return cli_usage_error("generate", "unknown option or missing value: '%s'", a);
  }
  if (!out_path || !cause)
    return cli_usage_error("generate", "--cause and -o are required");
  int ext = -1;
  if (strcmp(cause, "none") != 0 && (ext = tubedem_extension_find(cause)) < 0)
    return cli_usage_error("generate", "--cause '%s': expected none or an extension id", cause);
  if (!(noise >= 0) || !(travel > 0.5) || !(step > 0) || step > travel / 10 || per_span < 1 ||
      per_span > 10 || per_span != floor(per_span) || seed < 0 || seed != floor(seed))
    return cli_usage_error("generate", "expected --noise >= 0, --travel > 0.5, 0 < --step <= "
                                       "travel/10, --per-span 1..10, a whole --seed >= 0");
  /* bounds that keep the file and the run finite: the tubes span 200 and
   * 300 mm, a seed is exact as a double up to 2^53 */
  if (travel > 200)
    return cli_usage_error("generate", "--travel %g: expected at most 200 mm (the shorter span)",
                           travel);
  if (travel / step > 1e6)
    return cli_usage_error("generate", "--step %g: %g samples to --travel %g: expected at most 1e6",
                           step, travel / step, travel);
  if (seed > 9007199254740992.0)
    return cli_usage_error("generate", "--seed %.17g: expected a whole number up to 2^53", seed);
  tubedem_model truth;
  truth_model(&truth);
  hidden_effect(&truth, ext, have_strength, strength);
  tubedem_error err;
  if (tubedem_model_check(&truth, &err) != TUBEDEM_OK)
    return cli_usage_error("generate", "%s", err.message);
  rng_state = 0x67656e6572617465ull ^ (uint64_t)seed;

  tubedem_measurement *m = NULL;
  tubedem_measurement_create(&m);
  tubedem_measurement_set_material(m, "PVC (synthetic)");
  m->outer_diameter = 16e-3;
  m->wall = 1.49e-3;
  m->youngs_modulus = 3.38e9;
  m->poisson = 0.38;
  m->mass_per_length = 0.094;
  m->support_radius = 10e-3;
  m->plunger_radius = 10e-3;
  m->friction_support = 0.4;
  if (noise_key && noise > 0)
    m->noise = noise;
  char seedtext[32];
  snprintf(seedtext, sizeof seedtext, "%.0f", seed);
  tubedem_measurement_set_extra(m, "generator", "tubedem generate", NULL);
  tubedem_measurement_set_extra(m, "generator_seed", seedtext, NULL);
  int rc = 1;
  /* The tests as a machine would run them (even displacement steps from a
   * fixed sampling rate, down to the largest displacement and back), then
   * their forces as the fit itself predicts them (fit_predict_test: the
   * accelerated mode of tubedem_bend_def_from_measurement(), the rig
   * applied after the run), so that a fit of the truth's own form can
   * reach the noise; then noise and the machine's resolution. */
  tubedem_measurement *tm = NULL;
  tubedem_measurement_create(&tm);
  tm->outer_diameter = m->outer_diameter;
  tm->wall = m->wall;
  tm->youngs_modulus = m->youngs_modulus;
  tm->poisson = m->poisson;
  tm->mass_per_length = m->mass_per_length;
  tm->support_radius = m->support_radius;
  tm->plunger_radius = m->plunger_radius;
  tm->friction_support = m->friction_support;
  const double spans[2] = {0.2, 0.3}, h = step * 1e-3;
  const size_t n_down = (size_t)floor(travel / step + 1e-9) + 1;
  const size_t nmax = unload ? 2 * n_down - 1 : n_down;
  double *mt = cli_malloc(nmax * sizeof *mt), *md = cli_malloc(nmax * sizeof *md);
  double *mf = cli_malloc(nmax * sizeof *mf);
  fit_data fd;
  memset(&fd, 0, sizeof fd);
  if (!tm || !mt || !md || !mf) {
    fprintf(stderr, "tubedem generate: out of memory\n");
    goto done;
  }
  for (size_t j = 0; j < nmax; j++) {
    size_t q = j < n_down ? j : 2 * (n_down - 1) - j;
    md[j] = round((double)q * h * 1e9) / 1e9;
    mt[j] = round((double)j * h / 1e-3 * 1e4) / 1e4; /* placeholder: the rate's own below */
    mf[j] = 0;
  }
  for (int si = 0; si < 2; si++)
    for (int k = 0; k < (int)per_span; k++) {
      double rate = (k % 2) ? 10e-3 : 1e-3;
      for (size_t j = 0; j < nmax; j++)
        mt[j] = round((double)j * h / rate * 1e4) / 1e4;
      char name[32];
      snprintf(name, sizeof name, "s%.0f_%d", spans[si] * 1e3, k + 1);
      if (tubedem_measurement_add_test(tm, name, spans[si], rate, nmax, mt, md, mf, &err) !=
          TUBEDEM_OK) {
        fprintf(stderr, "tubedem generate: %s\n", err.message);
        goto done;
      }
    }
  if (fit_data_init(&fd, tm, &err)) {
    fprintf(stderr, "tubedem generate: %s\n", err.message);
    goto done;
  }
  for (size_t i = 0; i < tm->n_tests; i++) {
    const tubedem_measurement_test *t = &tm->tests[i];
    cli_progress("tubedem generate: test %s, span %.0f mm, %g mm/s\n", t->name, t->span * 1e3,
                 t->rate * 1e3);
    if (fit_predict_test(&fd, i, &truth, mf, &err)) {
      fprintf(stderr, "tubedem generate: test %s: %s\n", t->name, err.message);
      goto done;
    }
    for (size_t j = 0; j < t->n; j++)
      /* transducer noise, then the machine's resolution */
      mf[j] = round((mf[j] + noise * cli_rng_gauss(&rng_state)) * 100.0) / 100.0;
    if (tubedem_measurement_add_test(m, t->name, t->span, t->rate, t->n, t->time, t->displacement,
                                     mf, &err) != TUBEDEM_OK) {
      fprintf(stderr, "tubedem generate: %s\n", err.message);
      goto done;
    }
  }
  if (tubedem_measurement_write(m, out_path, &err) != TUBEDEM_OK) {
    fprintf(stderr, "tubedem generate: %s\n", err.message);
    goto done;
  }
  rc = 0;
done:
  fit_data_free(&fd);
  free(mt);
  free(md);
  free(mf);
  tubedem_measurement_destroy(tm);
  tubedem_measurement_destroy(m);
  return rc;
}
