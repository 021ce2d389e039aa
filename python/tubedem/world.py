"""The world (world.h): tubes, machine elements, stepping and per-step
callbacks, state save/load and checkpoint files (checkpoint.h).

Arrays: the C API copies a tube's segment states, its joints' outputs and
the contacts into memory the caller gives (the world's own arrays are
private and may be reordered between steps). The binding hands the
library a numpy array's memory, so each read is the library's one copy
into a structured array of the C layout (tubedem.dtype("tubedem_body_state")
and so on) and nothing more; arr["pos"] is then an (n, 3) view of it, not a
copy. Pass out= to reuse an array between steps. Host-driven stepping
(tubedem.host) works on arrays the host owns, in place, without any copy.

Ownership: a World keeps a reference to every joint law and contact model
it was given, so they outlive it as the C API requires.

Errors: a failed call raises the exception of its status (tubedem.errors)
with the world's own message (tubedem_world_last_error); the world is left
as it was. An exception raised in a step callback stops the step and is
raised from step() itself.
"""
import logging
import os
import struct
import weakref

import numpy as np

from . import _ffi
from ._ffi import check, ffi, lib, path_arg
from ._structs import dtype, fill, new_def, to_dict
from .laws import ContactModel, JointLaw

_LOG = logging.getLogger("tubedem")
# The library's error messages are those of failed calls, which the binding
# raises as exceptions: logging them as well would say everything twice.
_LEVELS = {0: logging.DEBUG, 1: logging.WARNING, 2: logging.INFO}
_KINDS = {"plane": 0, "cylinder": 1, "box": 2}
_STABILITY = {"refuse": 0, "warn": 1, "ignore": 2}


class _Handle:
    """A tube or element of a world: its id, checked by the library (a removed
    one raises StaleHandleError)."""

    def __init__(self, world, cid):
        self.world = world
        self._id = cid

    @property
    def id(self):
        """(index, generation)."""
        return (self._id.index, self._id.generation)

    def __eq__(self, other):
        return type(self) is type(other) and self.world is other.world and self.id == other.id

    def __hash__(self):
        return hash((id(self.world), self.id))

    def __repr__(self):
        return "<tubedem.%s %d.%d>" % ((type(self).__name__,) + self.id)


class Tube(_Handle):
    """A tube of a world (tubedem_tube_id)."""

    def info(self):
        """The derived properties (tubedem_tube_info) as a dict; 'joint' is a dict."""
        p = ffi.new("tubedem_tube_info *")
        p.struct_size = ffi.sizeof("tubedem_tube_info")
        self.world._check(lib.tubedem_tube_get_info(self.world._ptr, self._id, p))
        return to_dict(p)

    @property
    def n_segments(self):
        return self.info()["n_segments"]

    def segments(self, out=None):
        """The segment states: a structured array of n_segments
        tubedem_body_state (fields pos (n, 3), rot (n, 4) as w, x, y, z,
        vel, omega), written by the library into out (or a new array)."""
        n = self.n_segments
        out = _array_for(out, n, "tubedem_body_state")
        self.world._check(lib.tubedem_tube_get_segments(
            self.world._ptr, self._id, ffi.from_buffer("tubedem_body_state[]", out), n))
        return out

    def set_segments(self, states):
        """Set every segment's pose and velocity from a structured array of
        tubedem_body_state (orientations are normalised by the library)."""
        states = _as_struct_array(states, "tubedem_body_state")
        self.world._check(lib.tubedem_tube_set_segments(
            self.world._ptr, self._id, ffi.from_buffer("tubedem_body_state[]", states),
            len(states)))

    def joints(self, out=None):
        """The joints' outputs of the last force evaluation: a structured
        array of n_segments - 1 tubedem_joint_output (force_a, torque_a,
        force_b, torque_b, moment, bend_moment, alpha, theta, d_max, xi,
        delta, energy)."""
        n = self.n_segments - 1
        out = _array_for(out, n, "tubedem_joint_output")
        if n:
            self.world._check(lib.tubedem_tube_get_joints(
                self.world._ptr, self._id, ffi.from_buffer("tubedem_joint_output[]", out), n))
        return out

    def joint_states(self):
        """The joints' law states: a (n_joints, state_size) uint8 array (view
        it with .view(tubedem.dtype("tubedem_buckling_state")) for the
        buckling and combined laws)."""
        info = self.info()
        size = lib.tubedem_joint_law_get_state_size(info["law"])
        out = np.zeros((info["n_joints"], size), np.uint8)
        if out.size:
            self.world._check(lib.tubedem_tube_get_joint_states(
                self.world._ptr, self._id, ffi.from_buffer(out), out.size))
        return out

    def remove(self):
        self.world._check(lib.tubedem_world_remove_tube(self.world._ptr, self._id))


