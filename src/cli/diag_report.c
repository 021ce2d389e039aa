/*
 * The diagnosis's report: the summary on stdout, the JSON document and the
 * gnuplot plots of the curves and residuals.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "diag.h"

static const double RAD2DEG = 180.0 / 3.14159265358979323846;

/* ------------------------------------------------------------------------ */
/* Shared figures                                                           */
/* ------------------------------------------------------------------------ */

static double overall_r2(const fit_data *fd, double rss)
{
  double st = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    const tubedem_measurement_test *t = fd->tests[i].t;
    double mean = 0;
    for (size_t k = 0; k < t->n; k++)
      mean += t->force[k];
    mean /= (double)t->n;
    for (size_t k = 0; k < t->n; k++)
      st += (t->force[k] - mean) * (t->force[k] - mean);
  }
  return 1.0 - rss / st;
}

/* Samples of test i the model is judged on "up to its fracture": those
 * before the data's drop when fracture is named, else all. */
static size_t judged(const diag *d, const diag_outcome *o, size_t i)
{
  if ((o->named & (1u << TUBEDEM_EXT_FRACTURE)) && d->feat[i].drop)
    return d->feat[i].i_drop;
  return d->fd->tests[i].t->n;
}

/* A test outside the model's domain: even the final model cannot follow it
 * (R^2 below 0.5 over the samples it is judged on). */
static int outside(const diag *d, const diag_outcome *o, size_t i, double *r2)
{
  double rmse;
  fit_test_stats(d->fd, o->final.resid, i, judged(d, o, i), r2, &rmse);
  return !(*r2 >= 0.5);
}

static fit_factor factor_of(const diag_fit *f, size_t i)
{
  return f->factors ? f->factors[i] : (fit_factor){1.0, 1.0};
}

typedef struct spread {
  double median, mean, sd, cv;
} spread;

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static spread spread_of(const double *v, size_t n)
{
  spread s = {NAN, NAN, NAN, NAN};
  if (!n)
    return s;
  double *w = cli_malloc(n * sizeof *w), sum = 0, sum2 = 0;
  memcpy(w, v, n * sizeof *w);
  qsort(w, n, sizeof *w, cmp_double);
  s.median = n % 2 ? w[n / 2] : 0.5 * (w[n / 2 - 1] + w[n / 2]);
  for (size_t i = 0; i < n; i++) {
    sum += v[i];
    sum2 += v[i] * v[i];
  }
  s.mean = sum / (double)n;
  s.sd = n > 1 ? sqrt(fmax(0.0, (sum2 - (double)n * s.mean * s.mean) / ((double)n - 1.0))) : 0;
  s.cv = s.mean != 0 ? s.sd / fabs(s.mean) : NAN;
  free(w);
  return s;
}

/* The named causes' parameters that sit on a bound of their fitting range:
 * a fit that wanted to go further may be using the extension for an effect
 * it does not describe. */
typedef struct bound_hit {
  int e, k, upper;
  tubedem_extension_param_info pi;
} bound_hit;

static int bounds_hit(const tubedem_model *m, unsigned named, bound_hit *hit)
{
  int n = 0;
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(named & (1u << e)) || e == TUBEDEM_EXT_SPECIMEN_VARIABILITY)
      continue;
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      if (tubedem_extension_param(e, k, &pi) != TUBEDEM_OK)
        continue;
      int upper;
      if (diag_on_bound(m->ext[e][k], &pi, &upper))
        hit[n++] = (bound_hit){e, k, upper, pi};
    }
  }
  return n;
}

/* ------------------------------------------------------------------------ */
/* Summary                                                                  */
/* ------------------------------------------------------------------------ */

