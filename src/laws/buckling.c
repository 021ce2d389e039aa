/* The buckling joint law: plastic flattening by buckling, Eqs. 10-14, capped at D - 2t, with the largest flattening kept per joint. */
#include "laws/section.h"

static tubedem_status buckling_check(const void *params, const tubedem_joint_def *def, tubedem_error *err)
{
  return tubedem_i_bending_check(params, def, TD_SEC_BUCKLE, 4, 4, err);
}

static void buckling_evaluate(const void *params, const tubedem_joint_def *def, size_t count,
                       const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                       tubedem_joint_output *out)
{
  tubedem_i_section_evaluate(params, def, TD_SEC_BUCKLE, count, kin, state_in, state_out, out);
}

static void buckling_bound(const void *params, const tubedem_joint_def *def, double *k_rot, double *c_rot)
{
  tubedem_i_section_stiffness_bound(params, def, TD_SEC_BUCKLE, k_rot, c_rot);
}

static void buckling_springs(const void *params, const tubedem_joint_def *def, const void *state,
                      const double beta[2], double *xy)
{
  tubedem_i_section_springs(params, def, TD_SEC_BUCKLE, state, beta, xy);
}

const td_section_law tubedem_i_law_buckling = {
    .impl = TD_SECTION_IMPL,
    .features = TD_SEC_BUCKLE,
    .type = {
        .struct_size = sizeof(tubedem_joint_law_type),
        .abi_version = TUBEDEM_JOINT_LAW_ABI,
        .name = "buckling",
        .params_size = sizeof(tubedem_bending_params),
        .state_size = sizeof(tubedem_buckling_state),
        .check = buckling_check,
        .init_state = tubedem_i_buckling_init_state,
        .evaluate = buckling_evaluate,
        .destroy = NULL,
        .stiffness_bound = buckling_bound,
        .springs = buckling_springs,
    },
};

const tubedem_joint_law_type *tubedem_joint_law_type_buckling(void) { return &tubedem_i_law_buckling.type; }
