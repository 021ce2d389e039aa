/*
 * A force evaluation, pass by pass (tubedem_i_compute_forces):
 *
 *   1. on the threads, by tubes in chunks of up to 256 joints: the step's
 *      first half when it is fused here (step.c), gravity and the segment
 *      ends, the joints (kinematics batched over the chunk), the element
 *      contacts (element_contacts.c); then, after a barrier, the tube-tube
 *      pairs of each thread's share of the pair list: geometry and contact
 *      law in chunks, into per-thread lists;
 *   2. the pair list rebuilt where the drift made it stale (broadphase.c),
 *      and its pairs evaluated;
 *   3. on one thread: every element's total, segment by segment, and the
 *      contact records in order;
 *   4. on the threads, by segments: each segment's tube-tube contacts in
 *      pair order, then the step's second half when it is fused here.
 *
 * Each body's force is the same sum in host.h's order whatever the thread
 * count (parallel.h says how).
 */
#include <string.h>

#include "core/check.h"
#include "core/mathx.h"
#include "joint/joint_internal.h"
#include "kernels/body.h"
#include "simd/simd.h"
#include "world/parallel.h"
#include "world/world_private.h"

/*
 * Thread t's share of the bodies' own forces: for each of its tubes,
 * gravity, the joints (tubedem_tube_joint_forces, which scatters onto the
 * tube's own segments only), the segment ends, and the element contacts of
 * its segments. Tubes own disjoint segments, so no two threads write one
 * force row.
 */
static void own_forces_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  tl->n_hits = 0;
  tl->n_ep = 0;
  tl->status = TUBEDEM_OK;
  const tubedem_body_state *seg = w->seg[1];
  tubedem_body_force *f = w->force[1];
  const double *g = w->def.gravity;
  const td_simd_ops *simd = tubedem_i_simd();
  size_t lo, hi;
  td_share(w->n_tubes, t, nt, &lo, &hi);
  tubedem_status joint_status = TUBEDEM_OK, elem_status = TUBEDEM_OK;
  /* Tubes in chunks of up to TD_JCHUNK joints: each tube's setup and joint
   * inputs, then the kinematics of the whole chunk in one batched call
   * (simd/joint_kin_lanes.inl: full vector registers, where a 6-joint tube alone
   * fills one and a half), then each tube's joints and their scatter: the
   * pieces of host.h's tubedem_tube_joint_forces, in its order for each
   * tube. A chunk's inputs and kinematics (about 100 kB) stay in cache. */
  enum { TD_JCHUNK = 256 };
  for (size_t t0 = lo, t1; t0 < hi; t0 = t1) {
    size_t nj = 0;
    for (t1 = t0; t1 < hi; t1++) {
      const td_tube *tb = &w->tubes[t1];
      size_t add = (tb->generation & 1u) ? tb->njoint : 0;
      if (nj > 0 && nj + add > TD_JCHUNK)
        break;
      nj += add;
    }
    if (!td_tl_grow(w, (void **)&tl->jin, &tl->cap_jin, nj, sizeof *tl->jin) ||
        !td_tl_grow(w, (void **)&tl->kin, &tl->cap_kin, nj, sizeof *tl->kin)) {
      tl->status = TUBEDEM_E_NOMEM;
      return;
    }
    if (w->fuse_drift)
      tubedem_i_step_first_half(w, tl, t0, t1);
    size_t off = 0;
    for (size_t ti = t0; ti < t1; ti++) {
      const td_tube *tb = &w->tubes[ti];
      if (!(tb->generation & 1u))
        continue;
      /* gravity, no torque yet, the axis ends (batched: simd/segment_lanes.inl) */
      simd->segment_setup(&seg[tb->seg0], tb->nseg, 0.5 * tb->info.segment_length,
                             &w->gmass[tb->seg0], g, &f[tb->seg0], &w->ends[6 * tb->seg0]);
      if (tb->njoint > 0) {
        simd->joint_inputs(&seg[tb->seg0], tb->nseg, tb->info.segment_length, &tl->jin[off]);
        off += tb->njoint;
      }
    }
    if (nj > 0)
      simd->joint_kinematics(tl->jin, nj, tl->kin);
    off = 0;
    for (size_t ti = t0; ti < t1; ti++) {
      const td_tube *tb = &w->tubes[ti];
      if (!(tb->generation & 1u) || tb->njoint == 0)
        continue;
      tubedem_status s = tubedem_i_tube_joint_forces_kin(
          &tb->info, tb->nseg, &seg[tb->seg0], tb->state_size ? w->jstate[0] + tb->state0 : NULL,
          tb->state_size ? w->jstate[1] + tb->state0 : NULL, &tl->jin[off], &tl->kin[off],
          &w->jout[1][tb->joint0], &f[tb->seg0]);
      if (s != TUBEDEM_OK)
        joint_status = s; /* the last failing tube's, as a serial loop reports */
      off += tb->njoint;
    }
    /* the chunk's element contacts, after its joints (each segment's sum:
     * gravity, joints, elements), while its states and ends are in cache;
     * not once the step has failed. A joint's failure is reported before
     * an element contact's, as when all joints came first. */
    for (size_t ti = t0; ti < t1 && w->n_elements > 0 && joint_status == TUBEDEM_OK &&
                         elem_status == TUBEDEM_OK;
         ti++) {
      const td_tube *tb = &w->tubes[ti];
      if (tb->generation & 1u)
        elem_status = tubedem_i_tube_element_contacts(w, tl, tb);
    }
  }
  tl->status = joint_status != TUBEDEM_OK ? joint_status : elem_status;
}

