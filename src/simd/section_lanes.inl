/*
 * Lane template (batches.inl): td_section_evaluate
 * (kernels/section_kernel.h), the built-in laws' kernel, for TD_W joints at
 * once. Rendered: every joint, when the ovalisation energy has its closed form
 * (P <= 1; else the whole call runs in the scalar kernel). Batches of round
 * joints bent by under 0.2 rad take the short path, the others the general
 * one (section_core). A tail shorter than TD_W goes to the next narrower
 * variant. tests/test_batch.c compares bit for bit.
 */
#include "kernels/section_kernel.h"

enum { TD_JOS = sizeof(tubedem_joint_output) / sizeof(double),
       TD_BKS = sizeof(tubedem_buckling_state) / sizeof(double) };
_Static_assert(sizeof(tubedem_joint_output) % sizeof(double) == 0, "joint output: doubles only");
_Static_assert(sizeof(tubedem_buckling_state) == 3 * sizeof(double), "buckling state: delta, dir");

#define TD_JO(field, i) (offsetof(tubedem_joint_output, field) / sizeof(double) + (i))
#define TD_BK(field, i) (offsetof(tubedem_buckling_state, field) / sizeof(double) + (i))

/* td_sincos for |x| < 0.1 */
static inline void vsincos_small(td_vd x, td_vd *s, td_vd *c)
{
  const td_vd x2 = x * x;
  const td_vd s1 = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0))));
  const td_vd c1 = 1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0)));
  const td_vd s2 =
      x * (1.0 - x2 * (1.0 / 6.0) *
                     (1.0 - x2 * (1.0 / 20.0) *
                                (1.0 - x2 * (1.0 / 42.0) *
                                           (1.0 - x2 * (1.0 / 72.0) *
                                                      (1.0 - x2 * (1.0 / 110.0) * (1.0 - x2 * (1.0 / 156.0)))))));
  const td_vd c2 =
      1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) *
                                  (1.0 - x2 * (1.0 / 30.0) *
                                             (1.0 - x2 * (1.0 / 56.0) *
                                                        (1.0 - x2 * (1.0 / 90.0) *
                                                                   (1.0 - x2 * (1.0 / 132.0) * (1.0 - x2 * (1.0 / 182.0)))))));
  /* fabs(x) < 0.01: x >= 0 here (theta = alpha / 2, alpha a norm) */
  const td_vm small = (x < 0.01) & (x > -0.01);
  *s = vsel(small, s1, s2);
  *c = vsel(small, c1, c2);
}

/* td_sincos_mid (core/mathx.h) lane by lane */
static inline void vsincos_mid(td_vd x, td_vd *s, td_vd *c)
{
  const td_vd x2 = x * x;
  *s = x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0) * (1.0 - x2 * (1.0 / 110.0) * (1.0 - x2 * (1.0 / 156.0) * (1.0 - x2 * (1.0 / 210.0))))))));
  *c = 1.0 - 0.5 * x2 * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0) * (1.0 - x2 * (1.0 / 90.0) * (1.0 - x2 * (1.0 / 132.0) * (1.0 - x2 * (1.0 / 182.0) * (1.0 - x2 * (1.0 / 240.0))))))));
}

/* The section of joints 0..TD_W-1 in registers: added onto the torques
 * ta[3], tb[3], the moment m[2] and the energy (as the scalar kernel adds
 * onto its output), and set[5] = alpha, theta, d_max, xi, delta. For
 * section_lanes, and for the law and the kernel's own springs fused
 * (simd/joint_finish_lanes.inl).
 *
 * gen 0: every joint round and bent by under 0.2 rad (section_renders).
 * gen 1: any joint but the energy by quadrature (P > 1, which the callers
 * send to the scalar kernel): a buckled joint's flattened section is the
 * scalar's closed form less the chord's cut with each lane's chord and
 * directions; half-angles of 0.1 to 0.5 rad take the scalar's longer
 * series in the lanes, those beyond its library sine and cosine, and the
 * lanes past theta_b Eq. 10, one lane at a time.
 * Each lane computes both the round and the flattened section where a
 * batch holds both, and keeps the one the scalar would take. After the
 * buckle (Fig. 11), a tube's central joints stay flattened and bent beyond
 * 0.2 rad for the rest of the curve: without gen 1 their batches ran joint
 * by joint, most of a long bending test's time. */
