/*
 * A variant's tail: one batch of TD_W lanes for exactly TD_TAIL_N items.
 * Every tail unit is this file compiled with its own TD_W, TD_TAIL_N,
 * TD_NARROWER (what takes the other counts: the variant below),
 * TD_TAIL_NAME (the table's name) and TD_TAIL_VARIANT (the variant's name),
 * set by isa/tail.c.in, from which CMakeLists.txt generates avx2_t3 (4
 * lanes, 3 items) and avx512_t5 to _t7 (8 lanes, 5 to 7 items). Lanes
 * TD_TAIL_N.. repeat the last row (lanes.inl, TD_ROW): the same bits,
 * stored again. Only rows 0..TD_TAIL_N - 1 are read or written. For a
 * bending test's tube (7 segments, 6 joints) each batched pass of the step
 * is then one batch of eight where AVX2 took a batch of four and a
 * moved-back one, or one of four and one of two; so for each tube of a
 * pile of seven-segment tubes in the passes taken tube by tube; and its
 * three element contacts one batch of four where SSE2 took two of two.
 * tests/test_batch.c compares every count against the scalar kernels.
 *
 * The batch functions of the templates are not used here: they loop by
 * TD_W and move their last batch back, which needs TD_W rows.
 */
/* their batch functions (and those they call) are left unused */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "simd/batches.inl"
#pragma GCC diagnostic pop

/* the rows of the lanes set in `lanes` */
static inline unsigned tail_rows(unsigned lanes)
{
  unsigned r = 0;
  for (unsigned l = 0; l < TD_W; l++)
    if ((lanes >> l) & 1u)
      r |= 1u << TD_ROW(l);
  return r;
}

static inline size_t tail_first(unsigned rows, size_t n) { return rows ? (size_t)__builtin_ctz(rows) : n; }

static void kick_drift_tail(const tubedem_body_state *s0, const tubedem_body_force *f0, const td_body_inv *m,
                            double dt, tubedem_body_state *s1, size_t n)
{
  if (n != TD_TAIL_N) {
    TD_NARROWER.kick_drift(s0, f0, m, dt, s1, n);
    return;
  }
  unsigned redo = tail_rows(kick_drift_lanes(s0, f0, m, dt, s1));
  for (size_t i = 0; redo; i++, redo >>= 1)
    if (redo & 1u)
      kick_drift_one(&s0[i], &f0[i], &m[i], dt, &s1[i]);
  vleave();
}

static size_t kick_check_tail(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m, size_t n)
{
  if (n != TD_TAIL_N)
    return TD_NARROWER.kick_check(s, f, m, n);
  const unsigned bad = tail_rows(kick_check_lanes(s, f, m));
  vleave();
  return tail_first(bad, n);
}

static size_t kick_check_drift_tail(tubedem_body_state *s, const tubedem_body_force *f, const td_body_inv *m,
                                    double dt, tubedem_body_state *s_next, size_t n)
{
  if (n != TD_TAIL_N)
    return TD_NARROWER.kick_check_drift(s, f, m, dt, s_next, n);
  unsigned b;
  unsigned redo = tail_rows(kick_check_drift_lanes(s, f, m, dt, s_next, 0u, &b));
  const unsigned bad = tail_rows(b);
  /* as kick_check_drift_batch: from s as the kick left it */
  for (size_t i = 0; redo; i++, redo >>= 1)
    if (redo & 1u)
      kick_drift_one(&s[i], &f[i], &m[i], dt, &s_next[i]);
  vleave();
  return tail_first(bad, n);
}

static void segment_setup_tail(const tubedem_body_state *seg, size_t n, double half, const double *gmass,
                               const double *g, tubedem_body_force *f, double *ends)
{
  if (n != TD_TAIL_N) {
    TD_NARROWER.segment_setup(seg, n, half, gmass, g, f, ends);
    return;
  }
  segment_setup_lanes(seg, half, gmass, g, f, ends);
  vleave();
}

/* n segments: n - 1 joints */
static void joint_inputs_tail(const tubedem_body_state *seg, size_t n, double S, tubedem_joint_input *in)
{
  if (n != TD_TAIL_N + 1) {
    TD_NARROWER.joint_inputs(seg, n, S, in);
    return;
  }
  joint_input_lanes(seg, S, in);
  vleave();
}

