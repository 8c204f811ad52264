"""ParaView opens every kind of hourglass output with its default reader (issue 23).

Two small runs (a cylinder with `output.vtk = true`, a slab exported afterwards with
`hourglass export-vtk`) and CG fields on all four grid kinds are opened through
paraview.simple.OpenDataFile, the reader a user gets, in a separate process (paraview_probe.py).
What ParaView reads is compared with the snapshot and field files read here with h5py: the
particle and contact counts, every point and every array, the line ends, the wall areas.
Skipped only when ParaView's Python module is not installed.
"""
import filecmp
import importlib.util
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from hourglass.readers import read_snapshot

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))


def paraview_python():
    """An interpreter with ParaView's Python module: pvpython, or this one (Debian's python3-paraview)."""
    if shutil.which("pvpython"):
        return [shutil.which("pvpython"), "--force-offscreen-rendering"]
    if importlib.util.find_spec("paraview") is not None:
        return [sys.executable]
    return None


PARAVIEW = paraview_python()
pytestmark = pytest.mark.skipif(
    PARAVIEW is None,
    reason="ParaView is not installed (Debian: apt-get install paraview python3-paraview; scripts/install_deps.sh does)")

h5py = pytest.importorskip("h5py")


def binary():
    path = os.environ.get("HOURGLASS_BINARY", os.path.join(SOURCE, "build", "bin", "hourglass"))
    assert os.path.exists(path), f"the hourglass command is not built: {path} (set HOURGLASS_BINARY)"
    return path


