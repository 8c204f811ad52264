"""The coarse-graining engine through the Python layer."""

import math

import numpy as np
import pytest

core = pytest.importorskip("hourglass._core")
import hourglass  # noqa: E402

if not getattr(core, "HAS_CG", False):  # pragma: no cover
    pytest.skip("built without the coarse-graining bindings", allow_module_level=True)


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
    out = core.coarse_grain(snap, grid, width=0.02)
    rho = out["fields"]["density"]["mean"]
    assert rho.shape == (61, 61, 61)
    assert rho.sum() * h**3 == pytest.approx(snap["mass"].sum(), rel=2e-5)
    pz = out["fields"]["momentum_density"]["mean"][..., 2]
    assert pz.sum() * h**3 == pytest.approx((snap["mass"] * snap["velocity"][:, 2]).sum(), rel=2e-5)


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
    out = core.coarse_grain(snap, grid, width=0.05)
    rho = out["fields"]["density"]["mean"]
    pk = out["fields"]["kinetic_pressure"]["mean"]
    assert rho == pytest.approx(n * 1e-3, rel=0.1)
    assert pk / rho == pytest.approx(3 * 0.09, rel=0.15)


def test_axisymmetric_accumulator_over_snapshots_and_the_snapshot_reader(tmp_path):
    from test_readers import write_h5md_snapshot

    write_h5md_snapshot(str(tmp_path / "snap.h5"), n=30, contacts=0)
    snap = hourglass.read_snapshot(str(tmp_path / "snap.h5"), contacts=False)
    acc = core.CoarseGrainer({"kind": "axisymmetric", "r": (0.0, 1.0, 21), "z": (0.0, 1.0, 21)}, width=0.05)
    acc.add(snap)
    acc.add(gas(30, seed=2))
    res = acc.result()
    assert acc.snapshots == 2 and res["snapshots"] == 2
    assert res["fields"]["velocity"]["components"] == ["r", "theta", "z"]
    assert res["fields"]["density"]["mean"].shape == (21, 21)
    assert set(res["axes"]) == {"r", "z"}
    assert np.all(res["fields"]["density"]["mean"] >= 0)


def test_bad_grid_is_an_error():
    with pytest.raises(core.Error, match="kind"):
        core.coarse_grain(gas(10), {"kind": "sphere"}, width=0.01)
