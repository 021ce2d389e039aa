/* ctest-link: static */
/*
 * The library's own series for the joints' trigonometry (core/mathx.h,
 * kernels/joint_kin.h) against the C library's long double functions, over
 * each series' whole range: sin and cos of |x| < 0.5, atan(u) / u for
 * u^2 < 0.09 and the J_l^-1 coefficient c(a) = (1 - (a/2) cot(a/2)) / a^2
 * for a^2 < 0.36, each within 2 eps relative (the evaluation's own rounding,
 * about an ulp). A missing or wrong leading term shows as far more; the
 * last one or two terms of each series are below 0.4 eps even at the top of
 * its range (kept as margin), so this test cannot see them. And q_log
 * recovers rotations of 0.05 to 1.05 rad, across both of its branch
 * boundaries, to 4 eps.
 */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>

#include "kernels/joint_kin.h"
#include "core/mathx.h"

enum { NS = 20000 };

static double rel(double got, long double want) { return (double)fabsl((got - want) / want) / DBL_EPSILON; }

static void test_sincos_series(void **st)
{
  (void)st;
  double worst = 0.0;
  for (int i = 0; i < NS; i++) {
    const double x = (i % 2 ? -1.0 : 1.0) * (0.1 + 0.3999999 * i / NS);
    double s, c;
    td_sincos(x, &s, &c); /* the branch for 0.1 <= |x| < 0.5 */
    const double e = fmax(rel(s, sinl(x)), rel(c, cosl(x)));
    worst = e > worst ? e : worst;
  }
  if (!(worst <= 2.0))
    fail_msg("sin/cos series: %.2f eps from the library's long double", worst);
}

static void test_atan_series(void **st)
{
  (void)st;
  double worst = 0.0;
  for (int i = 0; i < NS; i++) {
    const double u2 = 2.5e-3 + 0.0874999 * i / NS;
    const long double u = sqrtl(u2);
    const double e = rel(td_atan_ratio_mid(u2), atanl(u) / u);
    worst = e > worst ? e : worst;
  }
  if (!(worst <= 2.0))
    fail_msg("atan(u)/u series: %.2f eps", worst);
  /* through q_log: a rotation by angle t about z gives phi = (0, 0, t) */
  for (int i = 0; i < NS; i++) {
    const double t = 0.05 + 1.0 * i / NS;
    const double q[4] = {cos(0.5 * t), 0.0, 0.0, sin(0.5 * t)};
    double phi[3];
    q_log(phi, q);
    if (!(fabs(phi[2] - t) <= 4.0 * DBL_EPSILON * t))
      fail_msg("q_log at %.6f rad: %.3g", t, phi[2] - t);
  }
}

static void test_jl_inv_series(void **st)
{
  (void)st;
  double worst = 0.0;
  for (int i = 0; i < NS; i++) {
    const double x = 1e-2 + 0.3499999 * i / NS;
    const long double a = sqrtl(x);
    /* long double keeps the closed form's cancellation (1 - 0.9 at most
     * here) below 1e-17 */
    const long double want = (1.0L - 0.5L * a / tanl(0.5L * a)) / x;
    const double e = rel(td_jl_inv_c_mid(x), want);
    worst = e > worst ? e : worst;
  }
  if (!(worst <= 2.0))
    fail_msg("c(a) series: %.2f eps", worst);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sincos_series),
      cmocka_unit_test(test_atan_series),
      cmocka_unit_test(test_jl_inv_series),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