static void print_params(FILE *f, const tubedem_model *m)
{
  fprintf(f,
          "    kb = %.5g N/m, p_ov = %.4g 1/m^2, theta_b = %.4g deg, b = %.4g, theta_b2 = %.4g "
          "deg, b2 = %.4g rad\n",
          m->bending.kb, m->bending.p_ov, m->bending.theta_b * RAD2DEG, m->bending.b,
          m->bending.theta_b2 * RAD2DEG, m->bending.b2);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(m->extensions & (1u << e)))
      continue;
    fprintf(f, "    %s:", tubedem_extension_name(e));
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      fprintf(f, " %s = %.4g", pi.key, m->ext[e][k] / pi.to_si);
    }
    fprintf(f, "\n");
  }
}

static const char *verdict(const phase_stat *s)
{
  if (!s->systematic)
    return "noise";
  return s->bias > 0   ? "systematic: model too low"
         : s->bias < 0 ? "systematic: model too high"
                       : "systematic";
}

void diag_print(FILE *f, const diag *d, const diag_outcome *o, const char *file,
                const char *model_path)
{
  const fit_data *fd = d->fd;
  const tubedem_measurement *m = fd->m;
  const size_t N = fd->n_total;
  const double sigma = fd->noise_sd;
  const diag_fit *b = &o->baseline, *x = &o->final;
  fprintf(f, "tubedem diagnose %s\n", file);
  fprintf(f,
          "  %zu tests, %zu samples; noise %.3g N (%s), correlation %.2f between neighbours, "
          "%.0f independent samples; resolution %.3g N\n",
          m->n_tests, N, sigma,
          fd->noise.from_header ? "noise_N of the header" : "estimated about a local smoother",
          fd->noise.rho, fit_noise_neff(&fd->noise, N), fd->noise.quantum);
  fprintf(f, "\nthe data:\n  %-10s %8s %8s %10s %8s %9s %9s %8s  %s\n", "test", "span_mm", "mm/s",
          "slope_N/mm", "toe_mm", "preload_N", "peak_N", "at_mm", "drop");
  for (size_t i = 0; i < m->n_tests; i++) {
    const diag_features *ft = &d->feat[i];
    fprintf(f, "  %-10s %8.4g %8.3g %10.4g %8.3f %9.3g %9.4g %8.3f  ", m->tests[i].name,
            m->tests[i].span * 1e3, m->tests[i].rate * 1e3, ft->slope * 1e-3, ft->toe * 1e3,
            fd->tests[i].preload, ft->peak, ft->d_peak * 1e3);
    if (ft->drop)
      fprintf(f, "%.4g -> %.4g N at %.3f mm\n", ft->drop_from, ft->drop_to, ft->d_drop * 1e3);
    else
      fprintf(f, "-\n");
  }
  fprintf(f, "\nbaseline (the paper's six parameters), %ld simulations of the set in all:\n",
          fd->evals);
  print_params(f, &b->model);
  fprintf(f, "  R^2 %.5f, RMSE %.4g N (%.2f x noise), held-out RMSE %.4g N [%s]\n",
          overall_r2(fd, b->rss), sqrt(b->rss / (double)N), sqrt(b->rss / (double)N) / sigma,
          b->heldout_rmse, d->scheme);
  fprintf(f, "\nwhere the baseline is off (residual = measured - model; systematic: z > 3 and "
             "RMS > 1.2 x noise):\n");
  fprintf(f, "  %-10s %-14s %6s %10s %10s %8s %10s  %s\n", "test", "phase", "n", "bias_N", "rms_N",
          "z_bias", "z_chi2", "verdict");
  for (size_t i = 0; i < m->n_tests; i++)
    for (int p = 0; p < PH_COUNT; p++) {
      const phase_stat *s = &o->pb[i][p];
      if (s->n)
        fprintf(f, "  %-10s %-14s %6zu %10.3g %10.3g %8.1f %10.1f  %s\n", m->tests[i].name,
                diag_phase_names[p], s->n, s->bias, s->rms, s->z_bias, s->z_chi, verdict(s));
    }
  fprintf(f, "\ncandidates (named: BIC lower by more than 10 and held-out prediction better "
             "than the model before it, z > 2):\n");
  fprintf(f, "  %-21s %5s %10s %10s %11s %7s  %s\n", "id", "round", "RMSE_N", "dBIC", "heldout_N",
          "z", "");
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    const diag_candidate *c = &o->cand[e];
    if (c->skipped) {
      fprintf(f, "  %-21s %5s %10s %10s %11s %7s  skipped: %s\n", tubedem_extension_name(e), "-",
              "-", "-", "-", "-", c->skipped);
      continue;
    }
    if (!c->round) {
      fprintf(f, "  %-21s %5s %10s %10s %11s %7s  not needed: the residuals were noise\n",
              tubedem_extension_name(e), "-", "-", "-", "-", "-");
      continue;
    }
    fprintf(f, "  %-21s %5d %10.4g %10.1f %11.4g %7.2g  %s\n", tubedem_extension_name(e), c->round,
            c->rmse, c->dbic, c->heldout_rmse, c->z,
            c->named                      ? "NAMED"
            : c->stand_in                 ? "on a bound of its range: a stand-in"
            : c->dbic < -10 && !c->passed ? "held-out: no better"
                                          : "");
  }
  fprintf(f, "\ncauses:");
  if (!o->n_named && !o->unexplained)
    fprintf(f, " none\n  none: the residuals are consistent with the noise.\n");
  else {
    fprintf(f, "%s\n", o->n_named ? "" : " none named");
    for (int q = 0; q < o->n_named; q++) {
      int e = o->order[q];
      fprintf(f, "  %s: %s (round %d, BIC %.1f).\n", tubedem_extension_name(e),
              tubedem_extension_summary(e), q + 1, o->cand[e].dbic);
    }
  }
  if (o->unexplained) {
    fprintf(f, "  unexplained: a systematic misfit remains that no candidate explains:\n");
    for (size_t i = 0; i < m->n_tests; i++)
      for (int p = 0; p < PH_COUNT; p++) {
        const phase_stat *s = &o->pf[i][p];
        if (s->n && s->systematic)
          fprintf(f, "    %s %s: bias %.3g N, RMS %.3g N (%.1f x noise)\n", m->tests[i].name,
                  diag_phase_names[p], s->bias, s->rms, s->rms / sigma);
      }
  }
  bound_hit hit[TUBEDEM_EXT_COUNT * TUBEDEM_EXT_MAX_PARAMS];
  int n_hit = bounds_hit(&x->model, o->named, hit);
  for (int h = 0; h < n_hit; h++)
    fprintf(f,
            "  note: %s.%s = %.4g is on the %s bound of its range (%.4g ... %.4g): the fit "
            "wanted to go further, so the extension may stand in for an effect it does not "
            "describe\n",
            tubedem_extension_name(hit[h].e), hit[h].pi.key,
            x->model.ext[hit[h].e][hit[h].k] / hit[h].pi.to_si, hit[h].upper ? "upper" : "lower",
            hit[h].pi.lo / hit[h].pi.to_si, hit[h].pi.hi / hit[h].pi.to_si);
  fprintf(f, "\nextended model:\n");
  print_params(f, &x->model);
  fprintf(f,
          "  R^2 %.5f -> %.5f, RMSE %.4g -> %.4g N, held-out RMSE %.4g -> %.4g N, BIC change "
          "%.1f\n",
          overall_r2(fd, b->rss), overall_r2(fd, x->rss), sqrt(b->rss / (double)N),
          sqrt(x->rss / (double)N), b->heldout_rmse, x->heldout_rmse, x->bic - b->bic);
  fprintf(f, "  %-10s %9s %9s %9s %9s %12s %9s  %s\n", "test", "R^2_base", "RMSE_base", "R^2",
          "RMSE", "kb_N_m", "theta_deg", "");
  for (size_t i = 0; i < m->n_tests; i++) {
    double a2, ar, b2, br, r2j;
    fit_test_stats(fd, b->resid, i, 0, &a2, &ar);
    fit_test_stats(fd, x->resid, i, judged(d, o, i), &b2, &br);
    fit_factor fc = factor_of(x, i);
    int out_ = outside(d, o, i, &r2j);
    char note[160] = "";
    if ((o->named & (1u << TUBEDEM_EXT_FRACTURE)) && d->feat[i].drop)
      snprintf(note, sizeof note, "broke at %.3f mm (figures up to it)", d->feat[i].d_drop * 1e3);
    if (out_)
      snprintf(note + strlen(note), sizeof note - strlen(note), "%soutside the model's domain",
               note[0] ? "; " : "");
    fprintf(f, "  %-10s %9.4f %9.4g %9.4f %9.4g %12.5g %9.4g  %s\n", m->tests[i].name, a2, ar, b2,
            br, x->model.bending.kb * fc.k, x->model.bending.theta_b * fc.t * RAD2DEG, note);
  }
  if (x->variability) {
    double *kb = cli_malloc(m->n_tests * sizeof *kb), *tb = cli_malloc(m->n_tests * sizeof *tb);
    for (size_t i = 0; i < m->n_tests; i++) {
      kb[i] = x->model.bending.kb * x->factors[i].k;
      tb[i] = x->model.bending.theta_b * x->factors[i].t * RAD2DEG;
    }
    spread sk = spread_of(kb, m->n_tests), st = spread_of(tb, m->n_tests);
    fprintf(f,
            "  population of %zu specimens: kb median %.4g N/m, mean %.4g, sd %.3g (cv %.2f); "
            "theta_b median %.4g deg, mean %.4g, sd %.3g (cv %.2f)\n",
            m->n_tests, sk.median, sk.mean, sk.sd, sk.cv, st.median, st.mean, st.sd, st.cv);
    free(kb);
    free(tb);
  }
  if (model_path)
    fprintf(f, "  model written to %s\n", model_path);
}

