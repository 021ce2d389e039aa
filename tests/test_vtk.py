# ctest-labels: unit
"""VTK output (vtk.h) read back with VTK's own XML reader.

examples/vtk_frame writes a frame and a two-frame series of a small scene
(two crossing tubes on a floor, one bent past buckling) and prints, as JSON,
what the library reports: radii, tube end points, xi and delta per joint,
contact points and forces. This test reads the files with
vtkXMLPolyDataReader (python3-vtk9) and checks the counts, the cell
structure and every value. The ASCII writer prints 12 significant digits,
so values agree to a relative 1e-11 (plus an absolute 1e-300 for zeros);
the appended raw and base64 frames hold the doubles themselves, so they
agree exactly, and with the ASCII frame array by array to 1e-11.
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import vtk

REL = 1e-11


TOL = [REL]


def close(a, b):
    if TOL[0] == 0:
        return a == b
    return abs(a - b) <= TOL[0] * max(abs(a), abs(b)) + 1e-300


def values(arr):
    """A vtkDataArray as a list of tuples (or of numbers for one component)."""
    n, c = arr.GetNumberOfTuples(), arr.GetNumberOfComponents()
    if c == 1:
        return [arr.GetTuple1(i) for i in range(n)]
    return [arr.GetTuple(i) for i in range(n)]


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def read(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode() != 0:
        fail("%s: reader error %d" % (path, r.GetErrorCode()))
    return r.GetOutput()


def check_frame(pd, exp):
    tubes, contacts = exp["tubes"], exp["contacts"]
    n_tube_pts = sum(t["n_segments"] + 1 for t in tubes)
    if pd.GetNumberOfPoints() != n_tube_pts + len(contacts):
        fail("points: %d, expected %d" % (pd.GetNumberOfPoints(), n_tube_pts + len(contacts)))
    if pd.GetNumberOfLines() != len(tubes) or pd.GetNumberOfVerts() != len(contacts):
        fail("cells: %d lines, %d verts" % (pd.GetNumberOfLines(), pd.GetNumberOfVerts()))
    pts = values(pd.GetPoints().GetData())
    pdata = pd.GetPointData()
    radius = values(pdata.GetArray("radius"))
    xi = values(pdata.GetArray("xi"))
    delta = values(pdata.GetArray("delta"))
    force = values(pdata.GetArray("force"))
    # lines: tube i runs over its own n_segments + 1 points, in order
    lines = pd.GetLines()
    lines.InitTraversal()
    ids = vtk.vtkIdList()
    first = 0
    for i, t in enumerate(tubes):
        lines.GetNextCell(ids)
        got = [ids.GetId(k) for k in range(ids.GetNumberOfIds())]
        want = list(range(first, first + t["n_segments"] + 1))
        if got != want:
            fail("tube %d polyline %s, expected %s" % (i, got, want))
        for c in range(3):
            if not close(pts[first][c], t["first"][c]) or not close(pts[want[-1]][c], t["last"][c]):
                fail("tube %d end points %s %s vs %s %s" % (i, pts[first], pts[want[-1]], t["first"], t["last"]))
        for k in want:
            if not close(radius[k], t["radius"]):
                fail("tube %d radius %g vs %g" % (i, radius[k], t["radius"]))
            if any(v != 0 for v in force[k]):
                fail("tube point %d carries a force" % k)
        for j in range(t["n_segments"] - 1):
            k = first + 1 + j
            if not close(xi[k], t["xi"][j]) or not close(delta[k], t["delta"][j]):
                fail("tube %d joint %d: xi %g delta %g vs %g %g" % (i, j, xi[k], delta[k], t["xi"][j], t["delta"][j]))
        if xi[first] != 0 or delta[want[-1]] != 0:
            fail("tube %d ends carry joint data" % i)
        first = want[-1] + 1
    verts = pd.GetVerts()
    verts.InitTraversal()
    cdata = pd.GetCellData()
    body_a = values(cdata.GetArray("body_a"))
    body_b = values(cdata.GetArray("body_b"))
    tube_id = values(cdata.GetArray("tube"))
    for c, rec in enumerate(contacts):
        verts.GetNextCell(ids)
        if ids.GetNumberOfIds() != 1 or ids.GetId(0) != n_tube_pts + c:
            fail("contact %d vertex" % c)
        k = n_tube_pts + c
        for d in range(3):
            if not close(pts[k][d], rec["point"][d]) or not close(force[k][d], rec["force"][d]):
                fail("contact %d: point %s force %s vs %s %s" % (c, pts[k], force[k], rec["point"], rec["force"]))
        if radius[k] != 0 or body_a[c] != rec["a"] or body_b[c] != rec["b"] or tube_id[c] != -1:
            fail("contact %d cell data" % c)
    for i in range(len(tubes)):
        if tube_id[len(contacts) + i] != i or body_a[len(contacts) + i] != -1:
            fail("tube %d cell data" % i)


def main():
    build = os.environ.get("TUBEDEM_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "build"))
    prog = os.path.join(build, "examples", "vtk_frame")
    if not os.path.exists(prog):
        fail("%s not built" % prog)
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([prog, d], check=True, capture_output=True, text=True).stdout
        exp = json.loads(out)
        if not exp["contacts"] or not any(c["a"] >= 0 for c in exp["contacts"]):
            fail("the scene has no tube-tube contact: nothing to check")
        if not any(v > 0 for t in exp["tubes"] for v in t["delta"]):
            fail("the scene has no flattened joint: nothing to check")
        check_frame(read(os.path.join(d, "frame.vtp")), exp)
        # the series: two frames listed with increasing times, readable,
        # the last identical to frame.vtp (written at the same state)
        root = ET.parse(os.path.join(d, "series.pvd")).getroot()
        sets = root.findall("./Collection/DataSet")
        if len(sets) != 2:
            fail("series lists %d frames" % len(sets))
        times = [float(s.get("timestep")) for s in sets]
        if not times[0] < times[1] or not close(times[1], exp["time"]):
            fail("series times %s, last expected %g" % (times, exp["time"]))
        for s in sets:
            read(os.path.join(d, s.get("file")))
        check_frame(read(os.path.join(d, sets[1].get("file"))), exp)
        # binary: the same frame, exact; appended data, not ASCII
        TOL[0] = 0
        for name, enc in (("frame_raw.vtp", b'encoding="raw"'), ("frame_b64.vtp", b'encoding="base64"')):
            with open(os.path.join(d, name), "rb") as f:
                raw = f.read()
            if enc not in raw or b'format="ascii"' in raw:
                fail("%s: not an appended %s file" % (name, enc.decode()))
            check_frame(read(os.path.join(d, name)), exp)
        ascii_pd = read(os.path.join(d, "frame.vtp"))
        raw_pd = read(os.path.join(d, "frame_raw.vtp"))
        TOL[0] = REL
        for data in ("GetPointData", "GetCellData"):
            a_set, r_set = getattr(ascii_pd, data)(), getattr(raw_pd, data)()
            for k in range(a_set.GetNumberOfArrays()):
                name = a_set.GetArrayName(k)
                av, rv = values(a_set.GetArray(name)), values(r_set.GetArray(name))
                flat = lambda v: [x for t in v for x in (t if isinstance(t, tuple) else (t,))]
                if len(av) != len(rv) or not all(close(x, y) for x, y in zip(flat(av), flat(rv))):
                    fail("array %s differs between the ASCII and the raw frame" % name)
        pa, pr = values(ascii_pd.GetPoints().GetData()), values(raw_pd.GetPoints().GetData())
        if len(pa) != len(pr) or not all(close(x, y) for ta, tr in zip(pa, pr) for x, y in zip(ta, tr)):
            fail("points differ between the ASCII and the raw frame")
        # the raw series lists the same two frames, each readable
        root = ET.parse(os.path.join(d, "series_raw.pvd")).getroot()
        raw_sets = root.findall("./Collection/DataSet")
        if [float(s.get("timestep")) for s in raw_sets] != times:
            fail("raw series times differ from the ASCII series'")
        TOL[0] = 0
        check_frame(read(os.path.join(d, raw_sets[1].get("file"))), exp)
        TOL[0] = REL
    n_pts = sum(t["n_segments"] + 1 for t in exp["tubes"]) + len(exp["contacts"])
    print("VTK frames (ASCII, raw, base64) and series (ASCII, raw) read back: %d points, "
          "%d contacts, ASCII values within %g, binary exact" % (n_pts, len(exp["contacts"]), REL))


if __name__ == "__main__":
    main()
