/*
 * Lane template (batches.inl, after kick_drift_lanes.inl): the element
 * reach test (kernels/reach.h's td_element_in_reach) for TD_W segments at
 * once, against each element in turn. Every lane is rendered
 * (the element kind is the same for all lanes); the result overwrites, so
 * the last batch is moved back over segments already done.
 * tests/test_batch.c compares bit for bit.
 */
typedef long long td_vi __attribute__((vector_size(8 * TD_W))); /* lane masks as integers */

static void element_reach_lanes(const double *ec, size_t ne, const tubedem_body_state *seg, double sreach,
                                uint64_t *mask)
{
  const double *ps = (const double *)seg;
  const td_vd px = vld(ps + TD_BS(pos, 0), TD_SS), py = vld(ps + TD_BS(pos, 1), TD_SS),
              pz = vld(ps + TD_BS(pos, 2), TD_SS);
  td_vi acc = (td_vi){0};
  for (size_t e = 0; e < ne; e++) {
    const double *c = &ec[TD_ER_SIZE * e];
    const double kind = c[TD_ER_KIND];
    if (kind == TD_ER_DEAD)
      continue;
    const td_vd dx = px - c[TD_ER_POS], dy = py - c[TD_ER_POS + 1], dz = pz - c[TD_ER_POS + 2];
    const double *n = &c[TD_ER_AXIS];
    td_vm in;
    if (kind == TD_ER_PLANE) {
      in = ~(dx * n[0] + dy * n[1] + dz * n[2] > sreach);
    } else {
      const double lim = (c[TD_ER_SPHERE] + sreach) * (c[TD_ER_SPHERE] + sreach);
      in = ~(dx * dx + dy * dy + dz * dz > lim);
      if (kind == TD_ER_CYLINDER) {
        const double hl = c[TD_ER_HALF_LENGTH];
        td_vd along = dx * n[0] + dy * n[1] + dz * n[2];
        along = vsel(along < -hl, vsplat(-hl), vsel(along > hl, vsplat(hl), along));
        const td_vd qx = dx - along * n[0], qy = dy - along * n[1], qz = dz - along * n[2];
        const double reach = (sreach + c[TD_ER_RADIUS]) * (1.0 + 1e-12);
        in &= ~(qx * qx + qy * qy + qz * qz > reach * reach);
      }
    }
    acc |= (td_vi)in & ((td_vi){0} + (long long)((uint64_t)1 << e));
  }
#define TD_MK(l) mask[TD_ROW(l)] = (uint64_t)acc[l];
  TD_EACH(TD_MK)
#undef TD_MK
}

static void element_reach_batch(const double *ec, size_t ne, const tubedem_body_state *seg, size_t n,
                                double sreach, uint64_t *mask)
{
  if (n < TD_W) {
    TD_NARROWER.element_reach(ec, ne, seg, n, sreach, mask);
    return;
  }
  for (size_t i = 0;; i += TD_W) {
    if (i + TD_W > n)
      i = n - TD_W;
    element_reach_lanes(ec, ne, &seg[i], sreach, &mask[i]);
    if (i + TD_W == n)
      break;
  }
  vleave();
}
