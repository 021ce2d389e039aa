# ctest-labels: unit
"""VTK output (vtk.h) read back with VTK's own XML reader.

examples/vtk_frame writes a frame and a two-frame series of a small scene
(two crossing tubes on a floor, one bent past buckling) and prints, as JSON,
what the library reports: radii, tube end points, xi and delta per joint,
contact points and forces. This test reads the files with
vtkXMLPolyDataReader (python3-vtk9) and checks the counts, the cell
structure and every value. The writer prints 12 significant digits, so
values agree to a relative 1e-11 (plus an absolute 1e-300 for zeros).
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


def close(a, b):
    return abs(a - b) <= REL * max(abs(a), abs(b)) + 1e-300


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
    n_pts = sum(t["n_segments"] + 1 for t in exp["tubes"]) + len(exp["contacts"])
    print("VTK frame and series read back: %d points, %d contacts, all values within %g"
          % (n_pts, len(exp["contacts"]), REL))


if __name__ == "__main__":
    main()
