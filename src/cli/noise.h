/*
 * The force noise of a measurement file, estimated so that it survives real
 * testing machines: their signals are low-pass filtered (neighbouring
 * samples share most of their noise) and quantised (the force resolution).
 * Nothing here is part of the library.
 */
#ifndef TUBEDEM_CLI_NOISE_H
#define TUBEDEM_CLI_NOISE_H

#include <stddef.h>

#include <tubedem/measurement.h>

typedef struct fit_noise {
  double sigma;    /* standard deviation of the force noise, N */
  double rho;      /* lag-1 autocorrelation of the noise, 0 <= rho < 1 */
  double quantum;  /* the force resolution seen in the data, N; 0 when none */
  int window;      /* samples of the local smoother the estimate settled at */
  int from_header; /* sigma is the header's noise_N */
} fit_noise;

/*
 * Per test (with at least 15 samples): residuals about a local quadratic
 * (Savitzky-Golay) smoother over w = 5, 9, 17, 33 samples, their median
 * absolute value scaled to a standard deviation (x 1.4826, divided by the
 * root of 1 - c0, the part of white noise a centre weight c0 leaves); w
 * grows while the estimate still grows by more than 20% (filtered noise is
 * smooth at the shortest scales), and stops at the first plateau. Floor:
 * the resolution q / sqrt(12). The second differences then give the
 * correlation: for noise of lag-1 correlation rho (an AR(1) process) their
 * variance is sigma^2 (6 - 8 rho + 2 rho^2). The file's figures are the
 * medians over tests. A header's noise_N (m->noise > 0) replaces sigma.
 */
void fit_noise_estimate(const tubedem_measurement *m, fit_noise *out);

/* The effective number of independent samples of n correlated ones:
 * n (1 - rho) / (1 + rho), at least 1. */
double fit_noise_neff(const fit_noise *nz, size_t n);

/* The variance factor of sum r^2 / sigma^2 over n such samples against n
 * independent ones: (1 + rho^2) / (1 - rho^2). */
double fit_noise_chi2_inflation(const fit_noise *nz);

#endif /* TUBEDEM_CLI_NOISE_H */
