/*
 * The joint kernel (joint_law.h): the joint def, kinematics of two disks,
 * the mapping of a generalised moment to torques, the def's own
 * spring-dampers, and the law objects with their evaluation. Which laws
 * are built in is not known here: a law object is made with the fused
 * kernel its creator hands over (joint_internal.h), and
 * tubedem_joint_law_create, which knows the built-in laws, lives with them
 * (laws/builtin.c).
 *
 * Why a rotation-vector formulation: a law's energy is a function of the
 * relative rotation phi = log(R_a^T R_b). A world rotation d(theta) of body B
 * changes phi by J_l(phi)^-1 R_a^T d(theta) (left Jacobian of SO(3)), so the
 * torque that derives exactly from E(phi) is -R_a J_l^-T dE/dphi on B and its
 * opposite on A. Exact derivation is what lets an undamped tube conserve
 * energy and an elastic law do zero work around a closed loop; the two equal
 * and opposite couples balance angular momentum exactly.
 */
#include <string.h>

#include "core/alloc.h"
#include "core/check.h"
#include "core/mathx.h"
#include "joint/joint_internal.h"
#include "kernels/joint_kin.h"
#include "simd/simd.h"
#include "tubedem/joint_law.h"

/* Size of tubedem_joint_def in its first release; older callers are refused
 * below this, newer (longer) ones are read up to what we know. */
#define TD_JOINT_DEF_V1_SIZE sizeof(tubedem_joint_def)

struct tubedem_joint_law {
  const tubedem_joint_law_type *type;
  const td_joint_law_impl *impl; /* the law's fused kernel, or NULL */
  tubedem_allocator alloc;
  void *params; /* params_size bytes, 64-byte aligned */
  /* what impl->prepare took from the parameters once here rather than at
   * every step (the buckling laws: Eq. 11's constants) */
  int has_cache;
  double cache[TD_LAW_CACHE];
};

tubedem_status tubedem_joint_def_init(tubedem_joint_def *def, size_t struct_size)
{
  if (!def || struct_size < TD_JOINT_DEF_V1_SIZE)
    return TUBEDEM_E_INVALID;
  tubedem_joint_def d;
  memset(&d, 0, sizeof d);
  d.struct_size = sizeof d;
  d.outer_radius = 0.005;
  d.wall = 0.0005;
  d.segment_length = 0.03;
  d.n_springs = 20;
  memcpy(def, &d, sizeof d);
  return TUBEDEM_OK;
}

tubedem_status tubedem_joint_def_check(const tubedem_joint_def *def, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "joint def", def));
  if (def->struct_size < TD_JOINT_DEF_V1_SIZE)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "joint def struct_size = %zu: expected >= %zu (call tubedem_joint_def_init)",
                             def->struct_size, TD_JOINT_DEF_V1_SIZE);
  TD_TRY(td_check_pos(err, "outer_radius", def->outer_radius, "m"));
  TD_TRY(td_check_pos(err, "wall", def->wall, "m"));
  if (!(def->wall <= def->outer_radius))
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "wall = %g m: expected at most outer_radius = %g m (equal: a solid "
                             "rod, which does not flatten)",
                             def->wall, def->outer_radius);
  TD_TRY(td_check_pos(err, "segment_length", def->segment_length, "m"));
  if (def->n_springs < 1)
    return tubedem_error_set(err, TUBEDEM_E_INVALID, "n_springs = %d: expected >= 1", def->n_springs);
  TD_TRY(td_check_nonneg(err, "k_trans", def->k_trans, "N/m"));
  TD_TRY(td_check_nonneg(err, "c_trans", def->c_trans, "N s/m"));
  TD_TRY(td_check_nonneg(err, "k_twist", def->k_twist, "N m/rad"));
  TD_TRY(td_check_nonneg(err, "c_twist", def->c_twist, "N m s/rad"));
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

void tubedem_joint_kinematics_compute(const tubedem_joint_input *in, tubedem_joint_kinematics *kin)
{
  td_joint_kinematics(in, kin);
}

void tubedem_joint_apply_moment(const tubedem_joint_kinematics *kin, const double m[3],
                                tubedem_joint_output *out)
{
  double t[3];
  m3_mul_v(t, kin->torque_map, m);
  v3_axpy(out->torque_b, -1.0, t);
  v3_axpy(out->torque_a, 1.0, t);
  v3_axpy(out->moment, 1.0, m);
}

