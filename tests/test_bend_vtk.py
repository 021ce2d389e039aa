# ctest-labels: unit
"""The three-point bend example's VTK series, read back with VTK's reader.

Runs examples/three_point_bend (accelerated mode, Cu200-12.9, 10 mm) with
--vtk, then reads the .pvd and the last .vtp with vtkXMLPolyDataReader
(python3-vtk9) and checks what the physics says must be there: one tube of
7 segments (8 centreline points, one polyline) with the outer radius
4.12 mm, the flattening at its cap D - 2t = 6.96 mm at the two central
joints and 0 at the outer ones (the paper's Fig. 11), and the contacts as
vertices whose forces are finite, with the plunger's pushing down.
"""
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import vtk


def main():
    build = os.environ["TUBEDEM_BUILD_DIR"]
    exe = os.path.join(build, "examples", "three_point_bend")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bend")
        subprocess.run([exe, "--inertia-scale", "1000", "--rate", "10", "--quiet",
                        "--vtk", "100", "--out", out], check=True, stdout=subprocess.DEVNULL)
        pvd = ET.parse(out + ".pvd").getroot()
        frames = [d.get("file") for d in pvd.iter("DataSet")]
        times = [float(d.get("timestep")) for d in pvd.iter("DataSet")]
        assert len(frames) >= 5, frames
        assert times == sorted(times) and times[-1] > times[0], times
        last = os.path.join(tmp, os.path.basename(frames[-1]))
        r = vtk.vtkXMLPolyDataReader()
        r.SetFileName(last)
        r.Update()
        p = r.GetOutput()
        assert p.GetNumberOfLines() == 1, p.GetNumberOfLines()
        n_contacts = p.GetNumberOfVerts()
        assert n_contacts >= 2, n_contacts  # the supports at least
        assert p.GetNumberOfPoints() == n_contacts + 8, p.GetNumberOfPoints()
        pd = p.GetPointData()
        radius = pd.GetArray("radius")
        delta = pd.GetArray("delta")
        force = pd.GetArray("force")
        # the tube's 8 points (end, 6 joints, end), then one per contact
        tube = list(range(8))
        contacts = list(range(8, 8 + n_contacts))
        for i in tube:
            assert abs(radius.GetValue(i) - 4.12e-3) < 1e-12, radius.GetValue(i)
        cap = 8.24e-3 - 2 * 0.64e-3
        d = [delta.GetValue(i) for i in tube]
        assert d[0] == 0 and d[7] == 0, d  # the ends are not joints
        assert abs(d[3] - cap) < 1e-9 and abs(d[4] - cap) < 1e-9, d
        assert d[1] == 0 and d[2] == 0 and d[5] == 0 and d[6] == 0, d
        fz = [force.GetTuple3(i)[2] for i in contacts]
        assert all(abs(f) < 1e4 for f in fz), fz
        assert any(f < 0 for f in fz) and any(f > 0 for f in fz), fz  # plunger down, supports up
    print("test_bend_vtk: %d frames, %d contacts in the last; OK" % (len(frames), n_contacts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
