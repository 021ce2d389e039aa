/*
 * Internal to src/world/: the world's private struct and what its
 * translation units share. Which file owns what:
 *
 *   world.c            create, destroy, threads, read-back, memory helpers
 *   tubes.c            the world's tubes and their segment, joint and state rows
 *   elements.c         machine elements
 *   broadphase.c       the tube-tube pair list (Verlet list on a grid)
 *   element_contacts.c segment-element contacts, the element cache, the
 *                      reach masks kept per tube
 *   forces.c           a force evaluation: its passes and their order
 *   step.c             the step: the integrator's two halves, commit, callbacks
 *   timestep.c         the critical time step
 *   state.c            the state blob (save, load)
 *   parallel.h         the threads' scratch and how a pass runs on them
 *   tube_def.c         a tube's def and derived properties (host.h)
 *   host.c             host.h's kernels: bodies, joints, contacts
 *
 * Storage. Segments of all tubes live in flat arrays (poses, forces,
 * masses, contact properties), tube after tube, so that the step streams
 * through memory and a segment has one world-wide index for contacts and
 * output. Joint outputs and joint law states are flat too. Every per-step
 * array is held twice ([0] committed, [1] trial): a step computes the trial
 * copy from the committed one and swaps only when everything is finite, so
 * a failed step leaves the world exactly as it was, and plastic joint
 * memory is not advanced by a step that did not happen.
 */
#ifndef TUBEDEM_WORLD_WORLD_PRIVATE_H
#define TUBEDEM_WORLD_WORLD_PRIVATE_H

#include <stdint.h>

#include "core/alloc.h"
#include "core/mathx.h"
#include "kernels/body.h"
#include "kernels/reach.h"
#include "tubedem/host.h"
#include "tubedem/world.h"

typedef struct td_tube {
  uint32_t generation; /* odd while alive */
  tubedem_tube_def def;
  tubedem_tube_info info;
  tubedem_joint_law *own_law; /* when kb or cb were derived; else NULL */
  size_t seg0, nseg;          /* into the segment arrays */
  size_t joint0, njoint;      /* into the joint arrays */
  size_t state0, state_size;  /* byte offset into the joint-state arrays, bytes per joint */
} td_tube;

typedef struct td_element {
  uint32_t generation; /* odd while alive */
  tubedem_element_def def;
  tubedem_body_state state[2];
  double force[2][3], torque[2][3];
} td_element;

typedef struct td_pair {
  uint32_t a, b; /* segment indices, a < b */
} td_pair;

/* A tube-tube contact's force where the scatter finds it. */
typedef struct td_pslot {
  double point[3];
  double force[3]; /* on body b */
  int on;
} td_pslot;

/* A segment as the broad phase scans it: what the bounding-sphere test
 * needs, copied in bucket order so that a bucket's segments sit together in
 * memory instead of scattered over the segment arrays. */
typedef struct td_item {
  double pos[3];
  double reach;    /* bounding radius */
  int32_t cell[3];
  uint32_t seg;
  uint32_t tube;
} td_item;

typedef struct td_contact {
  tubedem_contact_record rec;
  double energy;
} td_contact;

/*
 * The broad phase (broadphase.c): the Verlet list of tube-tube pairs,
 * every pair whose capsules were within skin + contact_margin when it was
 * built at positions ref, valid while no segment moved more than half the
 * skin; and the grid it is built from.
 */
