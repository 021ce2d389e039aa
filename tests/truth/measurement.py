"""Measurement format 1 (docs/measurement-format.md): read and write.

A file is a header (ordered `key = value` pairs) and tests, each with an
id, span (mm), nominal rate (mm/s) and sample arrays time (s, may be None),
displacement (mm) and force (N). Reading checks what the suite relies on and
names the line of anything else.
"""
import numpy as np

MAGIC = "# tubedem-measurement 1"
REQUIRED = ("outer_diameter_mm", "wall_mm", "youngs_modulus_Pa", "mass_per_m_kg",
            "support_radius_mm", "plunger_radius_mm")
COLUMNS = ("test", "span_mm", "rate_mm_s", "displacement_mm", "force_N")


class Test:
    """One test: id, span_mm, rate_mm_s and the sample arrays."""

    def __init__(self, name, span_mm, rate_mm_s, displacement, force, time=None, extra=None):
        self.name = name
        self.span_mm = float(span_mm)
        self.rate_mm_s = float(rate_mm_s)
        self.displacement = np.asarray(displacement, dtype=float)
        self.force = np.asarray(force, dtype=float)
        self.time = None if time is None else np.asarray(time, dtype=float)
        self.extra = dict(extra or {})  # per-test constant columns (e.g. outer_diameter_mm)


class Measurement:
    def __init__(self, header, tests):
        self.header = dict(header)
        self.tests = list(tests)

    def num(self, key, default=None):
        v = self.header.get(key)
        return default if v is None else float(v)


def read(path):
    header, rows, cols, tests = {}, [], None, []
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    if not lines or lines[0].strip() != MAGIC:
        raise ValueError("%s:1: expected the first line %r" % (path, MAGIC))
    for no, line in enumerate(lines[1:], start=2):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            if cols is None and "=" in s:
                k, v = s[1:].split("=", 1)
                header[k.strip()] = v.strip()
            continue
        if cols is None:
            cols = [c.strip() for c in s.split(",")]
            for c in COLUMNS:
                if c not in cols:
                    raise ValueError("%s:%d: no column %r" % (path, no, c))
            continue
        fields = [c.strip() for c in s.split(",")]
        if len(fields) != len(cols):
            raise ValueError("%s:%d: %d fields: expected %d" % (path, no, len(fields), len(cols)))
        rows.append((no, fields))
    for k in REQUIRED:
        if k not in header:
            raise ValueError("%s: header key %r missing" % (path, k))
    idx = {c: i for i, c in enumerate(cols or [])}
    cur = None
    for no, fields in rows:
        name = fields[idx["test"]]
        if cur is None or cur["name"] != name:
            if any(t.name == name for t in tests):
                raise ValueError("%s:%d: rows of test %r not contiguous" % (path, no, name))
            if cur is not None:
                tests.append(_finish(cur))
            cur = {"name": name, "span": float(fields[idx["span_mm"]]),
                   "rate": float(fields[idx["rate_mm_s"]]), "t": [], "d": [], "f": []}
        try:
            cur["d"].append(float(fields[idx["displacement_mm"]]))
            cur["f"].append(float(fields[idx["force_N"]]))
            if "time_s" in idx:
                cur["t"].append(float(fields[idx["time_s"]]))
        except ValueError:
            raise ValueError("%s:%d: a field that is not a number" % (path, no)) from None
    if cur is not None:
        tests.append(_finish(cur))
    return Measurement(header, tests)


def _finish(cur):
    return Test(cur["name"], cur["span"], cur["rate"], cur["d"], cur["f"],
                cur["t"] if cur["t"] else None)


def _fmt(x):
    return "%.6g" % x


def write(path, header, tests, comments=()):
    """Write format 1. header: ordered dict of key -> value (str or number);
    comments: extra '#' lines (free text) after the header."""
    extra_cols = sorted({k for t in tests for k in t.extra})
    with open(path, "w", encoding="utf-8") as f:
        f.write(MAGIC + "\n")
        for k, v in header.items():
            f.write("# %s = %s\n" % (k, v if isinstance(v, str) else _fmt(v)))
        for c in comments:
            f.write("# %s\n" % c)
        f.write(",".join(["test", "span_mm", "rate_mm_s", "time_s", "displacement_mm", "force_N"]
                         + extra_cols) + "\n")
        for t in tests:
            if t.time is not None:
                time = t.time
            else:  # the crosshead at the nominal rate along its path
                path = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(t.displacement)))])
                time = path / t.rate_mm_s
            tail = "".join("," + _fmt(t.extra[k]) for k in extra_cols)
            for ti, d, F in zip(time, t.displacement, t.force):
                f.write("%s,%s,%s,%.4f,%.5f,%.5f%s\n" % (t.name, _fmt(t.span_mm), _fmt(t.rate_mm_s),
                                                         ti, d, F, tail))
