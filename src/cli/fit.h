/*
 * The fitting machinery of the `tubedem` program: the data set being fitted,
 * the parameter vectors the optimiser sees, simulated predictions and
 * residuals, the optimiser and the Gauss-Newton uncertainty. Used by `fit`,
 * `diagnose` and `generate`. Nothing here is part of the library.
 */
#ifndef TUBEDEM_CLI_FIT_H
#define TUBEDEM_CLI_FIT_H

#include <stdio.h>

#include <tubedem/tubedem.h>

/* One free parameter of a fit: a baseline parameter (ext < 0, which = 0..5
 * for kb, p_ov, theta_b, b, theta_b2 - theta_b, b2) or parameter `which` of
 * extension ext. The optimiser sees x in [0, 1]: lo + x (hi - lo), or
 * lo (hi / lo)^x on a log scale. */
typedef struct fit_param {
  int ext, which;
  double lo, hi;
  int log_scale;
  char name[64]; /* for reports: "kb_N_m", "seating.gap_mm" */
  double to_file; /* reported value = SI value * to_file */
} fit_param;

enum { FIT_MAX_PARAMS = 6 + 2 * TUBEDEM_EXT_MAX_PARAMS * 2 };

/* A measured test prepared for simulation. */
typedef struct fit_test {
  const tubedem_measurement_test *t;
  tubedem_bend_def def;  /* accelerated quasi-static mode */
  size_t i_turn;         /* index of the largest displacement: loading up to it */
  size_t cap;            /* sample buffer size of a run */
} fit_test;

typedef struct fit_data {
  const tubedem_measurement *m;
  size_t n_tests;
  fit_test *tests;
  size_t n_total; /* samples of all tests */
  double noise;   /* N: header's noise_N or the estimate */
  int noise_from_header;
  long evals;     /* simulations of the whole set done */
} fit_data;

int fit_data_init(fit_data *fd, const tubedem_measurement *m, tubedem_error *err);
void fit_data_free(fit_data *fd);

/* Simulate test i with model and write the predicted force at each measured
 * sample into pred (t->n). 0 on success, -1 on a failed run (pred then 0). */
int fit_predict_test(const fit_data *fd, size_t i, const tubedem_model *model, double *pred,
                     tubedem_error *err);

/* Predict the tests whose mask entry is 1 (all when mask is NULL), in
 * parallel over tests. resid (n_total, laid out test after test) receives
 * measured - predicted for those, 0 for others. Returns the residual sum of
 * squares over the selected tests, or INFINITY if a run failed. */
double fit_residuals(fit_data *fd, const tubedem_model *model, const int *mask, double *resid);
/* The same, with the rig extensions in `profile` (rig_compliance, seating)
 * fitted inside on the runs made (a rig changes no run): their best
 * parameters are written into *model. */
double fit_residuals_profiled(fit_data *fd, tubedem_model *model, const int *mask, double *resid,
                              unsigned profile);

/* Noise estimate from the data: robust (median absolute) second
 * differences of each test's force, pooled by the median over tests. */
double fit_estimate_noise(const tubedem_measurement *m);

/* y at q on a branch with non-decreasing x (n >= 1), by linear
 * interpolation, clamped at the ends. */
double fit_interp(const double *x, const double *y, size_t n, double q);

/* The baseline's six free parameters and an extension's, with bounds. */
int fit_params_baseline(const fit_data *fd, fit_param *p);
/* kb of the beam estimate 2 E I / (N r^2 S) of a bend def, N/m. */
double fit_kb_beam(const tubedem_bend_def *d);
int fit_params_extension(int ext, fit_param *p);

/* x (n entries in [0, 1]) into a model (starting from base). */
void fit_apply(const fit_param *p, int n, const double *x, const tubedem_model *base,
               tubedem_model *out);
/* The inverse: the x of a model's current values (clamped to [0, 1]). */
void fit_extract(const fit_param *p, int n, const tubedem_model *model, double *x);
/* SI value of parameter k at x. */
double fit_value(const fit_param *p, double x);

typedef struct fit_options {
  unsigned seed;
  int starts;      /* random starts besides the Table 2 rows */
  int local_evals; /* evaluations per local (BOBYQA) run */
  int n_local;     /* local runs from the best starts */
  const int *mask; /* tests used (NULL: all) */
  unsigned profile; /* rig extensions fitted inside each evaluation */
} fit_options;

/* Fit the parameters p (n of them) of `model` (in/out: start, then the
 * best). multistart != 0: Table 2 rows and seeded random starts first; else a
 * local run from the model as given. Returns the best RSS. */
double fit_run(fit_data *fd, const fit_param *p, int n, tubedem_model *model,
               const fit_options *opt, int multistart, const char *what);

/* Gauss-Newton covariance at a fit: sd (n) and corr (n x n, row-major) of
 * the reported values (theta_b2 itself, not the difference). Returns 0, or
 * -1 when a run failed. */
int fit_uncertainty(fit_data *fd, const fit_param *p, int n, const tubedem_model *model,
                    const int *mask, double *value, double *sd, double *corr);

/* Per-test R^2 and RMSE of residuals resid (layout of fit_residuals). */
void fit_test_stats(const fit_data *fd, const double *resid, size_t i, double *r2, double *rmse);

/* Options the fit shares with the diagnosis (--seed, --starts, --evals,
 * --locals, --quiet): *handled 1 when argv[*i] was one of them (*i then
 * past its value); returns 0, or EXIT_USAGE after a usage message. */
int fit_parse_common(const char *cmd, int argc, char **argv, int *i, fit_options *opt,
                     int *handled);

#endif /* TUBEDEM_CLI_FIT_H */