/* ------------------------------------------------------------------------ */
/* JSON                                                                     */
/* ------------------------------------------------------------------------ */

static void json_model(tubedem_file *f, const tubedem_model *m, const char *indent)
{
  tubedem_file_printf(f, "{\n%s  \"kb_N_m\": ", indent);
  json_number(f, m->bending.kb);
  tubedem_file_printf(f, ",\n%s  \"p_ov_per_m2\": ", indent);
  json_number(f, m->bending.p_ov);
  tubedem_file_printf(f, ",\n%s  \"theta_b_deg\": ", indent);
  json_number(f, m->bending.theta_b * RAD2DEG);
  tubedem_file_printf(f, ",\n%s  \"b\": ", indent);
  json_number(f, m->bending.b);
  tubedem_file_printf(f, ",\n%s  \"theta_b2_deg\": ", indent);
  json_number(f, m->bending.theta_b2 * RAD2DEG);
  tubedem_file_printf(f, ",\n%s  \"b2_rad\": ", indent);
  json_number(f, m->bending.b2);
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    if (!(m->extensions & (1u << e)))
      continue;
    for (int k = 0; k < tubedem_extension_param_count(e); k++) {
      tubedem_extension_param_info pi;
      tubedem_extension_param(e, k, &pi);
      tubedem_file_printf(f, ",\n%s  \"%s.%s\": ", indent, tubedem_extension_name(e), pi.key);
      json_number(f, m->ext[e][k] / pi.to_si);
    }
  }
  tubedem_file_printf(f, "\n%s}", indent);
}

