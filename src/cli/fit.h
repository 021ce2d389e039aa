/*
 * The fitting machinery of the `tubedem` program: the data set being fitted,
 * the parameter vectors the optimiser sees, simulated predictions and
 * residuals (with per-test specimen factors and the rig fitted inside each
 * evaluation), the optimiser and the Gauss-Newton uncertainty. Used by
 * `fit`, `diagnose` and `generate`. Nothing here is part of the library.
 *
 * Units: SI inside (m, N, rad), as the library; reports convert.
 */
#ifndef TUBEDEM_CLI_FIT_H
#define TUBEDEM_CLI_FIT_H

#include <stdint.h>
#include <stdio.h>

#include <tubedem/tubedem.h>

#include "noise.h"

/* One free parameter of a fit, seen by the optimiser as x in [0, 1]:
 * lo + x (hi - lo), or lo (hi / lo)^x on a log scale.
 *   ext >= 0:  parameter `which` of extension ext;
 *   ext == -1: a baseline parameter, which = 0..5 for kb, p_ov, theta_b, b,
 *              theta_b2 - theta_b, b2;
 *   ext == -2: a specimen factor of test `test`, which = 0 (kb) or 1 (the
 *              buckling thresholds and every other angle). */
typedef struct fit_param {
  int ext, which;
  int test;
  double lo, hi;
  int log_scale;
  char name[64];  /* for reports: "kb_N_m", "seating.gap_mm", "s3.kb_factor" */
  double to_file; /* reported value = SI value * to_file */
} fit_param;

enum { FIT_MAX_PARAMS = 64 };

/* A specimen's factors against the family's model: kb (and every moment)
 * times k, the buckling thresholds (and every angle) times t; the yield
 * moment times k t (fit_specimen). {1, 1}: the family's median specimen. */
typedef struct fit_factor {
  double k, t;
} fit_factor;

void fit_specimen(const tubedem_model *family, const fit_factor *f, tubedem_model *specimen);

/* A measured test prepared for simulation. */
typedef struct fit_test {
  const tubedem_measurement_test *t;
  tubedem_bend_def def; /* accelerated quasi-static mode */
  size_t i_turn;        /* index of the largest displacement: loading up to it */
  size_t cap;           /* sample buffer size of a run */
  double preload;       /* N: the force at zero displacement (the machine was zeroed
                           under it); the model's curve is shifted to start there */
  double peak;          /* N: largest force of loading */
  size_t i_peak;
} fit_test;

typedef struct fit_data {
  const tubedem_measurement *m;
  size_t n_tests;
  fit_test *tests;
  size_t n_total;  /* samples of all tests */
  fit_noise noise; /* sigma, correlation, resolution */
  double noise_sd; /* = noise.sigma, N */
  long evals;      /* simulations of the whole set done */
} fit_data;

int fit_data_init(fit_data *fd, const tubedem_measurement *m, tubedem_error *err);
void fit_data_free(fit_data *fd);

/* Offset of test i's first sample in the residual arrays (laid out test
 * after test). */
size_t fit_offset(const fit_data *fd, size_t i);

/* Residuals measured - predicted of the tests whose mask entry is 1 (all
 * when mask is NULL), simulated in parallel (worker processes), 0 for the
 * others. factors (n_tests entries, or NULL) make each test its own
 * specimen. The rig extensions in `profile` (rig_compliance, seating) are
 * fitted inside on the runs made (a rig changes no run) and written into
 * *model. Returns the residual sum of squares of the selected tests, or
 * INFINITY if a run failed (resid then holds the measured forces). */
double fit_residuals_ex(fit_data *fd, tubedem_model *model, const fit_factor *factors,
                        const int *mask, double *resid, unsigned profile);
double fit_residuals(fit_data *fd, const tubedem_model *model, const int *mask, double *resid);
double fit_residuals_profiled(fit_data *fd, tubedem_model *model, const int *mask, double *resid,
                              unsigned profile);

/* One test's predicted force at each measured sample (pred: t->n), from a
 * fresh run. 0, or -1 on a failed run (pred then 0). */
