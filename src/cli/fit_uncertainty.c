/*
 * The uncertainty of a fit: the Jacobian of the residuals by forward
 * differences and the Gauss-Newton covariance s^2 (J^T J)^-1 of the
 * reported values.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fit.h"

/* Eigen-decomposition of a symmetric n x n matrix by cyclic Jacobi
 * rotations (n is at most a dozen here): a in, eigenvalues w, vectors v
 * (columns). */
static void jacobi_eigen(int n, double *a, double *w, double *v)
{
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      v[i * n + j] = i == j;
  for (int sweep = 0; sweep < 100; sweep++) {
    double off = 0;
    for (int i = 0; i < n; i++)
      for (int j = i + 1; j < n; j++)
        off += a[i * n + j] * a[i * n + j];
    if (off < 1e-30)
      break;
    for (int p = 0; p < n; p++)
      for (int q = p + 1; q < n; q++) {
        double apq = a[p * n + q];
        if (fabs(apq) < 1e-300)
          continue;
        double theta = 0.5 * (a[q * n + q] - a[p * n + p]) / apq;
        double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; k++) {
          double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; k++) {
          double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        for (int k = 0; k < n; k++) {
          double vkp = v[k * n + p], vkq = v[k * n + q];
          v[k * n + p] = c * vkp - s * vkq;
          v[k * n + q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < n; i++)
    w[i] = a[i * n + i];
}

int fit_uncertainty(fit_data *fd, const fit_param *p, int n, const tubedem_model *model,
                    const fit_factor *factors, const int *mask, double *value, double *sd,
                    double *corr)
{
  size_t N = fd->n_total, used = 0;
  for (size_t i = 0; i < fd->n_tests; i++)
    if (!mask || mask[i])
      used += fd->tests[i].t->n;
  double *x0 = cli_malloc((size_t)n * sizeof *x0);
  double *r0 = cli_malloc(N * sizeof *r0);
  double *J = cli_malloc(N * (size_t)n * sizeof *J);
  fit_factor *f = NULL;
  if (factors) {
    f = cli_malloc(fd->n_tests * sizeof *f);
    memcpy(f, factors, fd->n_tests * sizeof *f);
  }
  fit_extract(p, n, model, factors, x0);
  tubedem_model m0 = *model;
  double rss = fit_residuals_ex(fd, &m0, f, mask, r0, 0);
  int rc = isfinite(rss) ? 0 : -1;
  /* Forward differences of the residuals in x (each range mapped to [0, 1]):
   * a step of 2e-3 of a range changes the curve far more than round-off and
   * keeps the linearisation local. */
  const double h = 2e-3;
  for (int k = 0; k < n && rc == 0; k++) {
    double *x = cli_malloc((size_t)n * sizeof *x);
    memcpy(x, x0, (size_t)n * sizeof *x);
    double hk = x0[k] + h <= 1.0 ? h : -h;
    x[k] += hk;
    tubedem_model m;
    if (f)
      memcpy(f, factors, fd->n_tests * sizeof *f);
    fit_apply(p, n, x, model, &m, f);
    double *rk = cli_malloc(N * sizeof *rk);
    if (!isfinite(fit_residuals_ex(fd, &m, f, mask, rk, 0)))
      rc = -1;
    /* d(prediction)/dx = -d(residual)/dx; the sign cancels in J^T J */
    for (size_t i = 0; i < N; i++)
      J[i * (size_t)n + (size_t)k] = (rk[i] - r0[i]) / hk;
    free(rk);
    free(x);
  }
  /* A = J^T J; covariance of x = s^2 A^-1, s^2 = RSS / (N - n) */
  double *A = cli_calloc((size_t)n * (size_t)n, sizeof *A);
  double *w = cli_malloc((size_t)n * sizeof *w), *V = cli_malloc((size_t)n * (size_t)n * sizeof *V);
  double *C = cli_calloc((size_t)n * (size_t)n, sizeof *C);
  for (size_t i = 0; i < N; i++)
    for (int a = 0; a < n; a++)
      for (int b = 0; b < n; b++)
        A[a * n + b] += J[i * (size_t)n + (size_t)a] * J[i * (size_t)n + (size_t)b];
  jacobi_eigen(n, A, w, V);
  double wmax = 0;
  for (int k = 0; k < n; k++)
    wmax = fmax(wmax, w[k]);
  double s2 = used > (size_t)n ? rss / (double)(used - (size_t)n) : NAN;
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      double acc = 0;
      for (int k = 0; k < n; k++) {
        /* a direction the data do not constrain gets a huge, not a small,
         * variance: its eigenvalue is floored, never dropped */
        double wk = fmax(w[k], 1e-14 * wmax + 1e-300);
        acc += V[a * n + k] * V[b * n + k] / wk;
      }
      C[a * n + b] = s2 * acc;
    }
  /* reported values: v = T dx, T diagonal (dv/dx) except theta_b2 =
   * theta_b + dtheta */
  double *T = cli_calloc((size_t)n * (size_t)n, sizeof *T);
  int ib = -1;
  for (int k = 0; k < n; k++)
    if (p[k].ext < 0 && p[k].which == 2)
      ib = k;
  for (int k = 0; k < n; k++) {
    double v = fit_value(&p[k], x0[k]);
    double dvdx = p[k].log_scale ? v * log(p[k].hi / p[k].lo) : p[k].hi - p[k].lo;
    T[k * n + k] = dvdx * p[k].to_file;
    value[k] = v * p[k].to_file;
    if (p[k].ext < 0 && p[k].which == 4 && ib >= 0) {
      double vb = fit_value(&p[ib], x0[ib]);
      double db = p[ib].hi - p[ib].lo;
      T[k * n + ib] = db * p[k].to_file;
      value[k] = (v + vb) * p[k].to_file;
    }
  }
  double *CV = cli_calloc((size_t)n * (size_t)n, sizeof *CV);
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      double acc = 0;
      for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
          acc += T[a * n + i] * C[i * n + j] * T[b * n + j];
      CV[a * n + b] = acc;
    }
  for (int a = 0; a < n; a++)
    sd[a] = sqrt(fmax(CV[a * n + a], 0.0));
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++)
      corr[a * n + b] = sd[a] > 0 && sd[b] > 0 ? CV[a * n + b] / (sd[a] * sd[b]) : NAN;
  free(f);
  free(x0);
  free(r0);
  free(J);
  free(A);
  free(w);
  free(V);
  free(C);
  free(T);
  free(CV);
  return rc;
}

/* ------------------------------------------------------------------------ */
/* JSON                                                                     */
/* ------------------------------------------------------------------------ */
