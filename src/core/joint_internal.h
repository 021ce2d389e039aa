/* Internal: pieces of the public joint kernel (joint.c) the world composes
 * itself, so that its step runs the very code of host.h's kernels. */
#ifndef TUBEDEM_CORE_JOINT_INTERNAL_H
#define TUBEDEM_CORE_JOINT_INTERNAL_H

#include "tubedem/joint_law.h"
#include "tubedem/host.h"

/* tubedem_joint_evaluate for joints whose kinematics are already in kin[]
 * (kin[i].input set): the law, then the def's own springs. No checks of
 * the arguments: internal callers pass valid ones. */
tubedem_status tubedem_i_joint_evaluate_kin(const tubedem_joint_law *law, const tubedem_joint_def *def,
                                            size_t count, const tubedem_joint_kinematics *kin,
                                            const void *state_in, void *state_out, tubedem_joint_output *out);

/* tubedem_tube_joint_forces (host.h) after its inputs (work_in) and their
 * kinematics (kin) were computed: the joints' evaluation and the scatter
 * onto the tube's segments. */
tubedem_status tubedem_i_tube_joint_forces_kin(const tubedem_tube_info *info, size_t n,
                                               const tubedem_body_state *seg, const void *state_in,
                                               void *state_out, const tubedem_joint_input *work_in,
                                               const tubedem_joint_kinematics *kin,
                                               tubedem_joint_output *work_out, tubedem_body_force *forces);

#endif
