#!/usr/bin/env python3
"""Reads a powdersim run's VTK and EnSight outputs back with VTK's own readers.

Usage: python3 scripts/check_vtk.py DIR [--expect FILE]

DIR is a run's output folder (with vtk/ and/or ensight/). Every .pvd in DIR/vtk is
parsed as XML (VTK's Python package has no .pvd reader; ParaView's is not in it) and
every .vtp it lists is opened with vtkXMLPolyDataReader; DIR/ensight/ensight.case is
opened with vtkGenericEnSightReader (vtkEnSightGoldReader does not read EnSight 6).

With --expect (default DIR/expected.json when it exists) the values are compared with
what the caller knows (SI units):
  {"count": N, "radii": [...], "velocities": [[vx, vy, vz], ...],
   "positions_at_0": [[x, y, z], ...],        # optional: then x(t) = x0 + v t is checked
   "vtk_times": [...], "ensight_times": [...],
   "bodies": {"name": {"frames": n, "velocity": [vx, vy, vz]}}}   # velocity optional
Particles are matched by their "id" point array (ids 0..N-1 in the expected order).
Prints one line per check; exits 1 on the first failure, 2 if vtk cannot be imported.
"""

import json
import os
import sys
import xml.etree.ElementTree as ET

try:
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    from vtkmodules.vtkIOEnSight import vtkGenericEnSightReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
except ImportError as e:  # the caller decides whether that is fatal
    print(f"check_vtk: cannot import vtk ({e}); install it with `pip install vtk`")
    sys.exit(2)

# VTK files hold the f64 values bit for bit; EnSight 6 holds e12.5 (6 significant digits)
VTK_RTOL = 1e-12
ENSIGHT_RTOL = 2e-5


class CheckFailed(Exception):
    """A check that did not hold."""


def ok(msg):
    print(f"ok: {msg}")


def close(a, b, rtol, atol=1e-15):
    return abs(a - b) <= atol + rtol * abs(b)


def require(cond, msg):
    if not cond:
        raise CheckFailed(msg)


def read_pvd(path):
    """[(time, file)] of a .pvd collection, in file order."""
    root = ET.parse(path).getroot()
    require(root.get("type") == "Collection", f"{path}: not a VTK Collection")
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def read_vtp(path):
    """A vtkPolyData read by VTK's XML reader (errors if VTK reports one)."""
    r = vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    require(r.GetErrorCode() == 0, f"{path}: vtkXMLPolyDataReader error {r.GetErrorCode()}")
    pd = r.GetOutput()
    require(pd is not None and pd.GetNumberOfPoints() > 0, f"{path}: no points read")
    return pd


def point_array(pd, name, path):
    a = pd.GetPointData().GetArray(name)
    require(a is not None, f"{path}: no point array '{name}'")
    return vtk_to_numpy(a)


def check_particles_vtp(path, time, exp):
    pd = read_vtp(path)
    n = pd.GetNumberOfPoints()
    for name in ["radius", "velocity", "angular_velocity", "normal_force", "material", "group", "id"]:
        point_array(pd, name, path)
    require(pd.GetNumberOfVerts() == n, f"{path}: {pd.GetNumberOfVerts()} vertex cells for {n} points")
    if not exp:
        return n
    require(n == exp["count"], f"{path}: {n} particles, expected {exp['count']}")
    ids = point_array(pd, "id", path)
    radius = point_array(pd, "radius", path)
    vel = point_array(pd, "velocity", path)
    pts = vtk_to_numpy(pd.GetPoints().GetData())
    for row, pid in enumerate(ids):
        k = int(pid)
        require(0 <= k < n, f"{path}: particle id {k} out of range")
        require(close(radius[row], exp["radii"][k], VTK_RTOL),
                f"{path}: radius of particle {k} is {radius[row]!r}, expected {exp['radii'][k]!r}")
        for c in range(3):
            require(close(vel[row][c], exp["velocities"][k][c], VTK_RTOL),
                    f"{path}: velocity of particle {k} is {list(vel[row])}, expected {exp['velocities'][k]}")
        if "positions_at_0" in exp:
            for c in range(3):
                want = exp["positions_at_0"][k][c] + exp["velocities"][k][c] * time
                require(close(pts[row][c], want, 1e-9, 1e-12),
                        f"{path}: particle {k} at {list(pts[row])} at t = {time} s, expected x0 + v t = {want} (component {c})")
    return n