typedef struct td_broadphase {
  td_pair *pairs;
  size_t n_pairs, cap_pairs;
  /* per pair of the list, this evaluation's contact (on = 0: not touching),
   * and each segment's pairs in pair order (CSR: seg_pairs[seg_pairs_start[i]
   * ...]), so that threads scatter onto the segments they own */
  td_pslot *pslot;
  size_t cap_pslot;
  uint32_t *seg_pairs_start, *seg_pairs;
  size_t cap_spstart, cap_sp;
  uint32_t *bucket_start;
  td_item *bucket_items;
  int32_t *cell; /* 3 per segment (the world's segment capacity) */
  size_t cap_buckets, cap_items;
  size_t n_buckets;
  /* a dense grid over the cells the segments occupy (1 cell of padding all
   * round) when it is small enough, else hashed buckets (dense_n[0] == 0) */
  int32_t dense_lo[3];
  uint32_t dense_n[3];
  double skin;
  double *ref; /* 6 per segment: centre and axis at the last build */
  int valid;
  int rebuild_now;       /* this evaluation rebuilds the list */
  int tube_contacts_now; /* this evaluation has tube-tube contacts at all */
  uint64_t n_builds;
} td_broadphase;

/*
 * Element reach masks kept per tube (element_contacts.c): each tube's
 * masks, taken with its reach grown by skin, hold while none of its segment
 * centres has moved skin / 2 from ref and no element skin / 4 from eref
 * (nor turned at all), each with some room for rounding; gen[t] ==
 * generation marks tube t's as taken since the elements' references and
 * every change of the world. Of the changes, adding or removing an element
 * needs the new generation (an element added where one was removed has not
 * moved); the others (tubes, poses, segments, a loaded state) move
 * something or change a count, which the checks see anyway. mask: block b
 * of 64 elements, segment i at b * n_seg + i.
 */
typedef struct td_reach_cache {
  int on; /* 1; 0 for tests: taken afresh every evaluation */
  uint64_t generation;
  double skin;
  size_t nseg, ne, ntubes;
  uint64_t *mask;
  size_t cap_mask;
  double *ref; /* 3 per segment */
  size_t cap_ref;
  uint64_t *gen; /* per tube */
  size_t cap_gen;
  double *eref; /* 7 per element: position, orientation */
  size_t cap_eref;
} td_reach_cache;

/*
 * The next step's first half kick and drift, done ahead by the end of this
 * one while each body is in registers (step.c): the trial state it starts
 * from, valid for the step after step number `steps` if nothing was
 * changed in between (refresh_forces runs after any change and clears it)
 * and dt is `dt`. moved: its displacement measure since the pair list was
 * built.
 */
typedef struct td_drift_ahead {
  tubedem_body_state *seg; /* the world's segment capacity */
  int on;                  /* drift ahead at all (1; 0 for tests comparing the two) */
  int make;                /* this force evaluation drifts ahead */
  int valid;
  uint64_t steps, n;       /* n: steps that started from one */
  double dt, moved;
} td_drift_ahead;

struct td_tl; /* per-thread scratch (parallel.h) */

struct tubedem_world {
  tubedem_world_def def;
  tubedem_allocator alloc;
  char message[TUBEDEM_ERROR_MESSAGE_SIZE];
  int locked;
  double warned_dt; /* the dt last warned about (STABILITY_WARN) */

  double time;
  uint64_t steps;
  tubedem_step_callbacks cb;
  int have_cb;

  td_tube *tubes;
  size_t n_tubes, cap_tubes; /* slots, including dead ones */

  td_element *elements;
  size_t n_elements, cap_elements;

  /* segments */
  size_t n_seg, cap_seg;
  tubedem_body_state *seg[2];
  tubedem_body_force *force[2];
  tubedem_body_mass *mass;
  td_body_inv *minv; /* masses prepared for the integrator's half step minv_h */
  double minv_h;      /* NAN: stale (tubes added, dt changed) */
  double *radius, *kdent, *cdent, *gmass;
  uint32_t *seg_tube; /* tube slot of each segment */
  double *ends;       /* 6 per segment: capsule ends of the trial state */

  /* joints */
  size_t n_joint, cap_joint;
  tubedem_joint_output *jout[2];
  size_t state_bytes, cap_state;
  unsigned char *jstate[2];

  /* contacts of the last committed step [0] and of the trial [1] */
  td_contact *contacts[2];
  size_t n_contacts[2], cap_contacts[2];