/* Thread t's share of the pair list: geometry and contact law, into its
 * own list of contacts (in pair order). Reads w->ends of any segment. */
static void pair_contacts_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  tl->n_pc = 0;
  if (!w->def.tube_contact)
    return;
  const tubedem_body_state *seg = w->seg[1];
  size_t lo, hi;
  td_share(w->bp.n_pairs, t, nt, &lo, &hi);
  /* In chunks: the geometry of every pair, then one contact-law call for
   * the chunk's touching pairs, so that both run several pairs per vector
   * register (simd/capsule_lanes.inl, simd/contact_lanes.inl: the same bits as one by
   * one), then the records in pair order. */
  enum { CHUNK = 64 };
  tubedem_contact_geometry gc[CHUNK];
  tubedem_contact_input in[CHUNK];
  tubedem_contact_output out[CHUNK];
  uint32_t hit[CHUNK];
  _Static_assert(sizeof(td_pair) == 2 * sizeof(uint32_t), "td_pair: a, b packed");
  for (size_t p0 = lo; p0 < hi; p0 += CHUNK) {
    const size_t m = hi - p0 < CHUNK ? hi - p0 : CHUNK;
    tubedem_i_simd()->capsule_pairs(w->ends, w->radius, &w->bp.pairs[p0].a, m, gc);
    size_t nh = 0;
    for (size_t q = 0; q < m; q++) {
      w->bp.pslot[p0 + q].on = 0;
      if (!(gc[q].overlap > 0))
        continue;
      uint32_t a = w->bp.pairs[p0 + q].a, b = w->bp.pairs[p0 + q].b;
      tubedem_contact_input_make(&gc[q], &seg[a], w->radius[a], w->mass[a].mass, w->kdent[a],
                                 w->cdent[a], &seg[b], w->radius[b], w->mass[b].mass, w->kdent[b],
                                 w->cdent[b], &in[nh]);
      hit[nh++] = (uint32_t)q;
    }
    if (nh == 0)
      continue;
    tubedem_status s = tubedem_contact_evaluate(w->def.tube_contact, nh, in, out);
    if (s != TUBEDEM_OK) {
      tl->status = s;
      return;
    }
    if (!td_tl_grow(w, (void **)&tl->pc, &tl->cap_pc, tl->n_pc + nh, sizeof *tl->pc)) {
      tl->status = TUBEDEM_E_NOMEM;
      return;
    }
    for (size_t h = 0; h < nh; h++) {
      size_t p = p0 + hit[h];
      td_pslot *slot = &w->bp.pslot[p];
      v3_copy(slot->point, in[h].point);
      v3_copy(slot->force, out[h].force);
      slot->on = 1;
      td_contact *c = &tl->pc[tl->n_pc++];
      c->rec.a.kind = TUBEDEM_BODY_SEGMENT;
      c->rec.a.index = w->bp.pairs[p].a;
      c->rec.b.kind = TUBEDEM_BODY_SEGMENT;
      c->rec.b.index = w->bp.pairs[p].b;
      v3_copy(c->rec.point, in[h].point);
      v3_copy(c->rec.normal, in[h].normal);
      v3_copy(c->rec.force, out[h].force);
      c->rec.overlap = in[h].overlap;
      c->energy = out[h].energy;
    }
  }
}