def check_vtk(dir_, exp):
    vtk_dir = os.path.join(dir_, "vtk")
    pvd = os.path.join(vtk_dir, "particles.pvd")
    require(os.path.isfile(pvd), f"{pvd} is missing")
    entries = read_pvd(pvd)
    require(entries, f"{pvd}: no datasets")
    times = [t for t, _ in entries]
    if exp and "vtk_times" in exp:
        want = exp["vtk_times"]
        require(len(times) == len(want) and all(close(a, b, 1e-9, 1e-12) for a, b in zip(times, want)),
                f"{pvd}: times {times}, expected {want}")
    require(all(b > a for a, b in zip(times, times[1:])), f"{pvd}: times do not increase: {times}")
    for t, f in entries:
        n = check_particles_vtp(os.path.join(vtk_dir, f), t, exp)
    ok(f"{pvd}: {len(entries)} frames at t = {times}; {n} particles in each; radii and velocities round-trip")
    bodies = (exp or {}).get("bodies", {})
    seen = set()
    for name in sorted(os.listdir(vtk_dir)):
        if not name.endswith(".pvd") or name == "particles.pvd":
            continue
        stem = name[:-4]
        seen.add(stem)
        body = read_pvd(os.path.join(vtk_dir, name))
        require(body, f"{name}: no datasets")
        first = None
        for t, f in body:
            pd = read_vtp(os.path.join(vtk_dir, f))
            require(pd.GetNumberOfPolys() > 0, f"{f}: no triangles")
            pts = vtk_to_numpy(pd.GetPoints().GetData())
            if first is None:
                first = (t, pts.copy())
            elif "velocity" in bodies.get(stem, {}):
                v = bodies[stem]["velocity"]
                d = pts - first[1]
                for c in range(3):
                    want = v[c] * (t - first[0])
                    require(abs(d[:, c] - want).max() <= 1e-9,
                            f"{f}: body '{stem}' moved by {d[0]} since t = {first[0]} s, expected {want} along axis {c}")
        if stem in bodies and "frames" in bodies[stem]:
            require(len(body) == bodies[stem]["frames"],
                    f"{name}: {len(body)} frames, expected {bodies[stem]['frames']}")
        ok(f"{name}: {len(body)} mesh frames read")
    missing = set(bodies) - seen
    require(not missing, f"{vtk_dir}: no .pvd for bodies {sorted(missing)}")


def check_ensight(dir_, exp):
    case = os.path.join(dir_, "ensight", "ensight.case")
    require(os.path.isfile(case), f"{case} is missing")
    r = vtkGenericEnSightReader()
    r.SetCaseFileName(case)
    r.UpdateInformation()
    ts = r.GetTimeSets()
    require(ts is not None and ts.GetNumberOfItems() >= 1, f"{case}: no time set")
    times = [float(x) for x in vtk_to_numpy(ts.GetItem(0))]
    if exp and "ensight_times" in exp:
        want = exp["ensight_times"]
        require(len(times) == len(want) and all(close(a, b, 1e-9, 1e-12) for a, b in zip(times, want)),
                f"{case}: times {times}, expected {want}")
    for t in times:
        r.UpdateTimeStep(t)
        out = r.GetOutput()
        require(out is not None and out.GetNumberOfBlocks() >= 2,
                f"{case}: expected wall parts and the particles at t = {t} s")
        measured = None
        for b in range(out.GetNumberOfBlocks()):
            blk = out.GetBlock(b)
            if blk is not None and blk.GetPointData().GetArray("radius") is not None:
                measured = blk
        require(measured is not None, f"{case}: no measured block with 'radius' at t = {t} s")
        n = measured.GetNumberOfPoints()
        for name in ["radius", "colour", "spin", "force_n", "velocity"]:
            require(measured.GetPointData().GetArray(name) is not None, f"{case}: no '{name}' at t = {t} s")
        if exp:
            require(n == exp["count"], f"{case}: {n} particles at t = {t} s, expected {exp['count']}")
            rad = vtk_to_numpy(measured.GetPointData().GetArray("radius"))
            vel = vtk_to_numpy(measured.GetPointData().GetArray("velocity"))
            for k in range(n):  # EnSight keeps the VTK order: ids ascending
                require(close(rad[k], exp["radii"][k], ENSIGHT_RTOL),
                        f"{case}: radius {k} is {rad[k]}, expected {exp['radii'][k]}")
                for c in range(3):
                    require(close(vel[k][c], exp["velocities"][k][c], ENSIGHT_RTOL, 1e-9),
                            f"{case}: velocity {k} is {list(vel[k])}, expected {exp['velocities'][k]}")
    ok(f"{case}: opened by vtkGenericEnSightReader; {len(times)} steps at t = {times}; {n} particles")


def main(argv):
    args = [a for a in argv[1:]]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 1
    dir_ = args[0]
    expect = os.path.join(dir_, "expected.json")
    if "--expect" in args:
        expect = args[args.index("--expect") + 1]
    exp = None
    if os.path.isfile(expect):
        with open(expect) as f:
            exp = json.load(f)
    try:
        found = False
        if os.path.isdir(os.path.join(dir_, "vtk")) or (exp and "vtk_times" in exp):
            check_vtk(dir_, exp)
            found = True
        if os.path.isdir(os.path.join(dir_, "ensight")) or (exp and "ensight_times" in exp):
            check_ensight(dir_, exp)
            found = True
        require(found, f"{dir_}: neither vtk/ nor ensight/ found (turn on output.vtk or output.ensight)")
    except CheckFailed as e:
        print(f"FAILED: {e}")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
