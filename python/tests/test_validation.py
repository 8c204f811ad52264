"""Issue 22: the Python layer checks what the C++ side checks (shapes, dtypes, finiteness, signs)
and verifies the checksums of snapshot files. Each bad input: the call, a fragment of the message,
and, for writers, that no file was left behind."""

import os

import numpy as np
import pytest

core = pytest.importorskip("hourglass._core")
import hourglass  # noqa: E402
from hourglass.readers import ReadError, _crc32c_python, crc32c, read_snapshot  # noqa: E402

GRID = {"kind": "cartesian", "x": (0.0, 1.0, 5), "y": (0.0, 1.0, 5), "z": (0.0, 1.0, 5)}


def gas(n=20, seed=1):
    rng = np.random.default_rng(seed)
    return {
        "position": rng.random((n, 3)),
        "velocity": rng.normal(0.0, 0.1, (n, 3)),
        "radius": np.full(n, 0.02),
        "mass": np.full(n, 1e-3),
        "id": np.arange(n),
    }


def changed(**changes):
    snap = gas()
    for key, value in changes.items():
        if callable(value):
            value(snap)
        else:
            snap[key] = value
    return snap


def negative_radius(s):
    s["radius"][4] = -0.02


def nan_velocity(s):
    s["velocity"][2, 1] = np.nan


# (what, snapshot, message fragment, refused by write_snapshot too: shapes and dtypes are checked
# on the way in; values, as in C++, by the coarse-graining)
BAD_SNAPSHOTS = [
    ("positions (3, N)", changed(position=gas()["position"].T.copy()), "pass its transpose", True),
    ("positions flat 3N", changed(position=gas()["position"].reshape(-1)), "expected shape (N, 3)", True),
    ("velocities (3, N)", changed(velocity=gas()["velocity"].T.copy()), "snapshot 'velocity': expected shape (20, 3)", True),
    ("boolean positions", changed(position=gas()["position"] > 0.5), "dtype bool", True),
    ("complex masses", changed(mass=np.full(20, 1e-3 + 0j)), "not a real number type", True),
    ("string radii", changed(radius=np.array(["a"] * 20)), "not a real number type", True),
    ("float ids", changed(id=np.arange(20) + 0.5), "not an integer type", True),
    ("radii (N, 1)", changed(radius=np.full((20, 1), 0.02)), "expected shape (20,)", True),
    ("one mass too few", changed(mass=np.full(19, 1e-3)), "expected shape (20,)", True),
    ("no mass", {k: v for k, v in gas().items() if k != "mass"}, "'mass' is required", True),
    ("dim 4", changed(dim=4), "'dim' must be 2 or 3", True),
    ("NaN time", changed(time=float("nan")), "'time' must be finite", True),
    ("negative radius", changed(radius=negative_radius), "invalid radius", False),
    ("NaN velocity", changed(velocity=nan_velocity), "non-finite", False),
    ("1e200 velocities", changed(velocity=np.full((20, 3), 1e200)), "overflow", False),
]


@pytest.mark.parametrize("what, snap, fragment, writer_refuses", BAD_SNAPSHOTS, ids=[c[0] for c in BAD_SNAPSHOTS])
def test_bad_snapshot_is_refused_and_writes_nothing(tmp_path, what, snap, fragment, writer_refuses):
    with pytest.raises(core.Error) as e:
        core.coarse_grain(snap, GRID, width=0.2, contact_stress=False)
    assert fragment in str(e.value), f"{what}: {e.value}"
    acc = core.CoarseGrainer(GRID, width=0.2, contact_stress=False)
    with pytest.raises(core.Error):
        acc.add(snap)
    assert acc.snapshots == 0
    if writer_refuses:
        with pytest.raises(core.Error, match="snapshot"):
            core.write_snapshot(str(tmp_path / "snap.h5"), snap)
        assert os.listdir(tmp_path) == []


def test_the_same_gas_passes():
    out = core.coarse_grain(gas(), GRID, width=0.2, contact_stress=False)
    assert np.all(out["fields"]["solid_fraction"]["mean"] >= 0.0)
    assert np.isfinite(out["fields"]["kinetic_pressure"]["mean"]).all()


def test_acceleration_pairs_want_rows_of_vectors():
    acc = core.AxialAccelerationAccumulator(bin_width=0.1, n_bins=4)
    s = gas()
    with pytest.raises(core.Error, match="position_a: expected shape \\(20, 3\\).*transpose"):
        acc.add_pair(s["id"], s["position"].T.copy(), s["velocity"], s["id"], s["position"], s["velocity"], 0.01)
    with pytest.raises(core.Error, match="id_b: dtype float64 is not an integer type"):
        acc.add_pair(s["id"], s["position"], s["velocity"], s["id"] * 1.0, s["position"], s["velocity"], 0.01)
    with pytest.raises(core.Error, match="dt must be a positive"):
        acc.add_pair(s["id"], s["position"], s["velocity"], s["id"], s["position"], s["velocity"], -0.01)
    assert acc.pairs == 0