/* Whether the pair list must be rebuilt before the pairs are evaluated,
 * from the threads' displacements when the drift ran in this pass (every
 * thread reads the same values after the barrier, so all agree). */
static int rebuild_due(const tubedem_world *w)
{
  if (!w->fuse_drift)
    return w->bp.rebuild_now;
  double moved = w->bp.valid ? 0.0 : INFINITY;
  for (int t = 0; t < w->nthreads; t++)
    if (!(w->tl[t].moved <= moved))
      moved = w->tl[t].moved;
  return w->bp.tube_contacts_now && td_pairs_stale(w, moved);
}

static void forces_part(tubedem_world *w, int t, int nt)
{
  own_forces_part(w, t, nt);
  /* every segment's ends are written before the pairs read them. Only in a
   * team of our own: with one thread td_run_parallel() calls us outside any
   * region, and an orphaned barrier would then bind to the host's team if
   * the host steps worlds from inside its own parallel region (one world
   * per thread is allowed), stalling or breaking it. */
  if (nt > 1) {
    TD_BARRIER();
  }
  if (w->tl[t].status == TUBEDEM_OK && !rebuild_due(w))
    pair_contacts_part(w, t, nt);
}

static void pairs_part(tubedem_world *w, int t, int nt)
{
  w->tl[t].status = TUBEDEM_OK;
  pair_contacts_part(w, t, nt);
}


/*
 * Thread t's end of a force evaluation: its tube-tube contact records into
 * the world's list at its offset, then for each segment it owns the
 * tube-tube contacts in pair order (the order of the public kernels' serial
 * loop, so the same sums), then, when the step asks, the second half kick
 * and the finiteness check. The segment range is the drift's and the
 * kick's, so a thread touches the rows it already has in cache.
 */
static void finish_part(tubedem_world *w, int t, int nt)
{
  td_tl *tl = &w->tl[t];
  if (tl->n_pc)
    memcpy(w->contacts[1] + tl->pc_off, tl->pc, tl->n_pc * sizeof *tl->pc);
  tubedem_body_state *s1 = w->seg[1];
  tubedem_body_force *f = w->force[1];
  const uint32_t *sps = w->bp.seg_pairs_start, *sp = w->bp.seg_pairs;
  const int scatter = w->bp.n_pairs > 0;
  size_t lo, hi;
  td_share(w->n_seg, t, nt, &lo, &hi);
  tl->bad = SIZE_MAX;
  if (scatter) {
    for (size_t i = lo; i < hi; i++)
      for (uint32_t k = sps[i]; k < sps[i + 1]; k++) {
        const td_pslot *sl = &w->bp.pslot[sp[k]];
        if (sl->on)
          td_contact_scatter_one(sl->point, sl->force, w->bp.pairs[sp[k]].b == i ? 1.0 : -1.0, &s1[i],
                                 &f[i]);
      }
  }
  if (w->finish_kick && hi > lo)
    tubedem_i_step_second_half(w, tl, lo, hi);
}

