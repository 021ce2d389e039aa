/*
 * Lane template (batches.inl): the built-in "linear" contact law
 * (kernels/contact_law.h's td_contact_law_one with TD_LAW_LINEAR) for TD_W
 * contacts at once. Its branches are all per-contact
 * selections, so every lane is rendered; it overwrites its outputs, so the
 * last batch is moved back over contacts already done (the same bits
 * again). tests/test_batch.c compares bit for bit.
 */
#include "kernels/contact_law.h"
#include "tubedem/contact_model.h"

enum { TD_CIS = sizeof(tubedem_contact_input) / sizeof(double),
       TD_COS = sizeof(tubedem_contact_output) / sizeof(double) };
_Static_assert(sizeof(tubedem_contact_input) == 18 * sizeof(double), "contact input: 18 doubles");
_Static_assert(sizeof(tubedem_contact_output) % sizeof(double) == 0, "contact output: 8-byte rows");

#define TD_CI(field, i) (offsetof(tubedem_contact_input, field) / sizeof(double) + (i))
#define TD_CO(field, i) (offsetof(tubedem_contact_output, field) / sizeof(double) + (i))

static inline td_vm visinf(td_vd x) { return (x == INFINITY) | (x == -INFINITY); }

static void contact_linear_lanes(const tubedem_contact_params *p, const tubedem_contact_input *in,
                                 tubedem_contact_output *out)
{
  const double *pi = (const double *)in;
  double *po = (double *)out;
  const td_vd d = vld(pi + TD_CI(overlap, 0), TD_CIS);
  const td_vd kda = vld(pi + TD_CI(k_dent_a, 0), TD_CIS), kdb = vld(pi + TD_CI(k_dent_b, 0), TD_CIS);
  /* normal_elastic, linear */
  const td_vd s = p->denting ? 1.0 / kda + 1.0 / kdb : vsplat(0.0);
  const td_vd k = 1.0 / (1.0 / p->k_n + s);
  const td_vd force = k * d;
  const td_vd dent = vsel(visinf(s), d, force * s);
  const td_vd energy = 0.5 * k * d * d;
  /* dashpot */
  const td_vd inv_m = 1.0 / vld(pi + TD_CI(mass_a, 0), TD_CIS) + 1.0 / vld(pi + TD_CI(mass_b, 0), TD_CIS);
  td_vd c = vsel(inv_m != 0.0, 2.0 * p->damping_ratio * vsqrt(k / inv_m), vsplat(0.0));
  if (p->denting) {
    const td_vd ra = vsel(kda > 0.0, k / kda, vsplat(0.0)), rb = vsel(kdb > 0.0, k / kdb, vsplat(0.0));
    c = c + (vld(pi + TD_CI(c_dent_a, 0), TD_CIS) * ra * ra + vld(pi + TD_CI(c_dent_b, 0), TD_CIS) * rb * rb);
  } else {
    c = c + 0.0;
  }
  td_vd n[3], rv[3], vt[3];
  for (int i = 0; i < 3; i++) {
    n[i] = vld(pi + TD_CI(normal, i), TD_CIS);
    rv[i] = vld(pi + TD_CI(rel_vel, i), TD_CIS);
  }
  const td_vd vn = rv[0] * n[0] + rv[1] * n[1] + rv[2] * n[2];
  td_vd fn = force - c * vn;
  fn = vsel(fn < 0.0, vsplat(0.0), fn);
  for (int i = 0; i < 3; i++)
    vt[i] = rv[i] + -vn * n[i];
  const td_vd w = vsqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
  const td_vm moving = w != 0.0;
  const td_vd visc = p->gamma_t * w, cap = p->friction * fn;
  const td_vm slide = visc > cap;
  const td_vd ft = vsel(moving, vsel(slide, cap, visc), vsplat(0.0));
  const td_vd coef = -ft / w;
  /* d <= 0: apart or touching, every output 0 (NaN goes on, as in the
   * scalar kernel) */
  const td_vm apart = d <= 0.0;
  const td_vd zero = vsplat(0.0);
  for (int i = 0; i < 3; i++) {
    const td_vd f = vsel(moving, 0.0 + coef * vt[i], zero) + fn * n[i];
    vst(po + TD_CO(force, i), TD_COS, vsel(apart, zero, f));
  }
  vst(po + TD_CO(normal_force, 0), TD_COS, vsel(apart, zero, fn));
  vst(po + TD_CO(tangential_force, 0), TD_COS, vsel(apart, zero, ft));
  vst(po + TD_CO(dent, 0), TD_COS, vsel(apart, zero, dent));
  vst(po + TD_CO(energy, 0), TD_COS, vsel(apart, zero, energy));
  const td_vm sl = moving & slide & ~apart;
#define TD_SL(l) out[TD_ROW(l)].sliding = sl[l] != 0;
  TD_EACH(TD_SL)
#undef TD_SL
}

static void contact_linear_batch(const tubedem_contact_params *p, size_t n, const tubedem_contact_input *in,
                                 tubedem_contact_output *out)
{
  if (n < TD_W) {
    TD_TAIL_OR_NARROWER(n)->contact_linear(p, n, in, out);
    return;
  }
  for (size_t i = 0;; i += TD_W) {
    if (i + TD_W > n)
      i = n - TD_W;
    contact_linear_lanes(p, &in[i], &out[i]);
    if (i + TD_W == n)
      break;
  }
  vleave();
}