static inline __attribute__((always_inline)) void section_core(const tubedem_bending_params *p,
                                                               const tubedem_joint_def *def, int features,
                                                               int gen, const td_section_consts *sc, td_pitch *pt,
                                                               const tubedem_joint_kinematics *kin,
                                                               const double *si, double *so, td_vd *ta,
                                                               td_vd *tb, td_vd *m, td_vd *energy, td_vd *set)
{
  const double r = def->outer_radius;
  const double *pk = (const double *)(const void *)kin;
  const td_vd alpha = vld(pk + TD_JK(alpha, 0), TD_JKS);
  const td_vd c0 = vld(pk + TD_JK(compress_dir, 0), TD_JKS), c1 = vld(pk + TD_JK(compress_dir, 1), TD_JKS);
  /* section_state */
  const td_vd theta = 0.5 * alpha;
  td_vd st, ct;
  vsincos_small(theta, &st, &ct);
  if (gen) {
    /* td_sincos's longer series, then its library branch lane by lane
     * (NaN too) */
    const td_vm small = (theta < 0.1) & (theta > -0.1);
    if (vmask_clear(small)) {
      td_vd sm, cm;
      vsincos_mid(theta, &sm, &cm);
      st = vsel(small, st, sm);
      ct = vsel(small, ct, cm);
      const unsigned far = vmask_clear((theta < 0.5) & (theta > -0.5));
      if (far) {
        double th[TD_W], s[TD_W], c[TD_W];
        vget(th, theta);
        vget(s, st);
        vget(c, ct);
        for (int l = 0; l < TD_W; l++)
          if ((far & td_first_lanes()) >> l & 1u)
            td_sincos(th[l], &s[l], &c[l]);
        vrepeat(s);
        vrepeat(c);
        st = vput(s);
        ct = vput(c);
      }
    }
  }
  const td_vd sa = 2.0 * st * ct, ca = 1.0 - 2.0 * st * st;
  const td_vd d_max = 2.0 * r * st;
  td_vd xi = vsplat(0.0);
  if (features & TD_SEC_OVAL) {
    const td_vd x = sc->xi_coef * d_max * d_max;
    xi = vsel(x >= 1.0, vsplat(1.0), x);
  }
  td_vd delta = vsplat(0.0);
  td_vm flat = vsplat(0.0) != vsplat(0.0); /* all clear */
  td_vd fxx = delta, fxy = delta, fyy = delta; /* A of the flattened lanes */
  if (features & TD_SEC_BUCKLE) {
    /* gen 0: no flattening due or stored, the state passes through */
    delta = vld(si + TD_BK(delta, 0), TD_BKS);
    td_vd d0 = vld(si + TD_BK(dir, 0), TD_BKS), d1 = vld(si + TD_BK(dir, 1), TD_BKS);
    if (gen) {
      const unsigned past = vmask_clear(~(theta > p->theta_b));
      double want[TD_W] = {0};
      if (past) {
        double th[TD_W];
        vget(th, theta);
        for (int l = 0; l < TD_W; l++)
          if ((past & td_first_lanes()) >> l & 1u)
            want[l] = td_buckling_delta_cs(p, def, th[l], buckle_need(pt, p));
        vrepeat(want);
      }
      const td_vd wv = vput(want);
      const td_vm up = wv > delta;
      delta = vsel(up, wv, delta);
      d0 = vsel(up, c0, d0);
      d1 = vsel(up, c1, d1);
      flat = delta > 0.0;
    }
    vst(so + TD_BK(delta, 0), TD_BKS, delta);
    vst(so + TD_BK(dir, 0), TD_BKS, d0);
    vst(so + TD_BK(dir, 1), TD_BKS, d1);
    if (gen && vmask_clear(~flat)) {
      /* td_flat_moments (kernels/section_kernel.h), lane by lane */
      const int n = def->n_springs;
      if (n % 4 == 0) {
        pitch_need(pt, def);
        const double cs = pt->cs, sn = pt->sn;
        const td_vd chord = r - delta, ox = 1.0 - xi, oe = 1.0 + xi;
        const td_vd m00 = ox * c0 * c0 + oe * c1 * c1, m01 = (ox - oe) * c0 * c1, m11 = ox * c1 * c1 + oe * c0 * c0;
        const td_vd h0 = m00 * d0 + m01 * d1, h1 = m01 * d0 + m11 * d1;
        const td_vd z = vsplat(0.0);
        double ux = 1.0, uy = 0.0;
        td_vd e1 = z, e2 = z, g0 = z, g1 = z;
        for (int i = 0; i < n / 4; i++) {
          const double px = r * ux, py = r * uy;
          const td_vd a = px * h0 + py * h1, b = px * h1 - py * h0;
          const td_vd da = a - chord, db = b - chord, dc = -a - chord, dd = -b - chord;
          const td_vd ea = vsel(da > 0.0, da, z), eb = vsel(db > 0.0, db, z);
          const td_vd ec = vsel(dc > 0.0, dc, z), ed = vsel(dd > 0.0, dd, z);
          e1 = e1 + ((ea + ec) + (eb + ed));
          e2 = e2 + ((ea * ea + ec * ec) + (eb * eb + ed * ed));
          g0 = g0 + (px * (ea - ec) + py * (ed - eb));
          g1 = g1 + (py * (ea - ec) + px * (eb - ed));
          const double nx = ux * cs - uy * sn;
          uy = ux * sn + uy * cs;
          ux = nx;
        }
        const td_vd w0 = m00 * g0 + m01 * g1, w1 = m01 * g0 + m11 * g1;
        const td_vd k = p->pivot == TUBEDEM_PIVOT_CENTROID ? e2 - e1 * e1 / (double)n : e2;
        const double half = 0.5 * n * r * r;
        const td_vd ie = half * ox * ox, ic = half * oe * oe;
        const td_vd ex = -c1, ey = c0;
        const td_vd rf0 = -d1, rf1 = d0, rw0 = -w1, rw1 = w0;
        fxx = (ie * ex * ex + ic * c0 * c0) - 2.0 * rw0 * rf0 + k * rf0 * rf0;
        fxy = (ie * ex * ey + ic * c0 * c1) - (rw0 * rf1 + rf0 * rw1) + k * rf0 * rf1;
        fyy = (ie * ey * ey + ic * c1 * c1) - 2.0 * rw1 * rf1 + k * rf1 * rf1;
      } else {
        /* a spring count the buckling laws refuse, from a host's own def:
         * joint by joint, as the scalar kernel builds it */
        double x_[TD_W], c_[2][TD_W], d_[2][TD_W], dl[TD_W], ax[TD_W], ay[TD_W], az[TD_W];
        vget(x_, xi);
        vget(c_[0], c0);
        vget(c_[1], c1);
        vget(d_[0], d0);
        vget(d_[1], d1);
        vget(dl, delta);
        for (int l = 0; l < TD_W; l++) {
          if (!((td_first_lanes() >> l) & 1u))
            continue;
          const double cl[2] = {c_[0][l], c_[1][l]}, fl[2] = {d_[0][l], d_[1][l]};
          sec sl;
          section_build(p, def, features, cl, 0.0, dl[l], fl, x_[l], pt, &sl, NULL);
          ax[l] = sl.axx;
          ay[l] = sl.axy;
          az[l] = sl.ayy;
        }
        vrepeat(ax);
        vrepeat(ay);
        vrepeat(az);
        fxx = vput(ax);
        fxy = vput(ay);
        fyy = vput(az);
      }
    } else {
      flat = vsplat(0.0) != vsplat(0.0);
    }
  }
  /* section_build, symmetric section */
  const double half = sc->half;
  const td_vd ie = half * (1.0 - xi) * (1.0 - xi), ic = half * (1.0 + xi) * (1.0 + xi);
  const td_vd ex = -c1, ey = c0;
  td_vd axx = ie * ex * ex + ic * c0 * c0;
  td_vd axy = ie * ex * ey + ic * c0 * c1;
  td_vd ayy = ie * ey * ey + ic * c1 * c1;
  if (gen) {
    axx = vsel(flat, fxx, axx);
    axy = vsel(flat, fxy, axy);
    ayy = vsel(flat, fyy, ayy);
  }
  const td_vd b0 = vld(pk + TD_JK(bend, 0), TD_JKS), b1 = vld(pk + TD_JK(bend, 1), TD_JKS);
  const td_vd bd0 = vld(pk + TD_JK(bend_rate, 0), TD_JKS), bd1 = vld(pk + TD_JK(bend_rate, 1), TD_JKS);
  const td_vd ab0 = axx * b0 + axy * b1, ab1 = axy * b0 + ayy * b1;
  const td_vd ad0 = axx * bd0 + axy * bd1, ad1 = axy * bd0 + ayy * bd1;
  const td_vd m0 = p->kb * ab0 + p->cb * ad0, m1 = p->kb * ab1 + p->cb * ad1;
  for (int i = 0; i < 3; i++) {
    const td_vd t = vld(pk + TD_JK(torque_map, 3 * i), TD_JKS) * m0 + vld(pk + TD_JK(torque_map, 3 * i + 1), TD_JKS) * m1;
    tb[i] = tb[i] - t;
    ta[i] = ta[i] + t;
  }
  m[0] = m[0] + m0;
  m[1] = m[1] + m1;
  td_vd en;
  if ((features & TD_SEC_OVAL) && sc->P > 0) {
    /* oval_energy_integral, P <= 1 */
    const double P = sc->P;
    const td_vd s2a = 2.0 * sa * ca, c2a = 2.0 * ca * ca - 1.0;
    const td_vd k1 = ca + alpha * sa - 1.0;
    const td_vd k2 = 0.25 * c2a + 0.5 * alpha * s2a - 0.25;
    const td_vd j1 = 0.25 * alpha * alpha - 0.5 * k1;
    const td_vd j2 = (1.5 * alpha * alpha - 4.0 * k1 + k2) / 8.0;
    en = p->kb * half * (0.5 * alpha * alpha - 2.0 * P * j1 + P * P * j2);
  } else {
    en = 0.5 * p->kb * half * alpha * alpha;
  }
  if (gen)
    en = vsel(flat, 0.5 * p->kb * (b0 * ab0 + b1 * ab1), en); /* secant: springs as they sit */
  *energy = *energy + en;
  set[0] = alpha;
  set[1] = theta;
  set[2] = d_max;
  set[3] = xi;
  set[4] = delta;
}