/* The law sees a zeroed output. By assignment, not field by field: GCC turns
 * the loop over a tube's joints into one call to memset for all of them,
 * which for a few hundred bytes and up stores whole vector registers (a
 * third of the instructions of a store per field). (An inline memset per
 * output would be a `rep stos`, slow to start for 176 bytes.) */
static inline void zero_output(tubedem_joint_output *o)
{
  *o = (tubedem_joint_output){0};
}

/* Kinematics are computed in blocks on the stack so that the law sees many
 * joints per call without the kernel allocating. */
enum { TD_KIN_BLOCK = 32 };

/* The law and the kernel's own springs on kinematics already computed
 * (tubedem_joint_evaluate after its kinematics; the world computes those
 * for many tubes at once). */
static int evaluate_with(const tubedem_joint_law *law, const tubedem_joint_def *def, size_t n,
                         const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                         tubedem_joint_output *out, const td_simd_ops *simd)
{
  /* a law with a fused kernel (the built-in ones: the same operations
   * fused with the kernel's springs, simd/joint_finish_lanes.inl), so the outputs
   * are stored once */
  if (law->impl)
    return law->impl->evaluate_finish(law->impl, simd, law->params, law->has_cache ? law->cache : NULL, def, n,
                                      kin, state_in, state_out, out);
  for (size_t i = 0; i < n; i++)
    zero_output(&out[i]);
  law->type->evaluate(law->params, def, n, kin, state_in, state_out, out);
  return simd->joint_finish(def, n, kin, out);
}

tubedem_status tubedem_i_joint_evaluate_kin(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                            size_t count, const tubedem_joint_kinematics *kin,
                                            const void *state_in, void *state_out, tubedem_joint_output *out)
{
  return evaluate_with(law, def, count, kin, state_in, state_out, out, tubedem_i_simd())
             ? TUBEDEM_OK
             : TUBEDEM_E_NUMERIC;
}

tubedem_status tubedem_joint_evaluate(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                      size_t count, const tubedem_joint_input *input,
                                      const void *state_in, void *state_out,
                                      tubedem_joint_output *out)
{
  if (!law || !def || (count > 0 && (!input || !out)))
    return TUBEDEM_E_INVALID;
  size_t ss = law->type->state_size;
  if (ss > 0 && count > 0 && (!state_in || !state_out))
    return TUBEDEM_E_INVALID;

  int finite = 1;
  const td_simd_ops *simd = tubedem_i_simd();
  tubedem_joint_kinematics kin[TD_KIN_BLOCK];
  for (size_t start = 0; start < count; start += TD_KIN_BLOCK) {
    size_t n = count - start < TD_KIN_BLOCK ? count - start : TD_KIN_BLOCK;
    simd->joint_kinematics(&input[start], n, kin);
    const void *sin_ = ss ? (const char *)state_in + start * ss : NULL;
    void *sout = ss ? (char *)state_out + start * ss : NULL;
    finite &= evaluate_with(law, def, n, kin, sin_, sout, &out[start], simd);
  }
  return finite ? TUBEDEM_OK : TUBEDEM_E_NUMERIC;
}

/* ------------------------------------------------------------------------ */