  int finish_kick; /* the force evaluation ends with the second half kick */
  int fuse_drift;  /* the force evaluation starts with the first half kick and drift */
  int dirty;       /* the stored forces are not those of the committed state */
  double crit_dt;  /* cached; NAN when stale */
  tubedem_status crit_status;

  /* parallel step */
  int nthreads;       /* resolved from def.threads */
  struct td_tl *tl;   /* per-thread scratch, cap_tl entries */
  int cap_tl;
  double *elem_cache; /* TD_EC per element, once per force evaluation: axis
                       * (a plane's normal), bounding radius, a cylinder's
                       * axis ends, and what the reach test reads
                       * (kernels/reach.h's TD_ER_*) */
  size_t cap_elem_cache;

  td_broadphase bp;
  td_reach_cache rc;
  td_drift_ahead ahead;
};

/* doubles per element in elem_cache; the layout is kernels/reach.h's TD_ER_* */
enum { TD_EC = TD_ER_SIZE };

/* ---- world.c: errors and memory ---------------------------------------- */

/* Keep the message for tubedem_world_last_error, pass it to the log
 * callback, return s. */
tubedem_status tubedem_i_world_error(tubedem_world *w, tubedem_status s, const char *fmt, ...)
    TUBEDEM_PRINTF(3, 4);
/* The same with an error report's status and message. */
tubedem_status tubedem_i_world_from_err(tubedem_world *w, const tubedem_error *e);

/* Grow *p (elements of size sz) to hold at least need, doubling; 0 on no
 * memory (then *p and *cap are as they were). */
int tubedem_i_grow(const tubedem_allocator *a, void **p, size_t *cap, size_t need, size_t sz);
/* The same, its old contents dropped and the whole array zeroed. */
int tubedem_i_grow_zeroed(const tubedem_allocator *a, void **p, size_t *cap, size_t need, size_t sz);

/* Scratch entries for the world's threads (parallel.h); 0 on no memory. */
int tubedem_i_world_tl_reserve(tubedem_world *w);

/* A call that would change the world, made from a step callback: refused. */
#define TD_LOCKED_CHECK(w)                                                                         \
  do {                                                                                             \
    if (!(w))                                                                                      \
      return TUBEDEM_E_INVALID;                                                                    \
    if ((w)->locked)                                                                               \
      return tubedem_i_world_error((w), TUBEDEM_E_LOCKED,                                          \
                                   "%s: the world is stepping (called from a step callback)",     \
                                   __func__);                                                      \
  } while (0)

/* ---- tubes.c ------------------------------------------------------------ */

/* The per-segment arrays, for growing them together and for the memory
 * count (tubedem_world_get_stats). */
typedef struct td_arr {
  void **ptr;
  size_t elem;
} td_arr;
enum { TD_SEGMENT_ARRAYS_MAX = 16 };
/* Fills a[0..n) and returns n (at most TD_SEGMENT_ARRAYS_MAX). */
int tubedem_i_world_segment_arrays(tubedem_world *w, td_arr *a);

/* ---- broadphase.c ------------------------------------------------------- */

/* Rebuild the pair list at the trial state seg[1] (w->ends current). */
tubedem_status tubedem_i_broadphase_rebuild(tubedem_world *w);

/* The list stays valid while no core point moved more than half the skin:
 * two capsules that were farther apart than the skin then still do not
 * touch. 0.45 instead of 0.5 leaves room for rounding. */
static inline int td_pairs_stale(const tubedem_world *w, double moved)
{
  double lim = 0.45 * w->bp.skin;
  return !w->bp.valid || !(moved <= lim * lim);
}

/*
 * How far segment i's axis (the core of its capsule) may have moved since
 * the list was built, squared and doubled: every point of the core moved by
 * at most |dpos| + S/2 |daxis|, and (a + b)^2 <= 2 (a^2 + b^2).
 */