/* Joints 0..TD_W-1 added onto out; gen as section_core's. */
static inline __attribute__((always_inline)) void section_lanes_any(const tubedem_bending_params *p,
                                                                    const tubedem_joint_def *def, int features,
                                                                    int gen, const td_section_consts *sc,
                                                                    td_pitch *pt, const tubedem_joint_kinematics *kin,
                                                                    const double *si, double *so,
                                                                    tubedem_joint_output *out)
{
  double *po = (double *)out;
  td_vd ta[3], tb[3], m[2], energy, set[5];
  for (int i = 0; i < 3; i++) {
    ta[i] = vld(po + TD_JO(torque_a, i), TD_JOS);
    tb[i] = vld(po + TD_JO(torque_b, i), TD_JOS);
  }
  m[0] = vld(po + TD_JO(moment, 0), TD_JOS);
  m[1] = vld(po + TD_JO(moment, 1), TD_JOS);
  energy = vld(po + TD_JO(energy, 0), TD_JOS);
  section_core(p, def, features, gen, sc, pt, kin, si, so, ta, tb, m, &energy, set);
  for (int i = 0; i < 3; i++) {
    vst(po + TD_JO(torque_b, i), TD_JOS, tb[i]);
    vst(po + TD_JO(torque_a, i), TD_JOS, ta[i]);
  }
  vst(po + TD_JO(moment, 0), TD_JOS, m[0]);
  vst(po + TD_JO(moment, 1), TD_JOS, m[1]);
  vst(po + TD_JO(energy, 0), TD_JOS, energy);
  vst(po + TD_JO(alpha, 0), TD_JOS, set[0]);
  vst(po + TD_JO(theta, 0), TD_JOS, set[1]);
  vst(po + TD_JO(d_max, 0), TD_JOS, set[2]);
  vst(po + TD_JO(xi, 0), TD_JOS, set[3]);
  vst(po + TD_JO(delta, 0), TD_JOS, set[4]);
}