class Element(_Handle):
    """A machine element of a world (tubedem_element_id)."""

    def state(self):
        """Pose and prescribed velocity: a dict of pos, rot, vel, omega."""
        p = ffi.new("tubedem_body_state *")
        self.world._check(lib.tubedem_element_get_state(self.world._ptr, self._id, p))
        return {k: np.array(v) for k, v in to_dict(p).items()}

    def force(self):
        """(force, torque): what the tubes exerted on the element in the last
        step, N and N m about its position, world frame, two (3,) arrays."""
        f, t = ffi.new("double[3]"), ffi.new("double[3]")
        self.world._check(lib.tubedem_element_get_force(self.world._ptr, self._id, f, t))
        return np.array(list(f)), np.array(list(t))

    def set_velocity(self, velocity=None, omega=None):
        """Prescribe velocity (m/s) and angular velocity (rad/s); None is zero."""
        self.world._check(lib.tubedem_element_set_velocity(
            self.world._ptr, self._id, _vec(velocity, 3), _vec(omega, 3)))

    def set_pose(self, position=None, rot=None):
        """Move to position (m) and orientation rot (quaternion w, x, y, z);
        None keeps either."""
        self.world._check(lib.tubedem_element_set_pose(
            self.world._ptr, self._id, _vec(position, 3), _vec(rot, 4)))

    def remove(self):
        self.world._check(lib.tubedem_world_remove_element(self.world._ptr, self._id))


def _vec(v, n):
    if v is None:
        return ffi.NULL
    v = [float(x) for x in v]
    if len(v) != n:
        raise ValueError("expected %d numbers, got %d" % (n, len(v)))
    return ffi.new("double[%d]" % n, v)


def _array_for(out, n, cname):
    if out is None:
        return np.zeros(n, dtype(cname))
    if out.dtype != dtype(cname) or out.shape != (n,) or not out.flags.c_contiguous \
            or not out.flags.writeable:
        raise ValueError("out: expected a writeable C-contiguous array of %d tubedem.dtype(%r)"
                         % (n, cname))
    return out


def _as_struct_array(a, cname):
    a = np.asarray(a)
    if a.dtype != dtype(cname):
        raise TypeError("expected an array of tubedem.dtype(%r), got dtype %s" % (cname, a.dtype))
    return np.ascontiguousarray(a).reshape(-1)