static void json_fit(tubedem_file *f, const diag *d, const diag_fit *x)
{
  const size_t N = d->fd->n_total;
  tubedem_file_printf(f, "{\"r2\": ");
  json_number(f, overall_r2(d->fd, x->rss));
  tubedem_file_printf(f, ", \"rmse\": ");
  json_number(f, sqrt(x->rss / (double)N));
  tubedem_file_printf(f, ", \"heldout_rmse\": ");
  json_number(f, x->heldout_rmse);
  tubedem_file_printf(f, ", \"bic\": ");
  json_number(f, x->bic);
  tubedem_file_printf(f, ", \"parameters\": ");
  json_model(f, &x->model, "    ");
  tubedem_file_printf(f, "}");
}

static void json_spread(tubedem_file *f, const char *key, spread s)
{
  tubedem_file_printf(f, "\"%s\": {\"median\": ", key);
  json_number(f, s.median);
  tubedem_file_printf(f, ", \"mean\": ");
  json_number(f, s.mean);
  tubedem_file_printf(f, ", \"sd\": ");
  json_number(f, s.sd);
  tubedem_file_printf(f, ", \"cv\": ");
  json_number(f, s.cv);
  tubedem_file_printf(f, "}");
}

int diag_json(const char *path, const diag *d, const diag_outcome *o, const char *file)
{
  const fit_data *fd = d->fd;
  const tubedem_measurement *m = fd->m;
  const diag_fit *x = &o->final;
  tubedem_file *f = cli_file_open("diagnose", path);
  if (!f)
    return -1;
  tubedem_file_printf(f, "{\n  \"file\": ");
  json_string(f, file);
  tubedem_file_printf(f, ",\n  \"noise_N\": ");
  json_number(f, fd->noise_sd);
  tubedem_file_printf(f, ",\n  \"noise_source\": \"%s\",\n  \"noise\": {\"sigma_N\": ",
                      fd->noise.from_header ? "header" : "estimated");
  json_number(f, fd->noise_sd);
  tubedem_file_printf(f, ", \"correlation\": ");
  json_number(f, fd->noise.rho);
  tubedem_file_printf(f, ", \"independent_samples\": ");
  json_number(f, fit_noise_neff(&fd->noise, fd->n_total));
  tubedem_file_printf(f, ", \"resolution_N\": ");
  json_number(f, fd->noise.quantum);
  tubedem_file_printf(f, ", \"smoother_window\": %d},\n  \"heldout_scheme\": ", fd->noise.window);
  json_string(f, d->scheme);
  tubedem_file_printf(f, ",\n  \"causes\": [");
  if (!o->n_named && !o->unexplained)
    tubedem_file_printf(f, "\"none\"");
  for (int q = 0; q < o->n_named; q++)
    tubedem_file_printf(f, "%s\"%s\"", q ? ", " : "", tubedem_extension_name(o->order[q]));
  tubedem_file_printf(f, "],\n  \"unexplained\": %s,\n  \"unexplained_where\": [",
                      o->unexplained ? "true" : "false");
  int w = 0;
  for (size_t i = 0; i < m->n_tests; i++)
    for (int p = 0; p < PH_COUNT; p++) {
      const phase_stat *s = &o->pf[i][p];
      if (!s->n || !s->systematic)
        continue;
      tubedem_file_printf(f, "%s\n    {\"test\": ", w++ ? "," : "");
      json_string(f, m->tests[i].name);
      tubedem_file_printf(f, ", \"phase\": \"%s\", \"n\": %zu, \"bias_N\": ", diag_phase_names[p],
                          s->n);
      json_number(f, s->bias);
      tubedem_file_printf(f, ", \"rms_N\": ");
      json_number(f, s->rms);
      tubedem_file_printf(f, ", \"rms_over_noise\": ");
      json_number(f, s->rms / fd->noise_sd);
      tubedem_file_printf(f, "}");
    }
  tubedem_file_printf(f, "%s],\n  \"explanations\": {", w ? "\n  " : "");
  if (!o->n_named && !o->unexplained)
    tubedem_file_printf(f, "\n    \"none\": \"the residuals are consistent with the noise\"");
  for (int q = 0; q < o->n_named; q++) {
    int e = o->order[q];
    tubedem_file_printf(f, "%s\n    \"%s\": ", q ? "," : "", tubedem_extension_name(e));
    json_string(f, tubedem_extension_summary(e));
  }
  tubedem_file_printf(f, "\n  },\n  \"at_bound\": [");
  bound_hit hit[TUBEDEM_EXT_COUNT * TUBEDEM_EXT_MAX_PARAMS];
  int n_hit = bounds_hit(&x->model, o->named, hit);
  for (int h = 0; h < n_hit; h++)
    tubedem_file_printf(f, "%s\"%s.%s\"", h ? ", " : "", tubedem_extension_name(hit[h].e),
                        hit[h].pi.key);
  tubedem_file_printf(f, "],\n  \"baseline\": ");
  json_fit(f, d, &o->baseline);
  tubedem_file_printf(f, ",\n  \"extended\": ");
  json_fit(f, d, x);
  tubedem_file_printf(f, ",\n  \"delta_bic\": ");
  json_number(f, x->bic - o->baseline.bic);
  tubedem_file_printf(f, ",\n  \"candidates\": [");
  for (int e = 0; e < TUBEDEM_EXT_COUNT; e++) {
    const diag_candidate *c = &o->cand[e];
    tubedem_file_printf(f, "%s\n    {\"id\": \"%s\", \"tried\": %s", e ? "," : "",
                        tubedem_extension_name(e), c->skipped || !c->round ? "false" : "true");
    if (c->skipped) {
      tubedem_file_printf(f, ", \"skipped\": ");
      json_string(f, c->skipped);
    } else if (c->round) {
      tubedem_file_printf(f, ", \"round\": %d, \"rmse\": ", c->round);
      json_number(f, c->rmse);
      tubedem_file_printf(f, ", \"delta_bic\": ");
      json_number(f, c->dbic);
      tubedem_file_printf(f, ", \"heldout_rmse\": ");
      json_number(f, c->heldout_rmse);
      tubedem_file_printf(f, ", \"heldout_z\": ");
      json_number(f, c->z);
      tubedem_file_printf(f, ", \"named\": %s, \"stand_in\": %s", c->named ? "true" : "false",
                          c->stand_in ? "true" : "false");
      if (c->dbic < -10) {
        tubedem_file_printf(f, ", \"parameters\": ");
        json_model(f, &c->model, "      ");
      }
    }
    tubedem_file_printf(f, "}");
  }
  tubedem_file_printf(f, "\n  ],\n  \"tests\": [");
  for (size_t i = 0; i < m->n_tests; i++) {
    const diag_features *ft = &d->feat[i];
    double a2, ar, b2, br, r2j;
    fit_test_stats(fd, o->baseline.resid, i, 0, &a2, &ar);
    fit_test_stats(fd, x->resid, i, 0, &b2, &br);
    int out_ = outside(d, o, i, &r2j);
    fit_factor fc = factor_of(x, i);
    tubedem_file_printf(f, "%s\n    {\"name\": ", i ? "," : "");
    json_string(f, m->tests[i].name);
    tubedem_file_printf(f, ", \"span_mm\": %.6g, \"rate_mm_s\": %.6g, \"preload_N\": ",
                        m->tests[i].span * 1e3, m->tests[i].rate * 1e3);
    json_number(f, fd->tests[i].preload);
    tubedem_file_printf(f, ", \"slope_N_per_mm\": ");
    json_number(f, ft->slope * 1e-3);
    tubedem_file_printf(f, ", \"toe_mm\": ");
    json_number(f, ft->toe * 1e3);
    tubedem_file_printf(f, ", \"peak_N\": ");
    json_number(f, ft->peak);
    tubedem_file_printf(f, ",\n     \"drop_mm\": ");
    json_number(f, ft->drop ? ft->d_drop * 1e3 : NAN);
    tubedem_file_printf(f, ", \"fracture_mm\": ");
    json_number(f, (o->named & (1u << TUBEDEM_EXT_FRACTURE)) && ft->drop ? ft->d_drop * 1e3 : NAN);
    tubedem_file_printf(f, ", \"r2_judged\": ");
    json_number(f, r2j);
    tubedem_file_printf(f, ", \"domain\": \"%s\"", out_ ? "outside" : "inside");
    tubedem_file_printf(f, ",\n     \"baseline\": {\"r2\": ");
    json_number(f, a2);
    tubedem_file_printf(f, ", \"rmse\": ");
    json_number(f, ar);
    tubedem_file_printf(f, "}, \"extended\": {\"r2\": ");
    json_number(f, b2);
    tubedem_file_printf(f, ", \"rmse\": ");
    json_number(f, br);
    tubedem_file_printf(f, "},\n     \"parameters\": {\"kb_N_m\": ");
    json_number(f, x->model.bending.kb * fc.k);
    tubedem_file_printf(f, ", \"theta_b_deg\": ");
    json_number(f, x->model.bending.theta_b * fc.t * RAD2DEG);
    tubedem_file_printf(f, ", \"theta_b2_deg\": ");
    json_number(f, x->model.bending.theta_b2 * fc.t * RAD2DEG);
    tubedem_file_printf(f, ", \"kb_factor\": ");
    json_number(f, fc.k);
    tubedem_file_printf(f, ", \"threshold_factor\": ");
    json_number(f, fc.t);
    tubedem_file_printf(f, "},\n     \"phases\": [");
    int k = 0;
    for (int p = 0; p < PH_COUNT; p++) {
      const phase_stat *s = &o->pb[i][p];
      if (!s->n)
        continue;
      tubedem_file_printf(f, "%s{\"phase\": \"%s\", \"n\": %zu, \"bias_N\": ", k++ ? ", " : "",
                          diag_phase_names[p], s->n);
      json_number(f, s->bias);
      tubedem_file_printf(f, ", \"rms_N\": ");
      json_number(f, s->rms);
      tubedem_file_printf(f, ", \"z_bias\": ");
      json_number(f, s->z_bias);
      tubedem_file_printf(f, ", \"z_chi2\": ");
      json_number(f, s->z_chi);
      tubedem_file_printf(f, ", \"systematic\": %s, \"final_systematic\": %s}",
                          s->systematic ? "true" : "false",
                          o->pf[i][p].systematic ? "true" : "false");
    }
    tubedem_file_printf(f, "]}");
  }
  tubedem_file_printf(f, "\n  ],\n  \"population\": ");
  if (x->variability) {
    double *kb = cli_malloc(m->n_tests * sizeof *kb), *tb = cli_malloc(m->n_tests * sizeof *tb);
    double *pk = cli_malloc(m->n_tests * sizeof *pk);
    for (size_t i = 0; i < m->n_tests; i++) {
      kb[i] = x->model.bending.kb * x->factors[i].k;
      tb[i] = x->model.bending.theta_b * x->factors[i].t * RAD2DEG;
      pk[i] = d->feat[i].peak;
    }
    tubedem_file_printf(f, "{\"n\": %zu, ", m->n_tests);
    json_spread(f, "kb_N_m", spread_of(kb, m->n_tests));
    tubedem_file_printf(f, ", ");
    json_spread(f, "theta_b_deg", spread_of(tb, m->n_tests));
    tubedem_file_printf(f, ", ");
    json_spread(f, "peak_N", spread_of(pk, m->n_tests));
    tubedem_file_printf(f, ", \"kb_cv_lognormal\": ");
    json_number(f, x->model.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][0]);
    tubedem_file_printf(f, ", \"threshold_cv_lognormal\": ");
    json_number(f, x->model.ext[TUBEDEM_EXT_SPECIMEN_VARIABILITY][1]);
    tubedem_file_printf(f, "}");
    free(kb);
    free(tb);
    free(pk);
  } else
    tubedem_file_printf(f, "null");
  tubedem_file_printf(f, "\n}\n");
  return cli_file_commit("diagnose", f);
}

