"""The three-point bending test (bend.h), measurement files
(measurement.h) and model files (model_file.h).

bend() runs tubedem_bend_run(), or tubedem_model_bend_run() when a Model
is given; the library writes the curve straight into a numpy array of
tubedem_bend_sample (fields time, travel, force, deflection, kinetic,
work), sized by tubedem_bend_sample_count(), so the curve is never copied.
A Measurement's arrays are views of the library's own memory, kept alive
by the Measurement.
"""
import numpy as np

from . import _ffi
from ._ffi import check, ffi, lib, path_arg, text
from ._structs import dtype, fill, new_def, to_dict, view
from .errors import TubedemError


def table2_label(index):
    """"Cu200-12.9" etc. for index 0..9 of Tables 1 and 2."""
    label = lib.tubedem_bend_table2_label(index)
    if label == ffi.NULL:
        raise ValueError("table2 index %r: expected 0..%d" % (index, lib.TUBEDEM_BEND_TABLE2_COUNT - 1))
    return text(label)


def bend_def(values=None, *, table2=None, accelerated=False, keep=None, **fields):
    """A tubedem_bend_def (cdata): the library's defaults, then Table 2's
    set table2 (0..9, or its label "Cu200-12.9") if given, then the fields
    by their C names (span, max_travel, unload_travel, sample_travel, rate,
    dt, ...; tube and bending take dicts of their fields; SI units), then
    the accelerated quasi-static mode (tubedem_bend_def_accelerate: inertia
    x1000, 10 mm/s, servo, ...) if asked, which bend.h says to apply once
    span, tube and travel are set. Change the cdata's fields afterwards to
    override what the accelerated mode set."""
    if isinstance(values, ffi.CData):
        return values
    d = new_def("tubedem_bend_def")
    if table2 is not None:
        if isinstance(table2, str):
            labels = [table2_label(i) for i in range(lib.TUBEDEM_BEND_TABLE2_COUNT)]
            if table2 not in labels:
                raise ValueError("table2 '%s': expected one of %s" % (table2, ", ".join(labels)))
            table2 = labels.index(table2)
        check(lib.tubedem_bend_def_table2(d, table2),
              message="table2 index %r: expected 0..9" % (table2,))
    fill(d, dict(values or {}, **fields), keep)
    if accelerated:
        check(lib.tubedem_bend_def_accelerate(d))
    return d


class BendResult:
    """A bending run: samples (structured array of tubedem_bend_sample, the
    recorded curve), result (tubedem_bend_result as a dict: peak_force,
    peak_travel, max_kinetic_ratio, dt, steps, n_joints, delta, alpha_max,
    support_reaction; delta and alpha_max cut to n_joints), and for a
    model run displacement (the machine's displacement of each sample,
    m, with the model's rig extensions) else None."""

    def __init__(self, samples, result, displacement=None):
        self.samples = samples
        self.result = result
        self.displacement = displacement

    @property
    def travel(self):
        return self.samples["travel"]

    @property
    def force(self):
        return self.samples["force"]

    def __repr__(self):
        return "<tubedem.BendResult %d samples, peak %.4g N at %.4g mm>" % (
            len(self.samples), self.result["peak_force"], self.result["peak_travel"] * 1e3)


def bend(values=None, *, table2=None, accelerated=False, model=None, test_rate=None,
         progress=None, **fields):
    """Run the three-point bending test; returns a BendResult.

    values/table2/accelerated/fields: as bend_def() (or a tubedem_bend_def
    cdata as values). model: a Model (its bending parameters and
    extensions; the run is tubedem_model_bend_run, and test_rate, m/s, is
    the measured test's nominal rate that rate-dependent extensions use;
    default def's rate). progress: callable(fraction) called every sample,
    a true return value stops the run (CallbackStopError).

    A bad def raises before anything runs, naming the field. A step that
    fails raises too (UnstableError, NumericError); the exception's
    `partial` attribute holds the BendResult of what was recorded."""
    keep = []
    d = bend_def(values, table2=table2, accelerated=accelerated, keep=keep, **fields)
    err = _ffi.new_error()
    cap = ffi.new("size_t *")
    check(lib.tubedem_bend_sample_count(d, cap, err), err)
    samples = np.zeros(cap[0], dtype("tubedem_bend_sample"))
    if progress is not None:
        def on_progress(fraction, _user):
            try:
                return 1 if progress(fraction) else 0
            except BaseException as e:
                _ffi.defer(e)
                return 1

        cb = ffi.callback("int(*)(double, void *)", on_progress)
        keep.append(cb)
        d.progress = cb
    count = ffi.new("size_t *")
    res = ffi.new("tubedem_bend_result *")
    res.struct_size = ffi.sizeof("tubedem_bend_result")
    sp = ffi.from_buffer("tubedem_bend_sample[]", samples)
    disp = None
    if model is not None:
        disp = np.zeros(cap[0])
        rate = d.rate if test_rate is None else test_rate
        status = lib.tubedem_model_bend_run(model._ptr, d, rate, sp, cap[0], count,
                                            ffi.from_buffer("double[]", disp), res, err)
    else:
        status = lib.tubedem_bend_run(d, sp, cap[0], count, res, err)
    result = to_dict(res)
    n_j = max(0, min(result["n_joints"], lib.TUBEDEM_BEND_MAX_JOINTS))
    result["delta"] = result["delta"][:n_j]
    result["alpha_max"] = result["alpha_max"][:n_j]
    del result["struct_size"]
    n = count[0]
    out = BendResult(samples[:n], result, None if disp is None else disp[:n])
    try:
        check(status, err)
    except TubedemError as e:
        e.partial = out
        raise
    return out


