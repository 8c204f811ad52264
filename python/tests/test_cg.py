"""The coarse-graining engine through the Python layer: layout, keys, defaults."""

import os
import subprocess

import numpy as np
import pytest

core = pytest.importorskip("hourglass._core")
import hourglass  # noqa: E402

if not getattr(core, "HAS_CG", False):  # pragma: no cover
    pytest.skip("built without the coarse-graining bindings", allow_module_level=True)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def gas(n=400, seed=0):
    rng = np.random.default_rng(seed)
    return {
        "position": rng.random((n, 3)) * [0.4, 0.4, 0.4] + 0.3,
        "velocity": rng.normal(0.0, 0.2, (n, 3)) + [0.0, 0.0, -1.0],
        "radius": np.full(n, 0.005),
        "mass": np.full(n, 2e-3),
        "id": np.arange(n),
    }


def test_mass_and_momentum_conserved_on_a_cartesian_grid():
    snap = gas()
    h = 0.01
    grid = {"kind": "cartesian", "x": (0.2, 0.8, 61), "y": (0.2, 0.8, 61), "z": (0.2, 0.8, 61)}
    # spacing w/2: the Riemann sum of the (cut, renormalised) Gaussian is exact to ~1e-5
    out = core.coarse_grain(snap, grid, width=0.02, contact_stress=False)
    rho = out["fields"]["density"]["mean"]
    assert rho.shape == (61, 61, 61)
    assert rho.sum() * h**3 == pytest.approx(snap["mass"].sum(), rel=2e-5)
    pz = out["fields"]["momentum_density"]["mean"][..., 2]
    assert pz.sum() * h**3 == pytest.approx((snap["mass"] * snap["velocity"][:, 2]).sum(), rel=2e-5)


def one_grain(x, y, z):
    return {"position": np.array([[x, y, z]]), "velocity": np.array([[0.0, 0.0, -1.0]]),
            "radius": np.array([0.01]), "mass": np.array([1.0])}


def test_every_grid_kind_is_indexed_in_axis_order():
    # One grain off-centre: the density peak must sit at the index of its coordinates along
    # each axis, in the order the axes are named (field[i_x, i_y, i_z], field[i_r, i_z]).
    snap = one_grain(0.3, 0.5, 0.7)
    cases = [
        ({"kind": "cartesian", "x": (0, 1, 11), "y": (0, 1, 21), "z": (0, 1, 41)}, (11, 21, 41), (3, 10, 28), "xyz"),
        ({"kind": "axisymmetric", "r": (0, 1, 11), "z": (0, 1, 41), "axis_x": 0.3, "axis_y": 0.5}, (11, 41), (0, 28), "rz"),
        ({"kind": "planar", "plane": "xz", "x": (0, 1, 11), "z": (0, 1, 41)}, (11, 41), (3, 28), "xz"),
        ({"kind": "planar", "plane": "xy", "x": (0, 1, 11), "y": (0, 1, 21)}, (11, 21), (3, 10), "xy"),
    ]
    for grid, shape, peak, names in cases:
        out = core.coarse_grain(snap, grid, width=0.05, contact_stress=False)
        rho = out["fields"]["density"]["mean"]
        assert rho.shape == shape, grid["kind"]
        assert np.unravel_index(np.argmax(rho), rho.shape) == peak, grid
        assert list(out["axes"]) == list(names)
        assert [len(out["axes"][a]) for a in names] == list(shape)
        v = out["fields"]["velocity"]["mean"]
        assert v.shape == shape + (len(out["fields"]["velocity"]["components"]),)
    line = core.coarse_grain(snap, {"kind": "line", "start": [0.3, 0.5, 0.0], "end": [0.3, 0.5, 1.0], "points": 41},
                             width=0.05, contact_stress=False)
    assert line["fields"]["density"]["mean"].shape == (41,)
    assert int(np.argmax(line["fields"]["density"]["mean"])) == 28
    assert line["axes"]["points"].shape == (41, 3)


def test_kinetic_pressure_of_a_gas_is_rho_times_velocity_variance():
    # Uniform gas in a periodic-like large box, sampled at its centre: -tr(sigma_k) = rho <v'^2>
    rng = np.random.default_rng(4)
    n = 20000
    snap = {
        "position": rng.random((n, 3)),
        "velocity": rng.normal(0.0, 0.3, (n, 3)),
        "radius": np.full(n, 0.002),
        "mass": np.full(n, 1e-3),
    }
    grid = {"kind": "points", "points": np.array([[0.5, 0.5, 0.5], [0.4, 0.6, 0.5]])}
    out = core.coarse_grain(snap, grid, width=0.05, contact_stress=False)
    rho = out["fields"]["density"]["mean"]
    pk = out["fields"]["kinetic_pressure"]["mean"]
    assert rho == pytest.approx(n * 1e-3, rel=0.1)
    assert pk / rho == pytest.approx(3 * 0.09, rel=0.15)


