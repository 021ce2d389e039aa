/*
 * The diagnosis of `tubedem diagnose`: what the data show by themselves
 * (slopes, toes, peaks, sudden drops), fitted model forms and their
 * residuals by test and phase, the candidate causes and their forward
 * selection, and the report. Nothing here is part of the library.
 *
 *   diag_data.c    features of the data, residual phases, held-out groups
 *   diag_fit.c     the data-driven start, the baseline, model forms, specimen
 *                  factors, held-out prediction, BIC
 *   diag_select.c  the candidate library and the forward selection
 *   diag_report.c  the summary, the JSON report and the plots
 */
#ifndef TUBEDEM_CLI_DIAG_H
#define TUBEDEM_CLI_DIAG_H

#include <stdio.h>

#include "fit.h"

enum { PH_PRE, PH_PEAK, PH_POST, PH_UNLOAD, PH_COUNT };
extern const char *const diag_phase_names[PH_COUNT];

typedef struct phase_stat {
  size_t n;
  double bias, rms, z_bias, z_chi;
  int systematic;
} phase_stat;

/* What one test's data show without a model. */
typedef struct diag_features {
  double slope;        /* N/m: the initial stiffness (least squares over 10 to 40% of the
                          peak force, before the peak) */
  double toe;          /* m: where that line meets zero force (ASTM D790's toe
                          compensation: the corrected zero of displacement) */
  double lo_d, hi_d;   /* m: the displacement window of the slope */
  double peak, d_peak; /* N, m */
  int drop;            /* 1: a sudden force drop the test shows during loading */
  size_t i_drop;       /* the first sample after the drop */
  double d_drop, drop_from, drop_to; /* m, N, N */
} diag_features;

/* A fitted model form and what it achieves. */
typedef struct diag_fit {
  unsigned exts;   /* extensions enabled (bits of tubedem_extension) */
  int variability; /* 1: per-test specimen factors */
  tubedem_model model;
  fit_factor *factors; /* n_tests, or NULL */
  double rss, bic;
  int k;               /* free parameters */
  double *resid;       /* n_total */
  double heldout_rmse; /* NaN: not computed or not possible */
  double *heldout;     /* n_total held-out residuals, or NULL */
} diag_fit;

typedef struct diag {
  fit_data *fd;
  fit_options opt;     /* the baseline's budget */
  int ext_evals;       /* a candidate's local budget */
  int ho_evals;        /* a held-out refit's budget (Nelder-Mead evaluations) */
  int lm_iters;        /* Levenberg-Marquardt steps after a candidate's local run */
  int n_groups;        /* held-out groups (0: none possible) */
  int *group;          /* per test */
  const char *scheme;  /* how the groups were formed */
  diag_features *feat; /* per test */
  double *kb_data;     /* per test: the kb its own initial slope gives (NaN: none) */
  size_t *upto;        /* per test: samples before its drop (its whole length without) */
} diag;

/* diag_data.c */
void diag_features_of(const fit_data *fd, diag_features *feat);
void diag_phases_of(const fit_data *fd, size_t i, int *ph);
void diag_phase_stats(const fit_data *fd, const double *r, const int *ph, size_t n,
                      phase_stat *out);
int diag_heldout_groups(const tubedem_measurement *m, int *group, const char **scheme);
int diag_n_rates(const fit_data *fd);
int diag_any_unload(const fit_data *fd);
/* Replicates: the largest number of tests that share span and rate. */
int diag_replicates(const fit_data *fd);
/* 1 when the data show a force drop (diag_features.drop) and the fit's own
 * curve (measured - resid) falls by at least half as much within two drop
 * windows of it, on every test that has one: the model's snap-through
 * gives the drops. resid: n_total. */
int diag_drops_modelled(const fit_data *fd, const diag_features *feat, const double *resid);
/* 1 when v sits on a bound of pi's fitting range (within 1e-6 of it);
 * *upper: which one. */
int diag_on_bound(double v, const tubedem_extension_param_info *pi, int *upper);
/* 1 when a parameter of extension e in m sits on a bound that is neither
 * its neutral value, nor an end of a fraction (a range 0 to 1), nor the
 * sharpest seating toe (a plain gap): the fit wanted to go further, and
 * the extension stands in for an effect it does not describe. */
int diag_stands_in(const tubedem_model *m, int e);

/* diag_fit.c */
void diag_fit_init(const diag *d, diag_fit *f);
void diag_fit_free(diag_fit *f);
void diag_fit_copy(const diag *d, diag_fit *dst, const diag_fit *src);
double diag_bic(const diag *d, double rss, int k);
/* The baseline: a start from the data, the global phase, local runs. */
int diag_baseline(diag *d, diag_fit *out);
/* from + the extensions `add` (and specimen factors when variability):
 * the new extensions' parameters profiled over a grid of their range, then
 * everything fitted locally. */
int diag_fit_form(diag *d, const diag_fit *from, unsigned add, int variability, diag_fit *out,
                  const char *what);
/* Held-out prediction of a fitted form: each group refitted without it
 * (from the full fit, the held-out budget) and predicted. */
void diag_heldout(diag *d, diag_fit *f, const char *what);
/* Whether b predicts the held-out data better than a beyond what the noise
 * could make of their difference: z of the gain in squared held-out
 * residuals against its noise part, above 2. z out. */
int diag_heldout_better(const diag *d, const diag_fit *a, const diag_fit *b, double *z);

/* diag_select.c */
typedef struct diag_candidate {
  int ext;
  const char *skipped; /* why not tried (NULL: tried) */
  int round;           /* the round it was last tried in */
  double dbic, rmse, heldout_rmse, z;
  int passed, named;
  int stand_in; /* 1: a parameter ended on a far bound (diag_stands_in) */
  tubedem_model model;
} diag_candidate;

typedef struct diag_outcome {
  diag_fit baseline, final;
  unsigned named; /* extensions named, in the order of the rounds */
  int order[TUBEDEM_EXT_COUNT];
  int n_named;
  diag_candidate cand[TUBEDEM_EXT_COUNT];
  int rounds;
  int unexplained;
  phase_stat (*pb)[PH_COUNT]; /* baseline phases per test */
  phase_stat (*pf)[PH_COUNT]; /* final phases per test */
} diag_outcome;

/* Why candidate e cannot be tried on these data (NULL: it can). */
const char *diag_skip_reason(const diag *d, int e);
/* The whole diagnosis: baseline, then rounds of forward selection, up to
 * max_causes, each adding the candidate with the lowest BIC among those
 * that lower it by more than 10 and predict held-out tests better than
 * the current model (when held-out groups exist); stops when the residuals
 * are noise or nothing passes. allowed: the candidates to try. */
int diag_run(diag *d, unsigned allowed, int max_causes, diag_outcome *out);
void diag_outcome_free(const diag *d, diag_outcome *o);

/* diag_report.c */
void diag_print(FILE *f, const diag *d, const diag_outcome *o, const char *file,
                const char *model_path);
int diag_json(const char *path, const diag *d, const diag_outcome *o, const char *file);
int diag_plots(const char *dir, const diag *d, const diag_outcome *o);

#endif /* TUBEDEM_CLI_DIAG_H */