# -- model files --------------------------------------------------------------


def extension_names():
    """The extensions' identifiers, by id."""
    return [text(lib.tubedem_extension_name(i)) for i in range(lib.TUBEDEM_EXT_COUNT)]


class Model:
    """A model (tubedem_model): the six bending parameters (SI, radians) and
    the enabled extensions with their parameters (SI).

    Model(**bending): the defaults (Table 2's Cu200-12.9, no extension)
    with bending fields set (kb, p_ov, theta_b, b, theta_b2, b2).
    Model.read(path), Model.parse(text): a model file ("# tubedem-model 1")."""

    def __init__(self, **bending):
        self._ptr = new_def("tubedem_model", {"bending": bending} if bending else None,
                            init=lib.tubedem_model_init)

    @classmethod
    def read(cls, path):
        m = cls()
        err = _ffi.new_error()
        check(lib.tubedem_model_read(path_arg(path), m._ptr, err), err)
        return m

    @classmethod
    def parse(cls, text_, name="<string>"):
        m = cls()
        data = text_.encode("utf-8") if isinstance(text_, str) else bytes(text_)
        err = _ffi.new_error()
        check(lib.tubedem_model_parse(data, len(data), name.encode(), m._ptr, err), err)
        return m

    def write(self, path, comment=None):
        err = _ffi.new_error()
        c = ffi.NULL if comment is None else comment.encode("utf-8")
        check(lib.tubedem_model_write(self._ptr, path_arg(path), c, err), err)

    def check(self):
        """Raise InvalidArgumentError naming a parameter out of range."""
        err = _ffi.new_error()
        check(lib.tubedem_model_check(self._ptr, err), err)

    @property
    def bending(self):
        """The bending parameters as a dict (a copy: set them with set_bending)."""
        d = to_dict(self._ptr.bending)
        del d["struct_size"]
        return d

    def set_bending(self, **fields):
        fill(ffi.addressof(self._ptr[0], "bending"), fields)

    @property
    def extensions(self):
        """{name: [parameters, SI]} of the enabled extensions."""
        out = {}
        for i, name in enumerate(extension_names()):
            if self._ptr.extensions & (1 << i):
                k = lib.tubedem_extension_param_count(i)
                out[name] = [self._ptr.ext[i][j] for j in range(k)]
        return out

    def enable(self, name, *params):
        """Enable an extension by name with its parameters (SI; default: the
        neutral values, at which it does nothing)."""
        i = lib.tubedem_extension_find(name.encode())
        if i < 0:
            raise ValueError("extension '%s': expected one of %s" %
                             (name, ", ".join(extension_names())))
        k = lib.tubedem_extension_param_count(i)
        if len(params) > k:
            raise ValueError("extension %s takes %d parameter(s), got %d" % (name, k, len(params)))
        info = ffi.new("tubedem_extension_param_info *")
        for j in range(k):
            check(lib.tubedem_extension_param(i, j, info))
            self._ptr.ext[i][j] = params[j] if j < len(params) else info.neutral
        self._ptr.extensions |= 1 << i

    def disable(self, name):
        i = lib.tubedem_extension_find(name.encode())
        if i < 0:
            raise ValueError("extension '%s': expected one of %s" %
                             (name, ", ".join(extension_names())))
        self._ptr.extensions &= ~(1 << i)

    def __repr__(self):
        return "<tubedem.Model %s, extensions %s>" % (self.bending, self.extensions or "none")


# -- measurement files ----------------------------------------------------------

_HEADER = ("outer_diameter", "wall", "youngs_modulus", "poisson", "mass_per_length",
           "support_radius", "plunger_radius", "friction_support", "tube_length", "noise")


