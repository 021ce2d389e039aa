/*
 * The critical time step (tubedem_world_get_critical_dt): an estimate of the
 * largest stable explicit step of what is in the world, from Gershgorin
 * bounds of every segment's stiffness over its mass and inertia, for its
 * joints and the stiffest contacts it may see; cached until the world
 * changes.
 */
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "world/world_private.h"

static double central_limit(double omega2, double z)
{
  if (!(omega2 > 0))
    return INFINITY;
  return 2.0 / sqrt(omega2) * (sqrt(1.0 + z * z) - z);
}

/* The stiffest contact a segment k may see: every element's model and the
 * tube-tube model, judged at an overlap of 1% of the tube's radius. */
static tubedem_status contact_bound(const tubedem_world *w, size_t k, double *kc, double *cc)
{
  *kc = 0;
  *cc = 0;
  double r = w->radius[k];
  tubedem_contact_input in;
  memset(&in, 0, sizeof in);
  in.normal[2] = 1.0;
  in.overlap = 0.01 * r;
  in.radius_b = r;
  in.k_dent_b = w->kdent[k];
  in.c_dent_b = w->cdent[k];
  in.mass_b = w->mass[k].mass;
  for (size_t e = 0; e <= w->n_elements; e++) {
    const tubedem_contact_model *m;
    if (e < w->n_elements) {
      const td_element *el = &w->elements[e];
      if (!(el->generation & 1u))
        continue;
      m = el->def.contact;
      in.radius_a = el->def.kind == TUBEDEM_ELEMENT_CYLINDER ? el->def.radius : INFINITY;
      in.k_dent_a = INFINITY;
      in.mass_a = INFINITY;
    } else {
      m = w->def.tube_contact;
      if (!m)
        continue;
      in.radius_a = r;
      in.k_dent_a = w->kdent[k];
      in.mass_a = w->mass[k].mass;
    }
    double k1, c1;
    tubedem_status s = tubedem_contact_stiffness_bound(m, &in, &k1, &c1);
    if (s != TUBEDEM_OK)
      return s;
    if (k1 > *kc)
      *kc = k1;
    if (c1 > *cc)
      *cc = c1;
  }
  return TUBEDEM_OK;
}

/*
 * Gershgorin bound of omega^2 (eigenvalues of M^-1/2 K M^-1/2) row by row
 * for a segment between two joints: the translational spring k_t couples
 * both segments' translations and, through the arm S/2, their rotations;
 * the law's k_rot and the twist spring couple rotations. Two contacts per
 * segment at once (a support and a plunger, a neighbour on each side) are
 * added, with the arm S/2 of a contact at a segment's end.
 */
static tubedem_status compute_critical_dt(const tubedem_world *w, double *out)
{
  double best = INFINITY;
  for (size_t ti = 0; ti < w->n_tubes; ti++) {
    const td_tube *t = &w->tubes[ti];
    if (!(t->generation & 1u))
      continue;
    const tubedem_tube_info *inf = &t->info;
    double m = inf->segment_mass, I1 = inf->inertia_transverse, I3 = inf->inertia_axial;
    double S = inf->segment_length, arm = 0.5 * S;
    double kt = inf->joint.k_trans, ct = inf->joint.c_trans;
    double ktw = inf->joint.k_twist, ctw = inf->joint.c_twist;
    double krot = 0, crot = 0;
    if (t->njoint > 0) {
      tubedem_status s = tubedem_joint_law_stiffness_bound(inf->law, &inf->joint, &krot, &crot);
      if (s != TUBEDEM_OK)
        return s;
    }
    double kc, cc;
    TD_TRY(contact_bound(w, t->seg0, &kc, &cc));
    double smi = sqrt(m * I1);
    double nj = t->njoint > 0 ? 2.0 : 0.0; /* joints per segment, at most two */
    /* Row sums of M^-1/2 K M^-1/2 (and of the same with dampers: a pure
     * damper needs dt < 2 / (its row sum), which the limit below tends to) */
    double w_tr = (2.0 * nj * kt) / m + (2.0 * nj * kt * arm) / smi + 2.0 * (kc / m + kc * arm / smi);
    double c_tr = (2.0 * nj * ct) / m + (2.0 * nj * ct * arm) / smi + 2.0 * (cc / m + cc * arm / smi);
    double w_rot = (2.0 * nj * (krot + kt * arm * arm)) / I1 + (2.0 * nj * kt * arm) / smi +
                   2.0 * (kc * arm * arm / I1 + kc * arm / smi);
    double c_rot = (2.0 * nj * (crot + ct * arm * arm)) / I1 + (2.0 * nj * ct * arm) / smi +
                   2.0 * (cc * arm * arm / I1 + cc * arm / smi);
    double w_tw = 2.0 * nj * ktw / I3, c_tw = 2.0 * nj * ctw / I3;
    double z_tr = w_tr > 0 ? 0.5 * c_tr / sqrt(w_tr) : 0;
    double z_rot = w_rot > 0 ? 0.5 * c_rot / sqrt(w_rot) : 0;
    double z_tw = w_tw > 0 ? 0.5 * c_tw / sqrt(w_tw) : 0;
    double d;
    d = central_limit(w_tr, z_tr);
    if (d < best) best = d;
    d = central_limit(w_rot, z_rot);
    if (d < best) best = d;
    d = central_limit(w_tw, z_tw);
    if (d < best) best = d;
  }
  *out = best;
  return TUBEDEM_OK;
}

tubedem_status tubedem_world_get_critical_dt(const tubedem_world *w, double *dt)
{
  if (!w || !dt)
    return TUBEDEM_E_INVALID;
  tubedem_world *mw = (tubedem_world *)w; /* cache only */
  if (isnan(mw->crit_dt)) {
    double d = INFINITY;
    mw->crit_status = compute_critical_dt(w, &d);
    mw->crit_dt = mw->crit_status == TUBEDEM_OK ? d : INFINITY;
  }
  if (mw->crit_status != TUBEDEM_OK)
    return mw->crit_status;
  *dt = mw->crit_dt;
  return TUBEDEM_OK;
}

