"""Host-driven stepping on arrays the host owns: the joint kernel run by
tubedem.host on numpy arrays, in place, gives the world's own joint
outputs bit for bit (host.h: the world's step is these kernels)."""
import numpy as np

import tubedem
from tubedem.host import TubeModel


def test_host_joint_forces_equal_the_world():
    law = tubedem.JointLaw("linear", kb=3e5)
    tube = dict(n_segments=6, origin=(0, 0, 0.5), damping_ratio=0.0)  # no damper: the
    # forces then depend on positions only, which the step's second half kick leaves alone
    w = tubedem.World(dt=1e-6, gravity=(0, 0, 0))
    t = w.add_tube(law, **tube)
    seg = t.segments()
    seg["vel"][:, 2] = 0.2 * (-1.0) ** np.arange(6)
    t.set_segments(seg)
    w.step(500)
    states, world_joints = t.segments(), t.joints()
    assert np.abs(world_joints["alpha"]).max() > 1e-4

    host = TubeModel(law, **tube)
    assert host.n_segments == 6
    forces = np.zeros(6, tubedem.dtype("tubedem_body_force"))
    mine = host.joint_forces(states, host.new_law_states(), forces)
    np.testing.assert_array_equal(mine, world_joints)
    # the forces were written into the host's array, and they balance (the
    # joints are internal: no net force on the tube)
    assert np.abs(forces["force"]).max() > 0
    np.testing.assert_allclose(forces["force"].sum(axis=0), 0,
                               atol=1e-12 * np.abs(forces["force"]).max())


def test_host_straight_tube_is_at_rest():
    host = TubeModel("combined", n_segments=4)
    states = host.initial_states()
    np.testing.assert_allclose(np.diff(states["pos"][:, 0]), host.info.segment_length, rtol=1e-12)
    forces = np.zeros(4, tubedem.dtype("tubedem_body_force"))
    out = host.joint_forces(states, host.new_law_states(), forces)
    assert np.abs(out["moment"]).max() == 0
    # only the round-off of the positions (a few eps of the 0.2 m tube)
    # stretches the axial springs: k_trans 1e-15 m at most
    assert np.abs(forces["force"]).max() < host.info.joint.k_trans * 1e-15
    before = states.copy()
    host.kick(states, forces, 1e-6)
    host.drift(states, 1e-6)
    np.testing.assert_allclose(states["pos"], before["pos"], atol=1e-18)
