"""Joint laws and contact models: the built-in ones by name, and laws
written in Python for prototyping, through the public plug-in tables of
joint_law.h and contact_model.h (tubedem_joint_law_type,
tubedem_contact_law_type).

A Python law is an object with the methods below; the binding builds the
C table, whose entries call them, and the library runs it as it runs any
user law (its kernel, the world's step, the bending test). Each call hands
numpy views of the library's arrays (no copies), valid during the call
only.

Speed: every evaluation is a call into Python, a few tens of microseconds
however few joints it carries (docs/python.md has the measured figure and
bench/python_law_speed.py measures it). A Python law is for trying an idea
on a bending test or a few tubes; a law for bulk scenes belongs in C
(examples/custom_joint_law.c). The world calls a law from its worker
threads when it has more than one: a Python law then runs one call at a
time (Python's lock), so keep such worlds at threads=1.

An exception raised in evaluate() makes that evaluation's outputs NaN, so
the library refuses the step (TUBEDEM_E_NUMERIC, the world left as it was
before it); the binding then raises the exception itself.
"""
import math

import numpy as np

from . import _ffi
from ._ffi import check, ffi, lib
from ._structs import dtype, fill, new_def, to_dict, view

_BENDING_LAWS = ("linear", "ovalisation", "buckling", "combined")


def joint_def(values=None, **fields):
    """A tubedem_joint_def (cdata) with the library's defaults and fields
    (outer_radius, wall, segment_length, n_springs, k_trans, c_trans,
    k_twist, c_twist; SI units)."""
    if isinstance(values, ffi.CData):
        return values
    return new_def("tubedem_joint_def", dict(values or {}, **fields))


def bending_params(values=None, **fields):
    """A tubedem_bending_params (cdata): defaults of Table 2's Cu200-12.9
    with cb = 0, then fields (kb, cb, p_ov, theta_b, b, theta_b2, b2,
    pivot; SI units, angles in radians)."""
    if isinstance(values, ffi.CData):
        return values
    return new_def("tubedem_bending_params", dict(values or {}, **fields))


def _ptr_of(array, cname):
    """A C pointer to a numpy array of a library struct, without a copy."""
    if array.dtype != dtype(cname) or not array.flags.c_contiguous:
        raise TypeError("expected a C-contiguous array of dtype tubedem.dtype(%r)" % cname)
    return ffi.cast(cname + " *", array.__array_interface__["data"][0])


def apply_moment(kin, moments, out):
    """For a Python joint law: add to out[i] the torques of the generalised
    moment moments[i] (A's body frame, N m, shape (count, 3)) on both disks,
    and add it to out[i]['moment'] (tubedem_joint_apply_moment, joint by
    joint). kin and out are the views evaluate() received."""
    m = np.ascontiguousarray(moments, dtype=np.float64).reshape(-1, 3)
    k = _ptr_of(kin, "tubedem_joint_kinematics")
    o = _ptr_of(out, "tubedem_joint_output")
    mp = ffi.cast("double *", m.__array_interface__["data"][0])
    for i in range(len(out)):
        lib.tubedem_joint_apply_moment(k + i, mp + 3 * i, o + i)


def _report(err, exc):
    """A law's check() refused: its message into err, TUBEDEM_E_INVALID."""
    return lib.tubedem_error_set(err, lib.TUBEDEM_E_INVALID, b"%s",
                                 ffi.new("char[]", str(exc).encode("utf-8", "replace")))


def _field_type(table, field):
    return dict(ffi.typeof(table).fields)[field].type


