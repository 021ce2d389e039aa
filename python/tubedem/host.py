"""Host-driven stepping (host.h) on numpy arrays the host owns.

The host keeps the segment states and forces in structured arrays of the
C layout (tubedem.dtype("tubedem_body_state"), tubedem.dtype("tubedem_body_force"));
these functions pass their memory to the library's kernels, which read
and write them in place: no copy either way. The kernels are the ones the
world's step is made of (see include/tubedem/host.h for the order that
reproduces tubedem_world_step bit for bit).
"""
import numpy as np

from . import _ffi
from ._ffi import check, ffi, lib
from ._structs import dtype, new_def, to_dict
from .laws import JointLaw


def _ptr(a, cname):
    if a.dtype != dtype(cname) or not a.flags.c_contiguous:
        raise TypeError("expected a C-contiguous array of tubedem.dtype(%r)" % cname)
    return ffi.from_buffer(cname + "[]", a)


class TubeModel:
    """A tube's derived properties without a world (tubedem_tube_derive):
    TubeModel(law, **tube_def_fields). info is the tubedem_tube_info (cdata,
    as the kernels take it), mass the segments' tubedem_body_mass."""

    def __init__(self, law, **fields):
        if isinstance(law, str):
            law = JointLaw(law)
        self._keep = [law]
        self.def_ = new_def("tubedem_tube_def", dict(fields, law=law), self._keep)
        self.info = ffi.new("tubedem_tube_info *")
        self.info.struct_size = ffi.sizeof("tubedem_tube_info")
        err = _ffi.new_error()
        check(lib.tubedem_tube_derive(self.def_, self.info, err), err)
        self.law = law
        self.mass = ffi.new("tubedem_body_mass *", {
            "mass": self.info.segment_mass, "inertia_axial": self.info.inertia_axial,
            "inertia_transverse": self.info.inertia_transverse})

    @property
    def n_segments(self):
        return self.info.n_segments

    def info_dict(self):
        return to_dict(self.info)

    def initial_states(self):
        """The straight tube's segment states (as a world places them)."""
        n = self.info.n_segments
        out = np.zeros(n, dtype("tubedem_body_state"))
        check(lib.tubedem_tube_initial_states(self.def_, _ptr(out, "tubedem_body_state"), n))
        return out

    def new_law_states(self):
        """Undeformed law states of the joints, (n_joints, state_size) uint8."""
        return self.law.init_states(ffi.addressof(self.info[0], "joint"), self.info.n_segments - 1)

    def joint_forces(self, states, law_states, forces, outputs=None):
        """Evaluate the tube's joints (tubedem_tube_joint_forces) for the
        segment states, updating law_states in place and adding the joint
        forces into forces (zero it first for a fresh evaluation). Returns
        the joints' outputs (a structured array of tubedem_joint_output;
        pass outputs= to reuse one)."""
        n = self.info.n_segments
        if len(states) != n or len(forces) != n:
            raise ValueError("states, forces: expected %d entries each, got %d and %d"
                             % (n, len(states), len(forces)))
        if outputs is None:
            outputs = np.zeros(n - 1, dtype("tubedem_joint_output"))
        work_in = np.zeros(n - 1, dtype("tubedem_joint_input"))
        ls = ffi.from_buffer(law_states) if law_states.size else ffi.NULL
        status = lib.tubedem_tube_joint_forces(
            self.info, n, _ptr(states, "tubedem_body_state"), ls, ls,
            _ptr(work_in, "tubedem_joint_input"), _ptr(outputs, "tubedem_joint_output"),
            _ptr(forces, "tubedem_body_force"))
        check(status)
        return outputs

    def kick(self, states, forces, h):
        """v += h F / m and the angular momentum likewise, per segment, in place."""
        s, f = _ptr(states, "tubedem_body_state"), _ptr(forces, "tubedem_body_force")
        for i in range(len(states)):
            lib.tubedem_body_kick(s + i, f + i, self.mass, h)

    def drift(self, states, dt):
        """Positions along velocities, orientations by the free rotation, in place."""
        s = _ptr(states, "tubedem_body_state")
        for i in range(len(states)):
            lib.tubedem_body_drift(s + i, self.mass, dt)
