/* The linear joint law: N parallel Kelvin-Voigt spring-dampers at radius r (Lenaerts et al.), M = kb N r^2 / 2 alpha. Any N >= 3 gives an isotropic section. */
#include "laws/section.h"

static tubedem_status linear_check(const void *params, const tubedem_joint_def *def, tubedem_error *err)
{
  return tubedem_i_bending_check(params, def, 0, 3, 1, err);
}

static void linear_evaluate(const void *params, const tubedem_joint_def *def, size_t count,
                       const tubedem_joint_kinematics *kin, const void *state_in, void *state_out,
                       tubedem_joint_output *out)
{
  tubedem_i_section_evaluate(params, def, 0, count, kin, state_in, state_out, out);
}

static void linear_bound(const void *params, const tubedem_joint_def *def, double *k_rot, double *c_rot)
{
  tubedem_i_section_stiffness_bound(params, def, 0, k_rot, c_rot);
}

static void linear_springs(const void *params, const tubedem_joint_def *def, const void *state,
                      const double beta[2], double *xy)
{
  tubedem_i_section_springs(params, def, 0, state, beta, xy);
}

const td_section_law tubedem_i_law_linear = {
    .impl = TD_SECTION_IMPL,
    .features = 0,
    .type = {
        .struct_size = sizeof(tubedem_joint_law_type),
        .abi_version = TUBEDEM_JOINT_LAW_ABI,
        .name = "linear",
        .params_size = sizeof(tubedem_bending_params),
        .state_size = 0,
        .check = linear_check,
        .init_state = NULL,
        .evaluate = linear_evaluate,
        .destroy = NULL,
        .stiffness_bound = linear_bound,
        .springs = linear_springs,
    },
};

const tubedem_joint_law_type *tubedem_joint_law_type_linear(void) { return &tubedem_i_law_linear.type; }