class JointLaw:
    """A joint law object (tubedem_joint_law).

    JointLaw("combined", kb=..., theta_b=...): a built-in law ("linear",
    "ovalisation", "buckling", "combined" with tubedem_bending_params
    fields; "extended" with tubedem_extended_law_params fields, its
    `bending` a dict).
    JointLaw(obj): a law written in Python. obj has
      name            a short identifier (str)
      state_size      doubles of state per joint (int, may be 0)
      check(joint)    raise ValueError to refuse; joint is None (the law's
                      parameters alone) or the tubedem_joint_def (cdata: read
                      joint.outer_radius, joint.n_springs, ...). Optional.
      init_state(joint, state)        write an undeformed joint's state
                      ((state_size,) array). Required when state_size > 0.
      evaluate(joint, kin, state_in, state_out, out)
                      kin: (count,) structured array of tubedem_joint_kinematics
                      (read-only); state_in, state_out: (count, state_size)
                      arrays (they may be the same memory); out: (count,)
                      structured array of tubedem_joint_output, zeroed: add the
                      law's torques (apply_moment) and observables. Required.
      stiffness_bound(joint) -> (k_rot, c_rot)   N m/rad, N m s/rad, bounds
                      for the critical time step. Optional (without it the
                      world cannot estimate a stable step).
    """

    def __init__(self, law, values=None, **fields):
        self._keep = []
        self._python = None
        params = dict(values or {}, **fields)
        if isinstance(law, str):
            if law == "extended":
                type_ = lib.tubedem_joint_law_type_extended()
                p = ffi.new("tubedem_extended_law_params *")
                check(lib.tubedem_extended_law_params_init(
                    p, ffi.sizeof("tubedem_extended_law_params")))
                fill(p, params)
            else:
                type_ = lib.tubedem_joint_law_type_find(law.encode())
                if type_ == ffi.NULL:
                    raise ValueError("joint law '%s': no such built-in law (expected one of %s, "
                                     "extended, or a Python law object)" %
                                     (law, ", ".join(_BENDING_LAWS)))
                p = bending_params(params)
            self._params_struct = p
        else:
            if params:
                raise TypeError("a Python law takes no keyword parameters: give them to its object")
            type_, p = self._python_type(law)
        out = ffi.new("tubedem_joint_law **")
        err = _ffi.new_error()
        status = lib.tubedem_joint_law_create(type_, p, ffi.NULL, out, err)
        check(status, err)
        self._type = type_
        self._ptr = out[0]

    # -- the C table of a Python law ------------------------------------

    def _python_type(self, obj):
        self._python = obj
        name = getattr(obj, "name", type(obj).__name__)
        n_state = int(getattr(obj, "state_size", 0))
        if n_state < 0:
            raise ValueError("state_size = %d: expected >= 0 doubles" % n_state)
        if not callable(getattr(obj, "evaluate", None)):
            raise TypeError("a Python joint law needs an evaluate(joint, kin, state_in, "
                            "state_out, out) method")
        table = "tubedem_joint_law_type"
        t = ffi.new(table + " *")
        name_c = ffi.new("char[]", name.encode())
        self._keep += [name_c, t]
        t.struct_size = ffi.sizeof(table)
        t.abi_version = lib.TUBEDEM_JOINT_LAW_ABI
        t.name = name_c
        t.params_size = 0  # the callbacks hold the Python object
        t.state_size = 8 * n_state

        def cb(field, fn):
            c = ffi.callback(_field_type(table, field), fn)
            self._keep.append(c)
            setattr(t, field, c)

        def check_(_params, joint, err):
            f = getattr(obj, "check", None)
            if f is None:
                return lib.TUBEDEM_OK
            try:
                f(None if joint == ffi.NULL else joint)
            except Exception as e:  # the law's refusal, reported as the library's own
                return _report(err, e)
            return lib.TUBEDEM_OK

        cb("check", check_)

        if n_state > 0:
            if not callable(getattr(obj, "init_state", None)):
                raise TypeError("a Python joint law with state_size > 0 needs init_state()")

            def init_state(_params, joint, state):
                try:
                    obj.init_state(joint, view(state, n_state, "double", None))
                except BaseException as e:
                    _ffi.defer(e)

            cb("init_state", init_state)

        def evaluate(_params, joint, count, kin, state_in, state_out, out):
            outs = view(out, count, "tubedem_joint_output", None)
            try:
                sin = sout = None
                if n_state:
                    sin = view(state_in, count * n_state, "double", None).reshape(count, n_state)
                    sout = view(state_out, count * n_state, "double", None).reshape(count, n_state)
                obj.evaluate(joint, view(kin, count, "tubedem_joint_kinematics", None, True),
                             sin, sout, outs)
            except BaseException as e:
                _ffi.defer(e)
                outs["force_a"] = math.nan  # the step refuses non-finite forces

        cb("evaluate", evaluate)

        if callable(getattr(obj, "stiffness_bound", None)):
            def bound(_params, joint, k_rot, c_rot):
                try:
                    k_rot[0], c_rot[0] = obj.stiffness_bound(joint)
                except BaseException as e:
                    _ffi.defer(e)
                    k_rot[0] = c_rot[0] = math.nan

            cb("stiffness_bound", bound)
        return t, ffi.NULL

    # -- the law object -----------------------------------------------------

    def __del__(self):
        ptr = getattr(self, "_ptr", None)
        if ptr is not None:
            lib.tubedem_joint_law_destroy(ptr)
            self._ptr = None

    @property
    def name(self):
        return _ffi.text(lib.tubedem_joint_law_get_name(self._ptr))

    @property
    def state_size(self):
        """Bytes of state per joint."""
        return lib.tubedem_joint_law_get_state_size(self._ptr)

    @property
    def params(self):
        """The library's copy of a built-in law's parameters, as a dict
        (the Python object for a Python law)."""
        if self._python is not None:
            return self._python
        ctype = ffi.typeof(self._params_struct).cname
        return to_dict(ffi.cast(ctype, lib.tubedem_joint_law_get_params(self._ptr)))

    @property
    def python(self):
        """The Python law object, or None for a built-in law."""
        return self._python

    def check_def(self, joint=None, **fields):
        """Check a joint def against the law (raises with the library's message)."""
        err = _ffi.new_error()
        check(lib.tubedem_joint_law_check_def(self._ptr, joint_def(joint, **fields), err), err)

    def init_states(self, joint, count):
        """count undeformed states, a (count, state_size) uint8 array."""
        states = np.zeros((count, self.state_size), np.uint8)
        if self.state_size:
            check(lib.tubedem_joint_law_init_states(self._ptr, joint_def(joint), count,
                                                    ffi.from_buffer(states)))
        return states

    def evaluate(self, joint, inputs, state_in=None, state_out=None):
        """The joint kernel (tubedem_joint_evaluate) on an array of
        tubedem_joint_input: returns the array of tubedem_joint_output.
        state_in: (count, state_size) uint8 (default: undeformed);
        state_out: where the new states go (default: a new array; pass
        state_in to update in place). Returns (outputs, state_out)."""
        inputs = np.ascontiguousarray(inputs, dtype=dtype("tubedem_joint_input")).reshape(-1)
        n = len(inputs)
        d = joint_def(joint)
        if state_in is None:
            state_in = self.init_states(d, n)
        if state_out is None:
            state_out = np.zeros_like(state_in)
        outputs = np.zeros(n, dtype("tubedem_joint_output"))
        ss = self.state_size
        for name, s in (("state_in", state_in), ("state_out", state_out)):
            if s.shape != (n, ss) or s.dtype != np.uint8 or not s.flags.c_contiguous:
                raise ValueError("%s: expected a C-contiguous (%d, %d) uint8 array" % (name, n, ss))
        status = lib.tubedem_joint_evaluate(
            self._ptr, d, n, ffi.from_buffer("tubedem_joint_input[]", inputs),
            ffi.from_buffer(state_in) if ss else ffi.NULL,
            ffi.from_buffer(state_out) if ss else ffi.NULL,
            ffi.from_buffer("tubedem_joint_output[]", outputs))
        check(status)
        return outputs, state_out

    def stiffness_bound(self, joint=None, **fields):
        """(k_rot, c_rot): N m/rad and N m s/rad bounds about a bending axis."""
        k, c = ffi.new("double *"), ffi.new("double *")
        check(lib.tubedem_joint_law_stiffness_bound(self._ptr, joint_def(joint, **fields), k, c))
        return k[0], c[0]

    def springs(self, joint, beta, state=None):
        """(N, 2) spring positions in A's body frame of a joint bent by beta."""
        d = joint_def(joint)
        xy = np.zeros((d.n_springs, 2))
        b = ffi.new("double[2]", list(beta))
        st = ffi.NULL if state is None else ffi.from_buffer(np.ascontiguousarray(state))
        check(lib.tubedem_joint_law_springs(self._ptr, d, st, b, ffi.from_buffer("double[]", xy)))
        return xy