def test_analysis_functions_refuse_bad_arrays():
    h = np.array([0.5, 1.5, 2.5, 3.5])
    f = np.array([1.0, 0.8, 0.5, 0.2])
    e = np.full(4, 0.01)
    # Decreasing h is an error, never a silently sorted (or reversed) integral.
    with pytest.raises(core.Error, match="h must increase strictly"):
        core.integrate_gamma(h[::-1].copy(), f, e)
    assert core.integrate_gamma(h, f, e, n_sigma=0.0)["gamma"] == pytest.approx(2.4)
    with pytest.raises(core.Error, match="x: expected a one-dimensional array, got shape \\(2, 2\\)"):
        core.straight_line_fit(np.ones((2, 2)), np.ones(4))
    with pytest.raises(core.Error, match="time: expected a one-dimensional"):
        core.steady_flow_rate(np.ones((3, 3)), np.ones(9), t_begin=0.0)


def test_crc32c_compiled_and_python_agree():
    rng = np.random.default_rng(3)
    data = rng.random(1000)
    assert core.crc32c(b"123456789") == 0xE3069283  # the standard check value of CRC-32C
    assert _crc32c_python(b"123456789") == 0xE3069283
    assert crc32c(data) == _crc32c_python(data) == core.crc32c(data)
    with pytest.raises(core.Error, match="not C-contiguous"):
        core.crc32c(np.ones((4, 4))[:, ::2])


def contact_snapshot():
    s = gas(12)
    s["time"], s["step"] = 0.25, 4321
    s["angular_velocity"] = np.full((12, 3), 0.5)
    s["pair_contacts"] = {
        "i": np.array([0, 1, 2]),
        "j": np.array([1, 2, 3]),
        "force": np.arange(9.0).reshape(3, 3),
        "branch": np.full((3, 3), 0.01),
    }
    s["wall_contacts"] = {"id": np.array([5]), "wall": np.array([0]), "force": np.array([[0.0, 0.0, 2.0]]),
                          "point": np.array([[0.1, 0.2, 0.0]])}
    return s


def same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    return a == b


def data_regions(path):
    """(offset, size) of every dataset's bytes in the file."""
    import h5py

    regions = []
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                offset = obj.id.get_offset()
                if offset is not None:
                    regions.append((offset, obj.id.get_storage_size()))
        f.visititems(visit)
    return regions


def test_written_snapshot_reads_back(tmp_path):
    path = str(tmp_path / "snap.h5")
    s = contact_snapshot()
    core.write_snapshot(path, s)
    r = read_snapshot(path)
    np.testing.assert_array_equal(r["position"], s["position"])
    np.testing.assert_array_equal(r["pair_contacts"]["force"], s["pair_contacts"]["force"])
    assert r["time"] == 0.25 and r["step"] == 4321 and r["id"].tolist() == list(range(12))


def test_every_bit_flip_is_refused_or_changes_nothing(tmp_path):
    """A flipped bit anywhere in a written snapshot: read_snapshot raises ReadError or returns the
    very same data. 600 bytes of the datasets' data (of ~1400) and 300 bytes elsewhere, one bit each."""
    path = str(tmp_path / "snap.h5")
    core.write_snapshot(path, contact_snapshot())
    original = read_snapshot(path)
    blob = bytearray(open(path, "rb").read())
    rng = np.random.default_rng(22)
    in_data = sorted({o + k for o, size in data_regions(path) for k in range(size)})
    assert len(in_data) > 1000
    in_data = sorted(rng.choice(in_data, size=600, replace=False).tolist())
    elsewhere = [int(k) for k in rng.choice(len(blob), size=300, replace=False) if k not in set(in_data)]
    refused = identical = 0
    flipped = str(tmp_path / "flipped.h5")
    for n, offset in enumerate(in_data + elsewhere):
        damaged = bytearray(blob)
        damaged[offset] ^= 1 << int(rng.integers(8))
        with open(flipped, "wb") as f:
            f.write(damaged)
        try:
            back = read_snapshot(flipped)
        except ReadError:
            refused += 1
            continue
        assert n >= len(in_data), f"a flip at byte {offset} of a dataset's data was not refused"
        assert same(back, original), f"a flip at byte {offset} changed the data without an error"
        identical += 1
    assert refused >= len(in_data)
    print(f"{refused} refused, {identical} identical")


def test_read_archive_verifies_checksums(tmp_path):
    """A real checkpoint of `hourglass run`: read_archive accepts it and refuses every flipped byte
    of its datasets' data (200 of them, strings included)."""
    import subprocess

    binary = os.environ.get("HOURGLASS_BINARY")
    if not binary or not os.path.exists(binary):
        pytest.skip("HOURGLASS_BINARY not set (ctest sets it)")
    tiny = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "tiny.toml")
    run = tmp_path / "run"
    subprocess.run([binary, "run", tiny, "--out", str(run), "--threads", "1", "--set", "particles.count=300",
                    "--set", "fill.settle_max_time=0.03", "--set", "fill.settle_min_time=0.01",
                    "--set", "run.discharge_time=0.01"], check=True, capture_output=True)
    path = str(run / "checkpoint.h5")
    archive = hourglass.read_archive(path)
    assert "particles.count=300" in archive["config_text"]
    blob = bytearray(open(path, "rb").read())
    regions = data_regions(path)
    rng = np.random.default_rng(5)
    offsets = sorted({o + k for o, size in regions for k in range(size)})
    flipped = str(tmp_path / "flipped.h5")
    for offset in rng.choice(offsets, size=200, replace=False):
        damaged = bytearray(blob)
        damaged[int(offset)] ^= 1 << int(rng.integers(8))
        with open(flipped, "wb") as f:
            f.write(damaged)
        with pytest.raises(ReadError):
            hourglass.read_archive(flipped)