/* (world_private.h) */
tubedem_status tubedem_i_compute_forces(tubedem_world *w, double moved, int kick, int drift)
{
  if (!tubedem_i_world_tl_reserve(w))
    return TUBEDEM_E_NOMEM;
  const int nt = w->nthreads;
  TD_TRY(tubedem_i_element_cache_fill(w));
  TD_TRY(tubedem_i_reach_cache_prepare(w));
  int tube_contacts = w->def.tube_contact != NULL && w->n_seg >= 2;
  w->fuse_drift = drift;
  w->bp.tube_contacts_now = tube_contacts;
  /* with the drift in this pass, decided in it (rebuild_due) */
  w->bp.rebuild_now = !drift && tube_contacts && td_pairs_stale(w, moved);
  if (!tube_contacts)
    w->bp.n_pairs = 0;
  /* reset here, not only in the workers: OpenMP may start fewer threads
   * than asked (nesting, thread limits), and an entry no thread touched
   * must then count nothing */
  for (int t = 0; t < nt; t++) {
    w->tl[t].n_pc = 0;
    w->tl[t].n_hits = 0;
    w->tl[t].status = TUBEDEM_OK;
  }
  td_run_parallel(w, forces_part);
  w->bp.rebuild_now = rebuild_due(w);
  w->fuse_drift = 0;
  for (int t = 0; t < nt; t++)
    if (w->tl[t].status != TUBEDEM_OK)
      return w->tl[t].status;
  if (w->bp.rebuild_now) {
    /* the ends are current now: build, then evaluate the pairs */
    TD_TRY(tubedem_i_broadphase_rebuild(w));
    td_run_parallel(w, pairs_part);
    for (int t = 0; t < nt; t++)
      if (w->tl[t].status != TUBEDEM_OK)
        return w->tl[t].status;
  }

  /* One thread from here: the shared sums in the documented order. */
  size_t total = 0;
  for (int t = 0; t < nt; t++)
    total += w->tl[t].n_hits + w->tl[t].n_pc;
  if (!tubedem_i_grow(&w->alloc, (void **)&w->contacts[1], &w->cap_contacts[1], total, sizeof *w->contacts[1]))
    return TUBEDEM_E_NOMEM;
  w->n_contacts[1] = 0;
  td_contact *rec = w->contacts[1];
  /* element by element, each in segment order (the threads' shares are in
   * segment order) */
  for (size_t ei = 0; ei < w->n_elements; ei++) {
    td_element *el = &w->elements[ei];
    v3_set(el->force[1], 0, 0, 0);
    v3_set(el->torque[1], 0, 0, 0);
    for (int t = 0; t < nt; t++) {
      const td_tl *tl = &w->tl[t];
      for (size_t h = 0; h < tl->n_hits; h++) {
        const td_hit *x = &tl->hits[h];
        if (x->elem != ei)
          continue;
        v3_add(el->force[1], el->force[1], x->fe);
        /* torque about the element's position */
        v3_add(el->torque[1], el->torque[1], x->fe + 3);
        rec[w->n_contacts[1]++] = x->c;
      }
    }
  }
  /* tube-tube contacts: each thread copies its records (in pair order) and
   * scatters onto the segments it owns, then kicks them if asked */
  size_t off = w->n_contacts[1];
  for (int t = 0; t < nt; t++) {
    w->tl[t].pc_off = off;
    off += w->tl[t].n_pc;
  }
  w->n_contacts[1] = off;
  w->finish_kick = kick;
  for (int t = 0; t < nt; t++)
    w->tl[t].ahead_moved = 0.0;
  td_run_parallel(w, finish_part);
  if (kick && w->ahead.make) {
    double m = 0.0;
    for (int t = 0; t < nt; t++)
      if (!(w->tl[t].ahead_moved <= m))
        m = w->tl[t].ahead_moved;
    w->ahead.moved = m;
  }
  return TUBEDEM_OK;
}