class ContactModel:
    """A contact model (tubedem_contact_model).

    ContactModel("linear", k_n=..., friction=...) or ("hertz",
    youngs_modulus=...): tubedem_contact_params fields;
    ContactModel("plastic_dent", base={...}, yield_force=..., ratio=...).
    ContactModel(obj): a contact law written in Python. obj has
      name            a short identifier (str)
      check()         raise ValueError to refuse. Optional.
      evaluate(inp, out)   inp: (count,) structured array of
                      tubedem_contact_input (read-only); out: (count,) of
                      tubedem_contact_output, zeroed: write force (on B),
                      normal_force, tangential_force, dent, energy, sliding.
                      Required.
      stiffness_bound(inp) -> (k, c)   bounds at one contact (inp: the
                      tubedem_contact_input, cdata). Required.
    """

    def __init__(self, law, values=None, **fields):
        self._keep = []
        self._python = None
        params = dict(values or {}, **fields)
        if isinstance(law, str):
            if law == "plastic_dent":
                type_ = lib.tubedem_contact_law_type_plastic_dent()
                p = new_def("tubedem_plastic_dent_params", params)
            else:
                type_ = lib.tubedem_contact_law_type_find(law.encode())
                if type_ == ffi.NULL:
                    raise ValueError("contact law '%s': no such built-in law (expected linear, "
                                     "hertz, plastic_dent, or a Python law object)" % law)
                p = new_def("tubedem_contact_params", params)
            self._params_struct = p
        else:
            if params:
                raise TypeError("a Python law takes no keyword parameters: give them to its object")
            type_, p = self._python_type(law)
        out = ffi.new("tubedem_contact_model **")
        err = _ffi.new_error()
        check(lib.tubedem_contact_model_create(type_, p, ffi.NULL, out, err), err)
        self._ptr = out[0]

    def _python_type(self, obj):
        self._python = obj
        for needed in ("evaluate", "stiffness_bound"):
            if not callable(getattr(obj, needed, None)):
                raise TypeError("a Python contact law needs %s()" % needed)
        table = "tubedem_contact_law_type"
        t = ffi.new(table + " *")
        name_c = ffi.new("char[]", getattr(obj, "name", type(obj).__name__).encode())
        self._keep += [name_c, t]
        t.struct_size = ffi.sizeof(table)
        t.abi_version = lib.TUBEDEM_CONTACT_LAW_ABI
        t.name = name_c
        t.params_size = 0  # the callbacks hold the Python object

        def cb(field, fn):
            c = ffi.callback(_field_type(table, field), fn)
            self._keep.append(c)
            setattr(t, field, c)

        def check_(_params, err):
            f = getattr(obj, "check", None)
            try:
                if f is not None:
                    f()
            except Exception as e:
                return _report(err, e)
            return lib.TUBEDEM_OK

        def evaluate(_params, count, inp, out):
            outs = view(out, count, "tubedem_contact_output", None)
            try:
                obj.evaluate(view(inp, count, "tubedem_contact_input", None, True), outs)
            except BaseException as e:
                _ffi.defer(e)
                outs["normal_force"] = math.nan  # refused as non-finite

        def bound(_params, inp, k, c):
            try:
                k[0], c[0] = obj.stiffness_bound(inp)
            except BaseException as e:
                _ffi.defer(e)
                k[0] = c[0] = math.nan

        cb("check", check_)
        cb("evaluate", evaluate)
        cb("stiffness_bound", bound)
        return t, ffi.NULL

    def __del__(self):
        ptr = getattr(self, "_ptr", None)
        if ptr is not None:
            lib.tubedem_contact_model_destroy(ptr)
            self._ptr = None

    @property
    def name(self):
        return _ffi.text(lib.tubedem_contact_model_get_type(self._ptr).name)

    @property
    def params(self):
        if self._python is not None:
            return self._python
        ctype = ffi.typeof(self._params_struct).cname
        return to_dict(ffi.cast(ctype, lib.tubedem_contact_model_get_params(self._ptr)))

    def evaluate(self, inputs):
        """The contact kernel on an array of tubedem_contact_input: the
        array of tubedem_contact_output."""
        inputs = np.ascontiguousarray(inputs, dtype=dtype("tubedem_contact_input")).reshape(-1)
        out = np.zeros(len(inputs), dtype("tubedem_contact_output"))
        check(lib.tubedem_contact_evaluate(self._ptr, len(inputs),
                                           ffi.from_buffer("tubedem_contact_input[]", inputs),
                                           ffi.from_buffer("tubedem_contact_output[]", out)))
        return out