int fit_predict_test(const fit_data *fd, size_t i, const tubedem_model *model, double *pred,
                     tubedem_error *err);

/* y at q on a branch with non-decreasing x (n >= 1), by linear
 * interpolation, clamped at the ends. */
double fit_interp(const double *x, const double *y, size_t n, double q);

/* The baseline's six free parameters with bounds; an extension's; the two
 * specimen factors of test i (0.2 to 5, log). */
int fit_params_baseline(const fit_data *fd, fit_param *p);
int fit_params_extension(int ext, fit_param *p);
int fit_params_factors(const fit_data *fd, size_t i, fit_param *p);
/* kb of the beam estimate 2 E I / (N r^2 S) of a bend def, N/m. */
double fit_kb_beam(const tubedem_bend_def *d);

/* x (n entries in [0, 1]) into a model (starting from base) and, for the
 * factor parameters, into factors (may be NULL when there are none). */
void fit_apply(const fit_param *p, int n, const double *x, const tubedem_model *base,
               tubedem_model *out, fit_factor *factors);
/* The inverse: the x of a model's and factors' values (clamped to [0, 1]). */
void fit_extract(const fit_param *p, int n, const tubedem_model *model, const fit_factor *factors,
                 double *x);
/* SI value of parameter p at x. */
double fit_value(const fit_param *p, double x);

typedef struct fit_options {
  unsigned seed;
  int starts;          /* random starts (a Latin hypercube of the box) besides the others */
  int local_evals;     /* evaluations per local run */
  int n_local;         /* local runs from the best starts */
  const int *mask;     /* tests used (NULL: all) */
  unsigned profile;    /* rig extensions fitted inside each evaluation */
  fit_factor *factors; /* per-test specimen factors (NULL: none); the fit's best are
                          written back */
  const tubedem_model *more_starts; /* further starting models (NULL) */
  int n_more_starts;
  int lm_iters; /* Levenberg-Marquardt iterations after the local runs (0: none) */
} fit_options;

/* Fit the parameters p (n of them) of `model` (in/out: start, then the
 * best). multistart != 0: a global phase first (the model as given, the
 * more_starts, the ten Table 2 sets with kb scaled to this tube, and
 * `starts` points of a seeded Latin hypercube over the whole box, each
 * evaluated once), then local runs from the best n_local; else a local
 * run from the model as given. Then lm_iters Levenberg-Marquardt steps
 * from the best point (the Jacobian by forward differences, n + 1
 * evaluations each): Nelder-Mead finds the basin, Levenberg-Marquardt its
 * bottom. Returns the best RSS. */
double fit_run(fit_data *fd, const fit_param *p, int n, tubedem_model *model,
               const fit_options *opt, int multistart, const char *what);

/* Gauss-Newton covariance at a fit: sd (n) and corr (n x n, row-major) of
 * the reported values (theta_b2 itself, not the difference). Returns 0, or
 * -1 when a run failed. */
int fit_uncertainty(fit_data *fd, const fit_param *p, int n, const tubedem_model *model,
                    const fit_factor *factors, const int *mask, double *value, double *sd,
                    double *corr);

/* Per-test R^2 and RMSE of residuals resid (layout of fit_residuals) over
 * samples [0, upto) of test i (upto 0: all). */
void fit_test_stats(const fit_data *fd, const double *resid, size_t i, size_t upto, double *r2,
                    double *rmse);

/* Options the fit shares with the diagnosis (--seed, --starts, --evals,
 * --locals, --quiet): *handled 1 when argv[*i] was one of them (*i then
 * past its value); returns 0, or EXIT_USAGE after a usage message. */
int fit_parse_common(const char *cmd, int argc, char **argv, int *i, fit_options *opt,
                     int *handled);

/* The rig extensions: fitted inside each evaluation (they change no run). */
#define FIT_RIG_EXTS ((1u << TUBEDEM_EXT_RIG_COMPLIANCE) | (1u << TUBEDEM_EXT_SEATING))

#endif /* TUBEDEM_CLI_FIT_H */