class Measurement:
    """Measured bending tests (tubedem_measurement; format version 1).

    Measurement(): empty, header fields 0 (set them as attributes, SI:
    outer_diameter, wall, youngs_modulus, poisson, mass_per_length,
    support_radius, plunger_radius, friction_support, tube_length, noise;
    material is a str). Measurement.read(path), Measurement.parse(text).
    tests: a list of dicts (name, span, rate, n, first_line, and the arrays
    time (None when the file had none), displacement, force as numpy views
    of the library's memory, read-only; outer_diameter, wall,
    youngs_modulus, tube_length, preload per test, NaN where absent)."""

    def __init__(self, _ptr=None):
        if _ptr is None:
            out = ffi.new("tubedem_measurement **")
            check(lib.tubedem_measurement_create(out))
            _ptr = out[0]
        self._ptr = _ptr

    def __del__(self):
        ptr = getattr(self, "_ptr", None)
        if ptr is not None:
            lib.tubedem_measurement_destroy(ptr)
            self._ptr = None

    @classmethod
    def read(cls, path, require_end=False):
        out = ffi.new("tubedem_measurement **")
        err = _ffi.new_error()
        flags = lib.TUBEDEM_MEASUREMENT_REQUIRE_END if require_end else 0
        check(lib.tubedem_measurement_read_with(path_arg(path), flags, out, err), err)
        return cls(out[0])

    @classmethod
    def parse(cls, text_, name="<string>", require_end=False):
        data = text_.encode("utf-8") if isinstance(text_, str) else bytes(text_)
        out = ffi.new("tubedem_measurement **")
        err = _ffi.new_error()
        flags = lib.TUBEDEM_MEASUREMENT_REQUIRE_END if require_end else 0
        check(lib.tubedem_measurement_parse_with(data, len(data), name.encode(), flags, out, err),
              err)
        return cls(out[0])

    def write(self, path):
        err = _ffi.new_error()
        check(lib.tubedem_measurement_write(self._ptr, path_arg(path), err), err)

    def check(self):
        err = _ffi.new_error()
        check(lib.tubedem_measurement_check(self._ptr, err), err)

    def __getattr__(self, name):
        if name in _HEADER:
            return getattr(self._ptr, name)
        if name == "material":
            return text(self._ptr.material)
        if name == "complete":
            return bool(self._ptr.complete)
        raise AttributeError(name)

    def __setattr__(self, name, value):
        if name in _HEADER:
            setattr(self._ptr, name, value)
        elif name == "material":
            check(lib.tubedem_measurement_set_material(
                self._ptr, ffi.NULL if value is None else value.encode("utf-8")),
                message="material %r: expected text without control characters or blanks "
                        "at its ends" % (value,))
        else:
            object.__setattr__(self, name, value)

    @property
    def extra(self):
        """The unknown header keys, {key: value}."""
        return {text(self._ptr.extra[i].key): text(self._ptr.extra[i].value)
                for i in range(self._ptr.n_extra)}

    def set_extra(self, key, value):
        err = _ffi.new_error()
        check(lib.tubedem_measurement_set_extra(self._ptr, key.encode("utf-8"),
                                                value.encode("utf-8"), err), err)

    def __len__(self):
        return self._ptr.n_tests

    @property
    def tests(self):
        out = []
        for i in range(self._ptr.n_tests):
            t = self._ptr.tests[i]
            n = t.n
            d = {"name": text(t.name), "span": t.span, "rate": t.rate, "n": n,
                 "first_line": t.first_line,
                 "time": None if t.time == ffi.NULL else view(t.time, n, "double", self, True),
                 "displacement": view(t.displacement, n, "double", self, True),
                 "force": view(t.force, n, "double", self, True)}
            for k in ("outer_diameter", "wall", "youngs_modulus", "tube_length", "preload"):
                d[k] = getattr(t, k)
            out.append(d)
        return out

    def add_test(self, name, span, rate, displacement, force, time=None):
        """Append a test (arrays copied by the library; SI units)."""
        disp = np.ascontiguousarray(displacement, dtype=np.float64)
        f = np.ascontiguousarray(force, dtype=np.float64)
        tm = None if time is None else np.ascontiguousarray(time, dtype=np.float64)
        if disp.shape != f.shape or disp.ndim != 1 or (tm is not None and tm.shape != f.shape):
            raise ValueError("displacement, force (and time): expected 1-D arrays of one length, "
                             "got %s, %s%s" % (disp.shape, f.shape,
                                               "" if tm is None else ", %s" % (tm.shape,)))
        err = _ffi.new_error()
        check(lib.tubedem_measurement_add_test(
            self._ptr, name.encode("utf-8"), span, rate, len(f),
            ffi.NULL if tm is None else ffi.from_buffer("double[]", tm),
            ffi.from_buffer("double[]", disp), ffi.from_buffer("double[]", f), err), err)

    def test_value(self, i, what):
        """Test i's own outer_diameter, wall, youngs_modulus, mass_per_length
        or tube_length where its columns give it, else the header's."""
        fn = getattr(lib, "tubedem_measurement_get_" + what, None)
        if fn is None:
            raise ValueError("'%s': expected outer_diameter, wall, youngs_modulus, "
                             "mass_per_length or tube_length" % what)
        return fn(self._ptr, i)

    def bend_def(self, test=0, accelerated=True, **fields):
        """The bending test of test i (tubedem_bend_def_from_measurement):
        its span, rate, travel, unloading and the header's tube; accelerated
        as `tubedem bend` and the fits use. fields then override."""
        d = new_def("tubedem_bend_def")
        err = _ffi.new_error()
        check(lib.tubedem_bend_def_from_measurement(self._ptr, test, 1 if accelerated else 0, d,
                                                    err), err)
        fill(d, fields)
        return d

    def __repr__(self):
        return "<tubedem.Measurement %d tests, %s>" % (len(self), self.material)


__all__ = ["bend", "bend_def", "BendResult", "Model", "Measurement", "table2_label",
           "extension_names"]