tubedem_status tubedem_i_joint_law_create(const tubedem_joint_law_type *type, const td_joint_law_impl *impl,
                                          const void *params, const tubedem_allocator *alloc,
                                          tubedem_joint_law **out, tubedem_error *err)
{
  TD_TRY(td_check_null(err, "type", type));
  TD_TRY(td_check_null(err, "out", out));
  if (type->struct_size < sizeof(tubedem_joint_law_type) || type->abi_version != TUBEDEM_JOINT_LAW_ABI)
    return tubedem_error_set(err, TUBEDEM_E_ABI,
                             "joint law type: struct_size = %zu, abi_version = %u: expected "
                             "struct_size >= %zu and abi_version = %u",
                             type->struct_size, (unsigned)type->abi_version,
                             sizeof(tubedem_joint_law_type), (unsigned)TUBEDEM_JOINT_LAW_ABI);
  if (!type->name || !type->check || !type->evaluate)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "joint law type '%s': %s is NULL (name, check and evaluate are "
                             "required)",
                             type->name ? type->name : "(no name)",
                             !type->name ? "name" : !type->check ? "check" : "evaluate");
  if (type->state_size > 0 && !type->init_state)
    return tubedem_error_set(err, TUBEDEM_E_INVALID,
                             "joint law type '%s': state_size = %zu needs init_state", type->name,
                             type->state_size);
  if (type->params_size > 0)
    TD_TRY(td_check_null(err, "params", params));
  tubedem_status s = type->check(params, NULL, err);
  if (s != TUBEDEM_OK)
    return s;

  tubedem_allocator a;
  tubedem_i_alloc_init(&a, alloc);
  tubedem_joint_law *law = tubedem_i_alloc(&a, sizeof *law);
  if (!law)
    return tubedem_error_set(err, TUBEDEM_E_NOMEM, "joint law: out of memory");
  law->type = type;
  law->impl = impl;
  law->alloc = a;
  if (type->params_size > 0) {
    law->params = tubedem_i_alloc(&a, type->params_size);
    if (!law->params) {
      tubedem_i_free(&a, law, sizeof *law);
      return tubedem_error_set(err, TUBEDEM_E_NOMEM, "joint law parameters: out of memory");
    }
    memcpy(law->params, params, type->params_size);
  }
  law->has_cache = impl && impl->prepare ? impl->prepare(impl, law->params, law->cache) : 0;
  *out = law;
  tubedem_error_clear(err);
  return TUBEDEM_OK;
}

void tubedem_joint_law_destroy(tubedem_joint_law *law)
{
  if (!law)
    return;
  if (law->type->destroy && law->params)
    law->type->destroy(law->params);
  tubedem_allocator a = law->alloc;
  tubedem_i_free(&a, law->params, law->type->params_size);
  tubedem_i_free(&a, law, sizeof *law);
}

const tubedem_joint_law_type *tubedem_joint_law_get_type(const tubedem_joint_law *law)
{
  return law ? law->type : NULL;
}

const void *tubedem_joint_law_get_params(const tubedem_joint_law *law) { return law ? law->params : NULL; }

const tubedem_bending_params *tubedem_i_joint_law_bending(const tubedem_joint_law *law)
{
  return law && law->impl && law->impl->bending_params ? law->params : NULL;
}

size_t tubedem_joint_law_get_state_size(const tubedem_joint_law *law)
{
  return law ? law->type->state_size : 0;
}

const char *tubedem_joint_law_get_name(const tubedem_joint_law *law) { return law ? law->type->name : NULL; }

tubedem_status tubedem_joint_law_check_def(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                           tubedem_error *err)
{
  TD_TRY(td_check_null(err, "law", law));
  TD_TRY(tubedem_joint_def_check(def, err));
  return law->type->check(law->params, def, err);
}

tubedem_status tubedem_joint_law_init_states(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                             size_t count, void *states)
{
  if (!law || !def)
    return TUBEDEM_E_INVALID;
  size_t ss = law->type->state_size;
  if (ss == 0)
    return TUBEDEM_OK;
  if (!states)
    return TUBEDEM_E_INVALID;
  for (size_t i = 0; i < count; i++)
    law->type->init_state(law->params, def, (char *)states + i * ss);
  return TUBEDEM_OK;
}

tubedem_status tubedem_joint_law_stiffness_bound(const tubedem_joint_law *law,
                                                 const tubedem_joint_def *def, double *k_rot,
                                                 double *c_rot)
{
  if (!law || !def || !k_rot || !c_rot)
    return TUBEDEM_E_INVALID;
  if (!law->type->stiffness_bound)
    return TUBEDEM_E_UNSUPPORTED;
  law->type->stiffness_bound(law->params, def, k_rot, c_rot);
  return TUBEDEM_OK;
}

tubedem_status tubedem_joint_law_springs(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                         const void *state, const double beta[2], double *xy)
{
  if (!law || !def || !beta || !xy || (law->type->state_size > 0 && !state))
    return TUBEDEM_E_INVALID;
  if (!law->type->springs)
    return TUBEDEM_E_UNSUPPORTED;
  law->type->springs(law->params, def, state, beta, xy);
  return TUBEDEM_OK;
}
