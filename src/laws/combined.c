/* The combined joint law: the paper's combination: ovalisation first, then buckling (Sec. 2.2). */
#include "laws/section.h"

static tubedem_status combined_check(const void *params, const tubedem_joint_def *def, tubedem_error *err)
{
  return tubedem_i_bending_check(params, def, TD_SEC_OVAL | TD_SEC_BUCKLE, 4, 4, err);
}

static void combined_evaluate(const void *params, const tubedem_joint_def *def, size_t count,
                       const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                       tubedem_joint_output *out)
{
  tubedem_i_section_evaluate(params, def, TD_SEC_OVAL | TD_SEC_BUCKLE, count, kin, state_in, state_out, out);
}

static void combined_bound(const void *params, const tubedem_joint_def *def, double *k_rot, double *c_rot)
{
  tubedem_i_section_stiffness_bound(params, def, TD_SEC_OVAL | TD_SEC_BUCKLE, k_rot, c_rot);
}

static void combined_springs(const void *params, const tubedem_joint_def *def, const void *state,
                      const double beta[2], double *xy)
{
  tubedem_i_section_springs(params, def, TD_SEC_OVAL | TD_SEC_BUCKLE, state, beta, xy);
}

const td_section_law tubedem_i_law_combined = {
    .impl = TD_SECTION_IMPL,
    .features = TD_SEC_OVAL | TD_SEC_BUCKLE,
    .type = {
        .struct_size = sizeof(tubedem_joint_law_type),
        .abi_version = TUBEDEM_JOINT_LAW_ABI,
        .name = "combined",
        .params_size = sizeof(tubedem_bending_params),
        .state_size = sizeof(tubedem_buckling_state),
        .check = combined_check,
        .init_state = tubedem_i_buckling_init_state,
        .evaluate = combined_evaluate,
        .destroy = NULL,
        .stiffness_bound = combined_bound,
        .springs = combined_springs,
    },
};

const tubedem_joint_law_type *tubedem_joint_law_type_combined(void) { return &tubedem_i_law_combined.type; }