static void section_lanes(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                          const td_section_consts *sc, const tubedem_joint_kinematics *kin, const double *si,
                          double *so, tubedem_joint_output *out)
{
  section_lanes_any(p, def, features, 0, sc, NULL, kin, si, so, out);
}

static void section_lanes_gen(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                              const td_section_consts *sc, td_pitch *pt, const tubedem_joint_kinematics *kin,
                              const double *si, double *so, tubedem_joint_output *out)
{
  section_lanes_any(p, def, features, 1, sc, pt, kin, si, so, out);
}

/* Whether section_core's gen 0 does joints 0..TD_W-1 (theta under 0.1 rad,
 * and with buckling no flattening stored or due). */
static inline int section_renders(const tubedem_bending_params *p, int buckle,
                                  const tubedem_joint_kinematics *kin, const double *si)
{
  int all = 1;
  for (int l = 0; l < TD_W; l++) {
    const double th = 0.5 * kin[TD_ROW(l)].alpha;
    all &= fabs(th) < 0.1; /* false for NaN */
    if (buckle)
      all &= si[TD_ROW(l) * TD_BKS] == 0.0 && !(th > p->theta_b);
  }
  return all;
}

static void section_batch(const tubedem_bending_params *p, const tubedem_joint_def *def, int features,
                          size_t count, const tubedem_joint_kinematics *kin, const void *state_in,
                          void *state_out, tubedem_joint_output *out)
{
  if (count < TD_W) {
    TD_NARROWER.section(p, def, features, count, kin, state_in, state_out, out);
    return;
  }
  td_section_consts sc;
  td_section_prepare(p, def, &sc);
  if ((features & TD_SEC_OVAL) && sc.P > 1.0) {
    /* the energy by quadrature: not rendered */
    td_section_evaluate(p, NULL, def, features, count, kin, state_in, state_out, out);
    return;
  }
  const int buckle = (features & TD_SEC_BUCKLE) != 0;
  const size_t ss = buckle ? sizeof(tubedem_buckling_state) : 0;
  td_pitch pt = td_pitch_start(NULL);
  size_t i = 0;
  for (; i + TD_W <= count; i += TD_W) {
    const double *si = buckle ? (const double *)state_in + i * TD_BKS : NULL;
    double *so = buckle ? (double *)state_out + i * TD_BKS : NULL;
    if (section_renders(p, buckle, &kin[i], si))
      section_lanes(p, def, features, &sc, &kin[i], si, so, &out[i]);
    else
      section_lanes_gen(p, def, features, &sc, &pt, &kin[i], si, so, &out[i]);
  }
  vleave();
  if (i < count)
    TD_NARROWER.section(p, def, features, count - i, &kin[i], buckle ? (const char *)state_in + i * ss : NULL,
                        buckle ? (char *)state_out + i * ss : NULL, &out[i]);
}
