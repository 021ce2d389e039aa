/*
 * The world's threads (OpenMP, world def `threads`): the per-thread scratch
 * of a force evaluation and of the pair-list build, how a pass runs on the
 * threads, each thread's share of the items, and the growth of per-thread
 * buffers.
 *
 * Each parallel pass writes only what its thread owns (its segments' force
 * rows, its tubes' joints, its own list of contacts); what several bodies
 * share (element totals, both ends of a tube-tube contact, the contact
 * list) is formed afterwards by one thread in host.h's order. Every force
 * is thus the same sum in the same order for any thread count, and results
 * are bit-identical.
 */
#ifndef TUBEDEM_WORLD_PARALLEL_H
#define TUBEDEM_WORLD_PARALLEL_H

#ifdef _OPENMP
#include <omp.h>
#endif

#include "world/world_private.h"

/* An element contact as a thread records it, for the element totals. */
typedef struct td_hit {
  td_contact c; /* record of an element contact */
  double fe[6]; /* force and torque the element received */
  uint32_t elem;
} td_hit;

typedef struct td_tl {
  td_hit *hits; /* element contacts of the segments this thread owns, segment by segment */
  size_t n_hits, cap_hits;
  td_contact *pc; /* tube-tube contacts of this thread's share of the pair list, in order */
  size_t n_pc, cap_pc;
  size_t pc_off; /* where they go in the world's list */
  td_pair *pairs; /* pair-list build: pairs (i, j) of this thread's i range, sorted */
  size_t n_pairs, cap_pairs;
  uint32_t *cand; /* candidates of one segment during the build */
  size_t cap_cand;
  tubedem_joint_input *jin; /* joint inputs of the tubes being evaluated */
  size_t cap_jin;
  tubedem_joint_kinematics *kin; /* and their kinematics */
  size_t cap_kin;
  /* that tube's element contacts, found but not yet evaluated */
  tubedem_contact_input *ein;
  tubedem_contact_output *eout;
  uint32_t *epend; /* segment, element of each */
  size_t n_ep, cap_ein, cap_eout, cap_epend;
  tubedem_status status;
  size_t bad;         /* first segment that left finite values (SIZE_MAX: none) */
  double moved;       /* largest displacement measure since the last build */
  double ahead_moved; /* the same, of its share of the drift done ahead */
  char pad[64];       /* keeps neighbouring threads' counters off one cache line */
} td_tl;

#ifdef _OPENMP
#define TD_THREAD() omp_get_thread_num()
#define TD_NTHREADS() omp_get_num_threads()
#define TD_BARRIER() _Pragma("omp barrier")
#else
#define TD_THREAD() 0
#define TD_NTHREADS() 1
#define TD_BARRIER() ((void)0)
#endif

/* Run fn(w, thread, threads) on the world's threads; with one thread, no
 * OpenMP region at all (nothing to start, and the same code path). fn may
 * use TD_BARRIER() only when threads > 1 (see forces.c's forces_part). */
typedef void (*td_par_fn)(tubedem_world *w, int t, int nt);
static inline void td_run_parallel(tubedem_world *w, td_par_fn fn)
{
  int nt = w->nthreads;
  if (nt <= 1) {
    fn(w, 0, 1);
    return;
  }
#ifdef _OPENMP
#pragma omp parallel num_threads(nt)
  fn(w, TD_THREAD(), TD_NTHREADS());
#else
  fn(w, 0, 1);
#endif
}

/* Contiguous share [*lo, *hi) of n items for thread t of nt: thread order is
 * item order, which the serial gathers rely on. */
static inline void td_share(size_t n, int t, int nt, size_t *lo, size_t *hi)
{
  *lo = n * (size_t)t / (size_t)nt;
  *hi = n * (size_t)(t + 1) / (size_t)nt;
}

/* Grow a per-thread buffer. The world's allocator is called one thread at a
 * time (world.h says so); buffers persist, so this is rare after the first
 * steps. */
static inline int td_tl_grow(tubedem_world *w, void **p, size_t *cap, size_t need, size_t sz)
{
  if (need <= *cap)
    return 1;
  int ok;
#ifdef _OPENMP
  /* unnamed: a named critical section makes GCC emit a global lock symbol
   * (.gomp_critical_user_<name>) that the shared library would export */
#pragma omp critical
#endif
  ok = tubedem_i_grow(&w->alloc, p, cap, need, sz);
  return ok;
}

#endif
