/* The ovalisation joint law: elastic ovalisation of Eq. 6 (Calladine's flattening restated for the joint); N a multiple of 4 as in the paper. */
#include "laws/section.h"

static tubedem_status ovalisation_check(const void *params, const tubedem_joint_def *def, tubedem_error *err)
{
  return tubedem_i_bending_check(params, def, TD_SEC_OVAL, 4, 4, err);
}

static void ovalisation_evaluate(const void *params, const tubedem_joint_def *def, size_t count,
                       const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                       tubedem_joint_output *out)
{
  tubedem_i_section_evaluate(params, def, TD_SEC_OVAL, count, kin, state_in, state_out, out);
}

static void ovalisation_bound(const void *params, const tubedem_joint_def *def, double *k_rot, double *c_rot)
{
  tubedem_i_section_stiffness_bound(params, def, TD_SEC_OVAL, k_rot, c_rot);
}

static void ovalisation_springs(const void *params, const tubedem_joint_def *def, const void *state,
                      const double beta[2], double *xy)
{
  tubedem_i_section_springs(params, def, TD_SEC_OVAL, state, beta, xy);
}

const td_section_law tubedem_i_law_ovalisation = {
    .impl = TD_SECTION_IMPL,
    .features = TD_SEC_OVAL,
    .type = {
        .struct_size = sizeof(tubedem_joint_law_type),
        .abi_version = TUBEDEM_JOINT_LAW_ABI,
        .name = "ovalisation",
        .params_size = sizeof(tubedem_bending_params),
        .state_size = 0,
        .check = ovalisation_check,
        .init_state = NULL,
        .evaluate = ovalisation_evaluate,
        .destroy = NULL,
        .stiffness_bound = ovalisation_bound,
        .springs = ovalisation_springs,
    },
};

const tubedem_joint_law_type *tubedem_joint_law_type_ovalisation(void) { return &tubedem_i_law_ovalisation.type; }
