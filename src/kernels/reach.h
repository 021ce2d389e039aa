/*
 * The element reach test, inline: which machine elements a segment can
 * touch this force evaluation, from a per-step cache of each element
 * (TD_ER_SIZE doubles, the world's per-step element cache). The scalar
 * variant of simd/ loops over td_element_in_reach; simd/reach_lanes.inl renders
 * it lane by lane.
 */
#ifndef TUBEDEM_KERNELS_REACH_H
#define TUBEDEM_KERNELS_REACH_H

#include "core/mathx.h"

/* An element as the reach test reads it: TD_ER_SIZE doubles (the world's
 * per-step element cache). AXIS: a plane's unit normal or a cylinder's
 * axis; SPHERE: the bounding radius about POS (cylinders, boxes); KIND one
 * of TD_ER_DEAD (a removed element), _PLANE, _CYLINDER, _SPHERE (anything
 * else: the bounding sphere only). Slots 4 to 9 are the world's own. */
enum {
  TD_ER_AXIS = 0,
  TD_ER_SPHERE = 3,
  TD_ER_POS = 10,
  TD_ER_HALF_LENGTH = 13,
  TD_ER_RADIUS = 14,
  TD_ER_KIND = 15,
  TD_ER_SIZE = 16
};
#define TD_ER_DEAD (-1.0)
#define TD_ER_PLANE 0.0
#define TD_ER_CYLINDER 1.0
#define TD_ER_SPHERE_ONLY 2.0

/* The reach test of one element and one segment centred at pos (what
 * element_reach computes for each pair). */
static inline int td_element_in_reach(const double *ec, const double *pos, double sreach)
{
  const double kind = ec[TD_ER_KIND];
  if (kind == TD_ER_DEAD)
    return 0;
  double dc[3];
  v3_sub(dc, pos, &ec[TD_ER_POS]);
  if (kind == TD_ER_PLANE)
    return !(v3_dot(dc, &ec[TD_ER_AXIS]) > sreach);
  /* bounding spheres: most segment-element pairs are far apart */
  if (v3_dot(dc, dc) > (ec[TD_ER_SPHERE] + sreach) * (ec[TD_ER_SPHERE] + sreach))
    return 0;
  if (kind == TD_ER_CYLINDER) {
    /* then the distance from the segment's centre to the cylinder's axis
     * segment: beyond S/2 + r + R no point of the two can touch. It halves
     * the capsule calls of a bending test (a support's sphere reaches three
     * segments, its axis one or two). The slack keeps round-off from ever
     * skipping a call that would have found a contact. */
    const double *n = &ec[TD_ER_AXIS];
    double perp[3];
    double along = v3_dot(dc, n), hl = ec[TD_ER_HALF_LENGTH];
    along = along < -hl ? -hl : (along > hl ? hl : along);
    for (int i = 0; i < 3; i++)
      perp[i] = dc[i] - along * n[i];
    double reach = (sreach + ec[TD_ER_RADIUS]) * (1.0 + 1e-12);
    if (v3_dot(perp, perp) > reach * reach)
      return 0;
  }
  return 1;
}

#endif