/* ------------------------------------------------------------------------ */
/* Plots                                                                    */
/* ------------------------------------------------------------------------ */

int diag_plots(const char *dir, const diag *d, const diag_outcome *o)
{
  const fit_data *fd = d->fd;
  const double *rb = o->baseline.resid, *re = o->final.resid;
  char label[200] = "";
  if (!o->n_named)
    snprintf(label, sizeof label, "extended (= baseline)");
  for (int q = 0; q < o->n_named; q++)
    snprintf(label + strlen(label), sizeof label - strlen(label), "%s%s",
             q ? " + " : "extended: ", tubedem_extension_name(o->order[q]));
  if (strchr(dir, '\'') || strchr(dir, '"')) {
    fprintf(stderr, "tubedem diagnose: --plots directory with a quote: not supported\n");
    return -1;
  }
  mkdir(dir, 0777);
  char path[4096];
  if (snprintf(path, sizeof path, "%s/diagnose.dat", dir) >= (int)sizeof path - 16) {
    fprintf(stderr, "tubedem diagnose: --plots '%.80s...': expected a path under 4000 bytes\n",
            dir);
    return -1;
  }
  tubedem_file *f = cli_file_open("diagnose", path);
  if (!f)
    return -1;
  size_t off = 0;
  for (size_t i = 0; i < fd->n_tests; i++) {
    const tubedem_measurement_test *t = fd->tests[i].t;
    tubedem_file_printf(f, "# test %s\n", t->name);
    for (size_t k = 0; k < t->n; k++)
      tubedem_file_printf(f, "%.6g %.6g %.6g %.6g %.6g %.6g\n", t->displacement[k] * 1e3,
                          t->force[k], t->force[k] - rb[off + k], t->force[k] - re[off + k],
                          rb[off + k], re[off + k]);
    tubedem_file_printf(f, "\n\n");
    off += t->n;
  }
  if (cli_file_commit("diagnose", f))
    return -1;
  snprintf(path, sizeof path, "%s/diagnose.gp", dir);
  f = cli_file_open("diagnose", path);
  if (!f)
    return -1;
  int nt = (int)fd->n_tests;
  int cols = nt > 1 ? 2 : 1, rows = (nt + cols - 1) / cols;
  tubedem_file_printf(f, "set terminal pngcairo size %d,%d font 'sans,10'\n", 600 * cols,
                      380 * rows);
  tubedem_file_printf(f, "set termoption noenhanced\n"); /* test names hold underscores */
  tubedem_file_printf(f, "set output '%s/curves.png'\nset multiplot layout %d,%d\n", dir, rows,
                      cols);
  tubedem_file_printf(
      f, "set xlabel 'displacement (mm)'\nset ylabel 'force (N)'\nset key top right\n");
  for (int i = 0; i < nt; i++)
    tubedem_file_printf(
        f,
        "set title '%s: span %.4g mm, %.3g mm/s'\n"
        "plot '%s/diagnose.dat' index %d using 1:2 with points pt 7 ps 0.3 lc rgb '#888888' "
        "title 'measured', '' index %d using 1:3 with lines lw 2 lc rgb '#d62728' title "
        "'baseline', '' index %d using 1:4 with lines lw 2 dt 2 lc rgb '#1f77b4' title '%s'\n",
        fd->tests[i].t->name, fd->tests[i].t->span * 1e3, fd->tests[i].t->rate * 1e3, dir, i, i, i,
        label);
  tubedem_file_printf(f, "unset multiplot\n");
  tubedem_file_printf(f, "set output '%s/residuals.png'\nset multiplot layout %d,%d\n", dir, rows,
                      cols);
  tubedem_file_printf(f, "set ylabel 'measured - model (N)'\n");
  for (int i = 0; i < nt; i++)
    tubedem_file_printf(
        f,
        "set title '%s: residuals'\n"
        "plot '%s/diagnose.dat' index %d using 1:5 with points pt 7 ps 0.3 lc rgb '#d62728' "
        "title 'baseline', '' index %d using 1:6 with points pt 7 ps 0.3 lc rgb '#1f77b4' "
        "title '%s', 0 with lines lc rgb 'black' notitle\n",
        fd->tests[i].t->name, dir, i, i, label);
  tubedem_file_printf(f, "unset multiplot\n");
  if (cli_file_commit("diagnose", f))
    return -1;
  char cmd[4200];
  snprintf(cmd, sizeof cmd, "gnuplot '%s'", path);
  if (system(cmd) != 0) {
    fprintf(stderr, "tubedem diagnose: gnuplot failed on %s (is gnuplot installed?)\n", path);
    return -1;
  }
  return 0;
}
