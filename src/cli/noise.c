/*
 * Estimating the force noise of measured curves (noise.h): a local
 * smoother's residuals for its size, second differences for its
 * correlation, the force resolution as a floor.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "noise.h"

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median_of(double *v, size_t n)
{
  if (!n)
    return NAN;
  qsort(v, n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Robust standard deviation of the residuals about a quadratic smoother of
 * half-width h (window 2h + 1), in sample index. Savitzky-Golay's centre
 * weights for a quadratic: c_k = 3 (3h^2 + 3h - 1 - 5k^2) / ((2h - 1)(2h + 1)(2h + 3)).
 * The residual F_i - sum c_k F_{i+k} of white noise has variance
 * sigma^2 (1 - c_0): the smoother is a projection. */
static double smoother_sigma(const double *f, size_t n, int h, double *work)
{
  double c[65];
  const double den = (2.0 * h - 1) * (2.0 * h + 1) * (2.0 * h + 3);
  for (int k = -h; k <= h; k++)
    c[k + h] = 3.0 * (3.0 * h * h + 3.0 * h - 1.0 - 5.0 * k * k) / den;
  size_t m = 0;
  for (size_t i = (size_t)h; i + (size_t)h < n; i++) {
    double s = 0;
    for (int k = -h; k <= h; k++)
      s += c[k + h] * f[i + (size_t)(k + h) - (size_t)h];
    work[m++] = fabs(f[i] - s);
  }
  return 1.4826 * median_of(work, m) / sqrt(1.0 - c[h]);
}

/* The resolution of a quantised signal: the smallest positive step between
 * neighbours when most steps are whole multiples of it; 0 otherwise. */
static double quantum_of(const double *f, size_t n, double *work)
{
  size_t m = 0;
  for (size_t i = 1; i < n; i++) {
    double d = fabs(f[i] - f[i - 1]);
    if (d > 0)
      work[m++] = d;
  }
  if (m < 10)
    return 0;
  qsort(work, m, sizeof *work, cmp_double);
  const double q = work[0];
  size_t whole = 0;
  for (size_t i = 0; i < m; i++) {
    double k = work[i] / q;
    whole += k < 1e6 && fabs(k - round(k)) < 0.02;
  }
  return whole * 10 >= m * 9 ? q : 0;
}

typedef struct per_test {
  double sigma, d2, q;
  int window;
} per_test;

static int one_test(const tubedem_measurement_test *t, per_test *out)
{
  if (t->n < 15)
    return 0;
  double *work = cli_malloc(t->n * sizeof *work);
  if (!work)
    return 0;
  out->q = quantum_of(t->force, t->n, work);
  static const int half[4] = {2, 4, 8, 16};
  double s = NAN;
  out->window = 0;
  for (int k = 0; k < 4; k++) {
    if (t->n < 3 * (size_t)(2 * half[k] + 1))
      break;
    double sk = smoother_sigma(t->force, t->n, half[k], work);
    if (k > 0 && !(sk > 1.2 * s))
      break;
    s = sk;
    out->window = 2 * half[k] + 1;
  }
  size_t m = 0;
  for (size_t j = 1; j + 1 < t->n; j++)
    work[m++] = fabs(t->force[j + 1] - 2.0 * t->force[j] + t->force[j - 1]);
  out->d2 = 1.4826 * median_of(work, m);
  out->sigma = fmax(s, out->q / sqrt(12.0));
  free(work);
  return isfinite(out->sigma);
}

void fit_noise_estimate(const tubedem_measurement *m, fit_noise *out)
{
  memset(out, 0, sizeof *out);
  per_test *pt = cli_calloc(m->n_tests + 1, sizeof *pt);
  double *v = cli_malloc((m->n_tests + 1) * sizeof *v);
  size_t np = 0;
  for (size_t i = 0; pt && v && i < m->n_tests; i++)
    np += one_test(&m->tests[i], &pt[np]);
  if (!np) {
    out->sigma = m->noise > 0 ? m->noise : NAN;
    out->from_header = m->noise > 0;
    free(pt);
    free(v);
    return;
  }
  for (size_t i = 0; i < np; i++)
    v[i] = pt[i].sigma;
  double sigma = median_of(v, np);
  for (size_t i = 0; i < np; i++)
    v[i] = pt[i].d2;
  double d2 = median_of(v, np);
  for (size_t i = 0; i < np; i++)
    v[i] = pt[i].q;
  out->quantum = median_of(v, np);
  for (size_t i = 0; i < np; i++)
    v[i] = pt[i].window;
  out->window = (int)median_of(v, np);
  if (m->noise > 0) {
    sigma = m->noise;
    out->from_header = 1;
  }
  out->sigma = sigma;
  /* AR(1): var(second difference) / sigma^2 = 6 - 8 rho + 2 rho^2 = R */
  double R = sigma > 0 ? d2 * d2 / (sigma * sigma) : 6.0;
  R = fmin(fmax(R, 0.0), 6.0);
  double rho = (8.0 - sqrt(16.0 + 8.0 * R)) / 4.0;
  out->rho = fmin(fmax(rho, 0.0), 0.995);
  free(pt);
  free(v);
}

double fit_noise_neff(const fit_noise *nz, size_t n)
{
  double f = (1.0 - nz->rho) / (1.0 + nz->rho);
  return fmax(1.0, (double)n * f);
}

double fit_noise_chi2_inflation(const fit_noise *nz)
{
  return (1.0 + nz->rho * nz->rho) / (1.0 - nz->rho * nz->rho);
}