static inline double td_moved_measure(const tubedem_world *w, size_t i, const tubedem_body_state *s)
{
  double n[3], dp[3], dn[3];
  td_axis_of(s->rot, n);
  v3_sub(dp, s->pos, &w->bp.ref[6 * i]);
  v3_sub(dn, n, &w->bp.ref[6 * i + 3]);
  double hs = 0.5 * w->tubes[w->seg_tube[i]].info.segment_length;
  return 2.0 * (v3_dot(dp, dp) + hs * hs * v3_dot(dn, dn));
}

/* The largest of moved and the displacement measures of segments a..b-1
 * at states s (indexed as the segments) since the list was built, when
 * there is a list to keep valid; else moved. NaN counts as infinite: the
 * list is rebuilt, and the step fails later. Inline: the step's two halves
 * call it per block of segments, and the measure runs per segment. */
static inline double td_moved_max(const tubedem_world *w, size_t a, size_t b, const tubedem_body_state *s,
                                  double moved)
{
  if (!(w->bp.valid && w->def.tube_contact != NULL))
    return moved;
  for (size_t i = a; i < b; i++) {
    double m = td_moved_measure(w, i, &s[i]);
    if (!(m <= moved))
      moved = isnan(m) ? INFINITY : m;
  }
  return moved;
}

/* ---- element_contacts.c ------------------------------------------------- */

struct td_tl;
/* The element cache (elem_cache) of the trial state, once per evaluation. */
tubedem_status tubedem_i_element_cache_fill(tubedem_world *w);
/* The reach masks' references and generation, once per evaluation (one
 * thread, after the element cache). */
tubedem_status tubedem_i_reach_cache_prepare(tubedem_world *w);
/* The element contacts of tube tb's segments, onto their forces and into
 * the thread's records. */
tubedem_status tubedem_i_tube_element_contacts(tubedem_world *w, struct td_tl *tl, const td_tube *tb);

/* ---- forces.c ----------------------------------------------------------- */

/*
 * All forces at the trial state seg[1]: gravity, joints (updating trial
 * joint states), element contacts, tube-tube contacts, added onto each body
 * in that order. Fills force[1], jout[1], jstate[1], contacts[1] and the
 * elements' force[1]. moved: the largest displacement measure of the trial
 * state since the pair list was built (INFINITY: unknown). drift: the
 * evaluation starts with the step's first half (tubedem_i_step_first_half)
 * for each chunk of tubes; kick: it ends with the second half
 * (tubedem_i_step_second_half) for each thread's segments.
 */
tubedem_status tubedem_i_compute_forces(tubedem_world *w, double moved, int kick, int drift);

/* ---- step.c: the integrator's two halves ------------------------------- */

/* The first half: half kick with the committed forces and drift of tubes
 * t0..t1's segments into the trial state, and their largest displacement
 * since the pair list was built into tl->moved. */
void tubedem_i_step_first_half(tubedem_world *w, struct td_tl *tl, size_t t0, size_t t1);
/* The second half: half kick of segments lo..hi with their new forces, the
 * finiteness check (tl->bad) and, when the step drifts ahead, the next
 * step's first half into the drift-ahead state (tl->ahead_moved). */
void tubedem_i_step_second_half(tubedem_world *w, struct td_tl *tl, size_t lo, size_t hi);

/* ---- host.c ------------------------------------------------------------- */

/* tubedem_tube_joint_forces (host.h) after its inputs (work_in) and their
 * kinematics (kin) were computed: the joints' evaluation and the scatter
 * onto the tube's segments. */
tubedem_status tubedem_i_tube_joint_forces_kin(const tubedem_tube_info *info, size_t n,
                                               const tubedem_body_state *seg, const void *state_in,
                                               void *state_out, const tubedem_joint_input *work_in,
                                               const tubedem_joint_kinematics *kin,
                                               tubedem_joint_output *work_out, tubedem_body_force *forces);

#endif