class World:
    """A world (tubedem_world).

    World(dt=1e-6, gravity=(0, 0, -9.81), stability="refuse", tube_contact=None,
          threads=1, log=None, **fields): the tubedem_world_def fields by
    name (stability_margin, self_contact, contact_margin, contact_skin).
    tube_contact is a ContactModel for tube-tube contacts. log is a
    callable(level, message) for the library's messages (level: 0 error,
    1 warning, 2 info); by default they go to the logging module's
    "tubedem" logger (warnings as warnings; errors at debug level, since
    the failed call raises them).

    Use from one thread at a time. A world with Python laws should keep
    threads=1 (see tubedem.laws).
    """

    def __init__(self, *, stability=None, tube_contact=None, log=None, **fields):
        self._keep = []
        self._ptr = None
        self._callbacks = None
        values = dict(fields)
        if stability is not None:
            values["stability"] = _STABILITY[stability] if isinstance(stability, str) else stability
        if tube_contact is not None:
            values["tube_contact"] = tube_contact
        d = new_def("tubedem_world_def", values, self._keep)
        log_fn = log

        # the callbacks hold no reference to the World (a cycle would leave
        # its destruction to the garbage collector's time and order)
        def on_log(level, message, _user):
            text = _ffi.text(message)
            try:
                if log_fn is not None:
                    log_fn(int(level), text)
                else:
                    _LOG.log(_LEVELS.get(int(level), logging.INFO), "%s", text)
            except BaseException as e:
                _ffi.defer(e)

        self._log_cb = ffi.callback("tubedem_log_fn", on_log)
        d.log = self._log_cb
        out = ffi.new("tubedem_world **")
        err = _ffi.new_error()
        check(lib.tubedem_world_create(d, out, err), err)
        self._ptr = out[0]

    def close(self):
        """Destroy the world now (also done when it is garbage)."""
        if self._ptr is not None:
            lib.tubedem_world_destroy(self._ptr)
            self._ptr = None

    __del__ = close

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _check(self, status):
        if status != lib.TUBEDEM_OK:
            message = _ffi.text(lib.tubedem_world_last_error(self._ptr))
            check(status, message=message)
        else:
            check(status)

    # -- content ------------------------------------------------------------

    def add_tube(self, law, **fields):
        """Add a straight tube: law is a JointLaw (or the name of a built-in
        law, made with its default parameters); fields are tubedem_tube_def's
        (outer_diameter, wall, length, n_segments, n_springs,
        youngs_modulus, poisson, density, mass_per_length, inertia_scale,
        flags, damping_ratio, k_trans, k_twist, k_radial, origin, axis,
        roll, velocity; SI units). flags also takes "kb_from_ei" and
        "cb_from_ratio" (or a list of them)."""
        if isinstance(law, str):
            law = JointLaw(law)
        flags = fields.pop("flags", 0)
        fields["flags"] = _tube_flags(flags)
        d = new_def("tubedem_tube_def", dict(fields, law=law), self._keep)
        tid = ffi.new("tubedem_tube_id *")
        self._check(lib.tubedem_world_add_tube(self._ptr, d, tid))
        return Tube(self, tid[0])

    def add_element(self, kind, contact, **fields):
        """Add a machine element: kind "plane" (through position, normal =
        body z), "cylinder" (radius, half_length; axis = body z) or "box"
        (half_extents); contact a ContactModel; fields are
        tubedem_element_def's (position, rotation, velocity, omega, ...)."""
        k = _KINDS.get(kind, kind) if isinstance(kind, str) else kind
        if isinstance(kind, str) and kind not in _KINDS:
            raise ValueError("element kind '%s': expected plane, cylinder or box" % kind)
        d = new_def("tubedem_element_def", dict(fields, kind=k, contact=contact), self._keep)
        eid = ffi.new("tubedem_element_id *")
        self._check(lib.tubedem_world_add_element(self._ptr, d, eid))
        return Element(self, eid[0])

    def tubes(self):
        """The live tubes, in slot order."""
        count = ffi.new("size_t *")
        self._check(lib.tubedem_world_get_tubes(self._ptr, ffi.NULL, 0, count))
        ids = ffi.new("tubedem_tube_id[]", max(count[0], 1))
        self._check(lib.tubedem_world_get_tubes(self._ptr, ids, count[0], count))
        return [Tube(self, ids[i]) for i in range(count[0])]

    # -- stepping -----------------------------------------------------------

    def set_callbacks(self, pre=None, post=None):
        """Per-step callbacks: pre(world, time) before each step, post(world,
        time) after each completed one (world is this World; it is locked:
        reading works, changing raises LockedError). A callback that returns
        a true value stops stepping (step() raises CallbackStopError; a
        pre-step stop leaves the world as it was, a post-step stop keeps
        that step). An exception in a callback stops stepping too, and
        step() raises it. Both None removes the callbacks."""
        if pre is None and post is None:
            self._check(lib.tubedem_world_set_callbacks(self._ptr, ffi.NULL))
            self._callbacks = None
            return
        keep = []
        me = weakref.ref(self)

        def make(fn):
            if fn is None:
                return ffi.NULL

            def c_fn(_world, time, _user):
                try:
                    return 1 if fn(me(), time) else 0
                except BaseException as e:
                    _ffi.defer(e)
                    return 1

            c = ffi.callback("tubedem_step_fn", c_fn)
            keep.append(c)
            return c

        cbs = ffi.new("tubedem_step_callbacks *")
        cbs.struct_size = ffi.sizeof("tubedem_step_callbacks")
        cbs.pre, cbs.post = make(pre), make(post)
        self._check(lib.tubedem_world_set_callbacks(self._ptr, cbs))
        self._callbacks = keep

    def step(self, n=1):
        """Advance n steps of dt. A failing step (UnstableError,
        NumericError, a callback's stop) raises and leaves the world as it
        was before that step; the steps before it stay done."""
        if n < 0:
            raise ValueError("n = %d: expected a number of steps >= 0" % n)
        self._check(lib.tubedem_world_step(self._ptr, n))

    @property
    def dt(self):
        return lib.tubedem_world_get_dt(self._ptr)

    @dt.setter
    def dt(self, value):
        self._check(lib.tubedem_world_set_dt(self._ptr, value))

    @property
    def threads(self):
        return lib.tubedem_world_get_threads(self._ptr)

    @threads.setter
    def threads(self, value):
        self._check(lib.tubedem_world_set_threads(self._ptr, value))

    @property
    def time(self):
        return lib.tubedem_world_get_time(self._ptr)

    @property
    def step_count(self):
        return lib.tubedem_world_get_step_count(self._ptr)

    def critical_dt(self):
        """The estimated largest stable time step, s (inf for an empty world)."""
        dt = ffi.new("double *")
        self._check(lib.tubedem_world_get_critical_dt(self._ptr, dt))
        return dt[0]

    def energy(self):
        """{kinetic, elastic, gravity}, J."""
        e = ffi.new("tubedem_world_energy *")
        self._check(lib.tubedem_world_get_energy(self._ptr, e))
        return to_dict(e)

    def contacts(self):
        """The contacts of the last step: a structured array of
        tubedem_contact_record (a, b body refs; point, normal, force on b, overlap)."""
        n = lib.tubedem_world_get_contact_count(self._ptr)
        out = np.zeros(n, dtype("tubedem_contact_record"))
        if n:
            self._check(lib.tubedem_world_get_contacts(
                self._ptr, ffi.from_buffer("tubedem_contact_record[]", out), n))
        return out

    def stats(self):
        p = ffi.new("tubedem_world_stats *")
        p.struct_size = ffi.sizeof("tubedem_world_stats")
        self._check(lib.tubedem_world_get_stats(self._ptr, p))
        return to_dict(p)

    @property
    def max_z(self):
        return lib.tubedem_world_get_max_z(self._ptr)

    @property
    def max_speed(self):
        return lib.tubedem_world_get_max_speed(self._ptr)

    # -- state and checkpoints ---------------------------------------------

    def save_state(self):
        """The world's dynamic state as bytes (tubedem_world_save_state)."""
        size = ffi.new("size_t *")
        self._check(lib.tubedem_world_get_state_size(self._ptr, size))
        buf = bytearray(size[0])
        written = ffi.new("size_t *")
        self._check(lib.tubedem_world_save_state(self._ptr, ffi.from_buffer(buf), len(buf),
                                                 written))
        return bytes(buf[:written[0]])

    def load_state(self, blob):
        """Restore a state save_state() gave (into a world built by the same
        calls); on failure the world is unchanged and the error says what differed."""
        err = _ffi.new_error()
        check(lib.tubedem_world_load_state(self._ptr, ffi.from_buffer(blob), len(blob), err), err)

    def checkpoint_save(self, path, user=None):
        """Write a checkpoint file (checkpoint.h), with optional host bytes."""
        err = _ffi.new_error()
        if user is None:
            check(lib.tubedem_checkpoint_save(self._ptr, path_arg(path), err), err)
        else:
            user = bytes(user)
            check(lib.tubedem_checkpoint_save_with(self._ptr, path_arg(path),
                                                   ffi.from_buffer(user), len(user), err), err)

    def checkpoint_load(self, path):
        """Restore the state of a checkpoint file; returns its host bytes
        (b"" when it has none). A refused file changes nothing."""
        err = _ffi.new_error()
        size = ffi.new("size_t *")
        buf = bytearray(max(_checkpoint_user_size(path), 1))
        check(lib.tubedem_checkpoint_load_with(self._ptr, path_arg(path), ffi.from_buffer(buf),
                                               len(buf), size, err), err)
        return bytes(buf[:size[0]])

    def write_vtk(self, path, fmt="ascii"):
        """One VTK frame (vtk.h): fmt "ascii", "binary" (appended raw) or "base64"."""
        formats = {"ascii": 0, "binary": 1, "base64": 2}
        if fmt not in formats:
            raise ValueError("fmt '%s': expected ascii, binary or base64" % fmt)
        d = new_def("tubedem_vtk_def", {"format": formats[fmt]})
        err = _ffi.new_error()
        check(lib.tubedem_vtk_write_frame_with(self._ptr, path_arg(path), d, err), err)


def _checkpoint_user_size(path):
    """The host bytes' size a checkpoint's header states (checkpoint.h: a
    native u64 at byte 24), no more than the file's size; 0 when the header
    cannot be read, and the library then says what is wrong with the file."""
    try:
        with open(path, "rb") as f:
            head = f.read(32)
            size = os.fstat(f.fileno()).st_size
    except OSError:
        return 0
    if len(head) < 32:
        return 0
    return min(struct.unpack_from("=Q", head, 24)[0], size)


_TUBE_FLAGS = {"kb_from_ei": 1, "cb_from_ratio": 2}


def _tube_flags(flags):
    if isinstance(flags, str):
        flags = [flags]
    if isinstance(flags, (list, tuple, set)):
        value = 0
        for f in flags:
            if f not in _TUBE_FLAGS:
                raise ValueError("tube flag '%s': expected kb_from_ei or cb_from_ratio" % f)
            value |= _TUBE_FLAGS[f]
        return value
    return int(flags)


__all__ = ["World", "Tube", "Element", "ContactModel", "JointLaw", "fill"]