def test_axisymmetric_accumulator_over_snapshots_and_the_snapshot_reader(tmp_path):
    from test_readers import write_h5md_snapshot

    write_h5md_snapshot(str(tmp_path / "snap.h5"), n=30, contacts=0)
    snap = hourglass.read_snapshot(str(tmp_path / "snap.h5"), contacts=False)
    acc = hourglass.CoarseGrainer({"kind": "axisymmetric", "r": (0.0, 1.0, 21), "z": (0.0, 1.0, 31)}, width=0.05,
                                  contact_stress=False)
    acc.add(snap)
    acc.add(gas(30, seed=2))
    res = acc.result()
    assert acc.snapshots == 2 and res["snapshots"] == 2
    assert res["fields"]["velocity"]["components"] == ["r", "theta", "z"]
    assert res["fields"]["density"]["mean"].shape == (21, 31)  # (n_r, n_z)
    assert set(res["axes"]) == {"r", "z"}
    assert np.all(res["fields"]["density"]["mean"] >= 0)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda s, g: s.update(velocities=s.pop("velocity")), "snapshot: unknown key 'velocities' (valid keys: position, velocity,"),
        (lambda s, g: s.pop("velocity"), "the key 'velocity' (N, 3) is required for momentum"),
        (lambda s, g: s.pop("mass"), "snapshot: the key 'mass' is required"),
        (lambda s, g: s["pair_contacts"].update(forces=s["pair_contacts"].pop("force")),
         "snapshot['pair_contacts']: unknown key 'forces' (valid keys: i, j, force, branch)"),
        (lambda s, g: g.update(axis_z=0.0), "grid (axisymmetric): unknown key 'axis_z' (valid keys: kind, r, z, axis_x, axis_y)"),
        (lambda s, g: g.update(kind="sphere"), "'kind' must be one of cartesian, axisymmetric, planar, points, line"),
        (lambda s, g: g.update(r=(0.0, 1.0, 2.5)), "grid axis 'r': the number of points must be an integer"),
        (lambda s, g: g.update(z=(1.0, 0.0, 5)), "grid axis 'z': max must be >= min"),
        (lambda s, g: s.pop("pair_contacts"), "pass contact_stress=False"),
    ],
)
def test_typos_and_missing_keys_are_errors_naming_them(change, message):
    snap = gas(20)
    snap["pair_contacts"] = {"i": np.array([0]), "j": np.array([1]), "force": np.zeros((1, 3)), "branch": np.zeros((1, 3))}
    grid = {"kind": "axisymmetric", "r": (0.0, 0.5, 5), "z": (0.0, 1.0, 5)}
    change(snap, grid)
    with pytest.raises(core.ConfigError) as err:
        core.coarse_grain(snap, grid, width=0.05)
    assert message in str(err.value)
    with pytest.raises(core.ConfigError):
        hourglass.CoarseGrainer(grid, width=0.05).add(snap)


def read_dump_frame(path, frame):
    """Rows of frame `frame` of a LIGGGHTS dump, parsed here (numbers only)."""
    frames, rows = [], None
    with open(path) as f:
        for line in f:
            if line.startswith("ITEM: TIMESTEP"):
                rows = []
                frames.append(rows)
            elif line.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")):
                rows.append(None)  # the data rows follow
            elif rows and rows[0] is None and not line.startswith("ITEM"):
                rows.append([float(v) for v in line.split()])
    return np.array(frames[frame][1:])


def test_python_defaults_are_the_toml_defaults_and_files_read_in_the_same_layout(tmp_path):
    # The same frame through `hourglass cg` with only the required TOML keys and through
    # coarse_grain with only the required arguments: the same fields, in the same layout.
    binary = os.environ.get("HOURGLASS_BINARY")
    if not binary or not os.path.exists(binary):
        pytest.skip("HOURGLASS_BINARY (the hourglass command) is not given")
    data = os.path.join(ROOT, "tests", "data", "liggghts_small")
    atoms = read_dump_frame(os.path.join(data, "atoms.dump"), 1)  # id type x y z vx vy vz omega(3) radius mass
    pairs = read_dump_frame(os.path.join(data, "pairs.dump"), 1)  # pos(6) id(3) force(3) contactPoint(3)
    row = {int(i): k for k, i in enumerate(atoms[:, 0])}
    pos = atoms[:, 2:5]
    i = np.array([row[int(v)] for v in pairs[:, 6]])
    j = np.array([row[int(v)] for v in pairs[:, 7]])
    snap = {"position": pos, "velocity": atoms[:, 5:8], "radius": atoms[:, 11], "mass": atoms[:, 12],
            "id": atoms[:, 0].astype(np.int64),
            "pair_contacts": {"i": pairs[:, 6].astype(np.int64), "j": pairs[:, 7].astype(np.int64),
                              "force": pairs[:, 9:12], "branch": pos[i] - pos[j]}}
    (tmp_path / "cg.toml").write_text(
        f'[input]\nformat = "liggghts"\natoms = "{data}/atoms.dump"\npairs = "{data}/pairs.dump"\n'
        'timestep = 1e-6\nt_min = 0.9\n[kernel]\nwidth = 0.02\n[grid]\nkind = "axisymmetric"\n'
        "r_min = 0.0\nr_max = 0.06\nr_points = 7\nz_min = 0.0\nz_max = 0.1\nz_points = 11\n"
    )
    subprocess.run([binary, "cg", str(tmp_path / "cg.toml"), "--out", str(tmp_path / "cg.h5"), "--quiet"],
                   check=True, capture_output=True)
    from_file = hourglass.read_cg_fields(str(tmp_path / "cg.h5"))
    here = hourglass.coarse_grain(snap, {"kind": "axisymmetric", "r": (0.0, 0.06, 7), "z": (0.0, 0.1, 11)}, width=0.02)
    assert set(here["fields"]) == set(from_file["fields"])
    assert "contact_stress" in here["fields"]  # contact_stress defaults to True, as in the TOML
    for name, f in here["fields"].items():
        mine, theirs = f["mean"], from_file["fields"][name]["mean"]
        assert mine.shape == theirs.shape, name
        assert mine.shape[:2] == (7, 11), name
        scale = np.nanmax(np.abs(mine)) or 1.0
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12 * scale, equal_nan=True, err_msg=name)
    assert np.max(np.abs(here["fields"]["contact_pressure"]["mean"])) > 0