def hourglass(*args):
    done = subprocess.run([binary(), *args], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"hourglass {' '.join(args)} failed:\n{done.stderr}"
    return done


CYLINDER = ["particles.count=300", "silo.radius=0.15625", "silo.height=0.6", "outlet.radius=0.078125",
            "fill.settle_min_time=0.3", "fill.settle_max_time=0.3", "run.discharge_time=0.1",
            "output.snapshot_interval=0.04", "output.checkpoint_interval=0", "output.vtk=true"]
SLAB = ["particles.count=300", "silo.half_width=0.01", "silo.height=0.05", "outlet.half_width=0.003",
        "fill.settle_min_time=0.1", "fill.settle_max_time=0.1", "run.discharge_time=0.01",
        "output.snapshot_interval=0.004", "output.snapshot_start=0", "output.checkpoint_interval=0"]


def run(deck, out, overrides):
    args = ["run", os.path.join(SOURCE, "examples", deck), "--out", str(out), "--threads", "1"]
    for o in overrides:
        args += ["--set", o]
    hourglass(*args)


CG_GRIDS = {
    "cartesian": 'kind = "cartesian"\nx_min = -0.1\nx_max = 0.1\nx_points = 5\ny_min = -0.1\ny_max = 0.1\n'
                 'y_points = 5\nz_min = 0.0\nz_max = 0.1\nz_points = 3\n',
    "axisymmetric": 'kind = "axisymmetric"\nr_min = 0.0\nr_max = 0.15\nr_points = 6\nz_min = 0.0\nz_max = 0.12\n'
                    'z_points = 5\n',
    "line": 'kind = "line"\nstart = [0.0, 0.0, 0.0]\nend = [0.0, 0.0, 0.12]\npoints = 7\n',
    "planar": 'kind = "planar"\nplane = "xz"\nx_min = -0.01\nx_max = 0.01\nx_points = 11\nz_min = 0.0\n'
              'z_max = 0.01\nz_points = 7\n',
}


def coarse_grain(run_dir, grid, out, width):
    config = out.with_suffix(".toml")
    config.write_text(f'[input]\nformat = "hourglass"\npath = "{run_dir}"\n\n[kernel]\nwidth = {width}\n\n'
                      f'[grid]\n{CG_GRIDS[grid]}\n[statistics]\nblock_size = 1\n\n[output]\npath = "{out}"\n')
    hourglass("cg", str(config))
    return str(out)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("paraview")
    cyl, slab = root / "cylinder", root / "slab"
    run("tiny.toml", cyl, CYLINDER)
    run("reduced_slab.toml", slab, SLAB)
    assert not (slab / "particles.pvd").exists()  # output.vtk is off by default
    hourglass("export-vtk", str(slab))
    cg = {kind: coarse_grain(cyl, kind, root / f"cg_{kind}.h5", 0.015625) for kind in ("cartesian", "axisymmetric", "line")}
    cg["planar"] = coarse_grain(slab, "planar", root / "cg_planar.h5", 0.0005)
    files = [str(d / name) for d in (cyl, slab) for name in ("particles.pvd", "contacts.pvd", "walls.vtp", "snapshots.xdmf")]
    files += [path + ".xdmf" for path in cg.values()]
    probe = root / "probe.json"
    done = subprocess.run([*PARAVIEW, os.path.join(HERE, "paraview_probe.py"), str(probe), *files],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"paraview_probe.py failed:\n{done.stdout}\n{done.stderr}"
    return {"cylinder": cyl, "slab": slab, "cg": cg, "root": root, "read": json.loads(probe.read_text())}


def snapshots(run_dir):
    files = sorted((run_dir / "snapshots").glob("snap_*.h5"))
    assert len(files) >= 2
    return [read_snapshot(str(f)) for f in files]


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
def test_particles_pvd(outputs, geometry):
    got = outputs["read"][str(outputs[geometry] / "particles.pvd")]
    snaps = snapshots(outputs[geometry])
    assert got["reader"] == "PVDReader"
    assert got["times"] == [s["time"] for s in snaps]
    for step, s in zip(got["steps"], snaps):
        n = len(s["id"])
        assert step["n_points"] == n and step["verts"]["count"] == n and step["n_cells"] == n
        assert np.array_equal(step["points"], s["position"])
        for name in ("velocity", "angular_velocity", "radius", "mass", "id"):
            assert np.array_equal(np.asarray(step["point_data"][name]).reshape(s[name].shape), s[name]), name


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
def test_contacts_pvd_are_lines_with_forces(outputs, geometry):
    got = outputs["read"][str(outputs[geometry] / "contacts.pvd")]
    snaps = snapshots(outputs[geometry])
    assert got["reader"] == "PVDReader"
    assert got["times"] == [s["time"] for s in snaps]
    for step, s in zip(got["steps"], snaps):
        pairs, walls = s["pair_contacts"], s["wall_contacts"]
        m, k, n = len(pairs["i"]), len(walls["id"]), len(s["id"])
        assert m > 0 and k > 0
        assert step["lines"]["count"] == m + k and step["n_points"] == n + k
        index = {int(i): row for row, i in enumerate(s["id"])}
        ends = np.asarray(step["points"])[np.asarray(step["lines"]["connectivity"]).reshape(-1, 2)]
        assert np.array_equal(step["lines"]["offsets"], 2 * np.arange(m + k + 1))
        # Pairs: from centre j to centre i; walls: from the centre to the contact point.
        assert np.array_equal(ends[:m, 0], s["position"][[index[int(j)] for j in pairs["j"]]])
        assert np.array_equal(ends[:m, 1], s["position"][[index[int(i)] for i in pairs["i"]]])
        assert np.array_equal(ends[m:, 0], s["position"][[index[int(i)] for i in walls["id"]]])
        assert np.array_equal(ends[m:, 1], walls["point"])
        cell = {name: np.asarray(v) for name, v in step["cell_data"].items()}
        assert np.array_equal(cell["force"].reshape(-1, 3), np.vstack([pairs["force"], walls["force"]]))
        normal = np.concatenate([pairs["branch"], s["position"][[index[int(i)] for i in walls["id"]]] - walls["point"]])
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        fn = np.einsum("ij,ij->i", np.vstack([pairs["force"], walls["force"]]), normal)
        assert np.allclose(cell["normal_force"], fn, rtol=1e-12, atol=0)
        assert np.median(fn) > 0  # contacts push apart
        assert np.array_equal(cell["kind"], np.r_[np.zeros(m), np.ones(k)])
        assert np.array_equal(cell["id_i"], np.r_[pairs["i"], walls["id"]])
        assert np.array_equal(cell["id_j"], np.r_[pairs["j"], -np.ones(k)])
        assert np.array_equal(cell["wall"], np.r_[-np.ones(m), walls["wall"]])


def polygon_areas(step):
    points = np.asarray(step["points"])
    offsets, conn = step["polys"]["offsets"], step["polys"]["connectivity"]
    areas = []
    for a, b in zip(offsets[:-1], offsets[1:]):
        p = points[conn[a:b]]
        areas.append(0.5 * np.linalg.norm(sum(np.cross(p[q], p[(q + 1) % len(p)]) for q in range(len(p)))))
    return np.asarray(areas)


def wall_names(run_dir):
    first = sorted((run_dir / "snapshots").glob("snap_*.h5"))[0]
    with h5py.File(first, "r") as f:
        return [w.decode() if isinstance(w, bytes) else w for w in f["parameters"].attrs["wall_names"]]


def test_walls_are_surfaces(outputs):
    info = {g: json.loads((outputs[g] / "run_info.json").read_text()) for g in ("cylinder", "slab")}
    c, s = info["cylinder"], info["slab"]
    R, r, H = c["silo_radius"], c["outlet_radius"], c["silo_height"]
    hw, gap, slit, Hs = s["silo_half_width"], s["slab_gap"], s["outlet_half_width"], s["silo_height"]
    expected = {  # area of each wall, in the order of the wall table
        "cylinder": [np.pi * (R * R - r * r), 2 * np.pi * R * H],
        "slab": [2 * (hw - slit) * gap, 2 * hw * Hs, 2 * hw * Hs, gap * Hs, gap * Hs],
    }
    bounds = {"cylinder": ([-R, -R, 0], [R, R, H]), "slab": ([-hw, -gap / 2, 0], [hw, gap / 2, Hs])}
    for geometry, areas in expected.items():
        got = outputs["read"][str(outputs[geometry] / "walls.vtp")]
        assert got["reader"] == "XMLPolyDataReader" and len(got["steps"]) == 1
        step = got["steps"][0]
        assert len(wall_names(outputs[geometry])) == len(areas)
        wall = np.asarray(step["cell_data"]["wall"])
        assert step["polys"]["count"] == len(wall) > 0
        per_wall = np.bincount(wall, weights=polygon_areas(step), minlength=len(areas))
        assert np.allclose(per_wall, areas, rtol=1e-3), (geometry, per_wall, areas)  # 96-gons for circles
        points = np.asarray(step["points"])
        lo, hi = bounds[geometry]
        assert np.allclose(points.min(axis=0), lo, atol=1e-12) and np.allclose(points.max(axis=0), hi, atol=1e-12)


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
def test_snapshots_xdmf_opens_with_the_default_reader(outputs, geometry):
    got = outputs["read"][str(outputs[geometry] / "snapshots.xdmf")]
    snaps = snapshots(outputs[geometry])
    assert got["reader"] == "Xdmf3ReaderS"
    assert got["times"] == [s["time"] for s in snaps]
    for step, s in zip(got["steps"], snaps):
        assert step["n_points"] == len(s["id"])
        assert np.array_equal(step["points"], s["position"])
        for name in ("velocity", "angular_velocity", "radius", "mass", "id"):
            assert np.array_equal(np.asarray(step["point_data"][name]).reshape(s[name].shape), s[name]), name


@pytest.mark.parametrize("grid", list(CG_GRIDS))
def test_cg_fields_open_with_the_default_reader(outputs, grid):
    path = outputs["cg"][grid]
    got = outputs["read"][path + ".xdmf"]
    assert got["reader"] == "Xdmf3ReaderS"
    step = got["steps"][0]
    with h5py.File(path, "r") as f:
        n = f["fields/density"].size
        assert step["n_points"] == n
        if grid == "line":
            assert step["n_cells"] == n  # one vertex per point, so the points render
            assert np.array_equal(step["points"], f["grid/points"][...])
        else:  # ParaView's x, y, z (x = r on axisymmetric grids), x fastest
            z, y, x = np.meshgrid(*(f[f"grid/paraview_{a}"][...] for a in "zyx"), indexing="ij")
            assert np.allclose(step["points"], np.c_[x.ravel(), y.ravel(), z.ravel()], rtol=0, atol=1e-12)
        compared = 0
        for name in f["fields"]:
            if name.endswith("_stderr") and f["fields"][name].size > n:
                continue  # the sidecar lists the standard errors of scalars only
            src = f["paraview"][name] if "paraview" in f and name in f["paraview"] else f["fields"][name]
            values = np.asarray(step["point_data"][name])
            assert np.array_equal(np.nan_to_num(values), np.nan_to_num(src[...].reshape(values.shape))), name
            compared += 1
        assert compared >= 10


def test_export_vtk_reproduces_the_run_time_files(outputs, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(outputs["cylinder"], copy)
    written = ["particles.pvd", "contacts.pvd", "walls.vtp", "snapshots.xdmf"]
    written += [os.path.join("vtk", f) for f in sorted(os.listdir(copy / "vtk"))]
    for name in written:
        os.remove(copy / name)
    hourglass("export-vtk", str(copy))
    for name in written:
        assert filecmp.cmp(copy / name, outputs["cylinder"] / name, shallow=False), name
    bad = subprocess.run([binary(), "export-vtk", str(tmp_path / "nothing")], capture_output=True, text=True)
    assert bad.returncode == 2 and "not a run directory" in bad.stderr
