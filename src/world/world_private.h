/*
 * Internal to src/world/: what its translation units share.
 */
#ifndef TUBEDEM_WORLD_WORLD_PRIVATE_H
#define TUBEDEM_WORLD_WORLD_PRIVATE_H

#include "tubedem/host.h"

/* tubedem_tube_joint_forces (host.h) after its inputs (work_in) and their
 * kinematics (kin) were computed: the joints' evaluation and the scatter
 * onto the tube's segments (tube.c). */
tubedem_status tubedem_i_tube_joint_forces_kin(const tubedem_tube_info *info, size_t n,
                                               const tubedem_body_state *seg, const void *state_in,
                                               void *state_out, const tubedem_joint_input *work_in,
                                               const tubedem_joint_kinematics *kin,
                                               tubedem_joint_output *work_out, tubedem_body_force *forces);

#endif