static void joint_kin_tail(const tubedem_joint_input *in, size_t n, tubedem_joint_kinematics *kin)
{
  if (n != TD_TAIL_N) {
    TD_NARROWER.joint_kinematics(in, n, kin);
    return;
  }
  joint_kin_lanes(in, kin);
  for (size_t i = 0; i < n; i++)
    kin[i].input = &in[i];
  vleave();
}

/* As section_finish_batch for one batch. In place (state_in == state_out)
 * is safe: every lane's state is loaded before any is stored, and the
 * lanes of one row store the same values. */
static int section_finish_tail(const tubedem_bending_params *p, const double *cs2, const tubedem_joint_def *def,
                               int features, size_t count, const tubedem_joint_kinematics *kin,
                               const void *state_in, void *state_out, tubedem_joint_output *out)
{
  if (count != TD_TAIL_N)
    return TD_NARROWER.section_finish(p, cs2, def, features, count, kin, state_in, state_out, out);
  td_section_consts sc;
  td_section_prepare(p, def, &sc);
  /* P > 1: the energy by quadrature, not rendered (the narrower variant hands it on too) */
  if ((features & TD_SEC_OVAL) && sc.P > 1.0)
    return TD_NARROWER.section_finish(p, cs2, def, features, count, kin, state_in, state_out, out);
  const int buckle = (features & TD_SEC_BUCKLE) != 0;
  const double *si = buckle ? (const double *)state_in : NULL;
  double *so = buckle ? (double *)state_out : NULL;
  td_pitch pt = td_pitch_start(cs2);
  const int finite = section_renders(p, buckle, kin, si)
                         ? section_finish_lanes(p, def, features, &sc, kin, si, so, out)
                         : section_finish_lanes_gen(p, def, features, &sc, &pt, kin, si, so, out);
  vleave();
  return finite;
}

static void capsule_pairs_tail(const double *ends, const double *rad, const uint32_t *ab, size_t n,
                               tubedem_contact_geometry *g)
{
  if (n != TD_TAIL_N) {
    TD_NARROWER.capsule_pairs(ends, rad, ab, n, g);
    return;
  }
  capsule_pairs_one(ends, rad, ab, g);
  vleave();
}

static void contact_linear_tail(const tubedem_contact_params *p, size_t n, const tubedem_contact_input *in,
                                tubedem_contact_output *out)
{
  if (n != TD_TAIL_N) {
    TD_NARROWER.contact_linear(p, n, in, out);
    return;
  }
  contact_linear_lanes(p, in, out);
  vleave();
}

/* the kernels the variants' batches do not hand on: the narrower one's */
static void section_fwd(const tubedem_bending_params *p, const tubedem_joint_def *def, int features, size_t count,
                        const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                        tubedem_joint_output *out)
{
  TD_NARROWER.section(p, def, features, count, kin, state_in, state_out, out);
}
static int joint_finish_fwd(const tubedem_joint_def *def, size_t n, const tubedem_joint_kinematics *kin,
                            tubedem_joint_output *out)
{
  return TD_NARROWER.joint_finish(def, n, kin, out);
}
static void element_reach_fwd(const double *ec, size_t ne, const tubedem_body_state *seg, size_t n, double sreach,
                              uint64_t *mask)
{
  TD_NARROWER.element_reach(ec, ne, seg, n, sreach, mask);
}

const td_simd_ops TD_TAIL_NAME = {
    .name = TD_TAIL_VARIANT,
    .kick_drift = kick_drift_tail,
    .joint_kinematics = joint_kin_tail,
    .capsule_pairs = capsule_pairs_tail,
    .section = section_fwd,
    .joint_finish = joint_finish_fwd,
    .contact_linear = contact_linear_tail,
    .element_reach = element_reach_fwd,
    .kick_check = kick_check_tail,
    .joint_inputs = joint_inputs_tail,
    .segment_setup = segment_setup_tail,
    .kick_check_drift = kick_check_drift_tail,
    .section_finish = section_finish_tail,
};
