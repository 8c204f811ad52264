import json
import os

import numpy as np
import pytest

import hourglass
from hourglass.readers import ReadError, find_analyses, read_discharge, read_run_info, read_snapshot

HEADER = "time,step,discharged_mass,discharged_count,column_height,kinetic_energy,contacts\n"


def test_discharge_by_column_name(tmp_path):
    path = tmp_path / "discharge.csv"
    path.write_text(HEADER + "0.0,0,0.0,0,1.0,2.0,10\n0.1,100000,0.24,2,0.99,2.1,12\n")
    log = read_discharge(str(tmp_path))
    assert log["discharged_mass"][1] == pytest.approx(0.24)
    assert log["step"][1] == 100000
    assert log["contacts"].shape == (2,)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty discharge log"),
        ("time,step\n0,0\n", "lacks the column"),
        (HEADER + "0,0,0,0,1,1\n", "line 2: 6 fields"),
        (HEADER + "0,0,x,0,1,1,1\n", "line 2"),
    ],
)
def test_discharge_errors_name_file_and_line(tmp_path, text, message):
    path = tmp_path / "discharge.csv"
    path.write_text(text)
    with pytest.raises(ReadError, match=message):
        read_discharge(str(path))


def test_run_info(tmp_path):
    info = {"geometry": "cylinder", "particle_radius": 1 / 64, "n_particles": 100}
    (tmp_path / "run_info.json").write_text(json.dumps(info))
    assert read_run_info(str(tmp_path))["particle_radius"] == pytest.approx(1 / 64)
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "run_info.json").write_text("{nope")
    with pytest.raises(ReadError, match="line 1"):
        read_run_info(str(tmp_path / "bad"))


def write_h5md_snapshot(path, n=5, contacts=3):
    """A snapshot in the layout of io/snapshot_file.hpp, written here with h5py."""
    h5py = pytest.importorskip("h5py")
    rng = np.random.default_rng(0)
    pos = rng.random((n, 3))
    vel = rng.random((n, 3)) - 0.5
    with h5py.File(path, "w") as f:
        g = f.create_group("particles/all")
        for name, value in (("position", pos), ("velocity", vel), ("angular_velocity", 0 * vel)):
            sub = g.create_group(name)
            sub["value"] = value[None]
            sub["step"] = np.array([1234])
            sub["time"] = np.array([0.5])
        for name, value in (("id", np.arange(n, dtype=np.int64) + 10), ("radius", np.full(n, 0.01)), ("mass", np.full(n, 0.03))):
            sub = g.create_group(name)
            sub["value"] = value[None]
            sub["step"] = np.array([1234])
            sub["time"] = np.array([0.5])
        c = f.create_group("contacts/pair")
        c["i"] = np.arange(contacts, dtype=np.int64) + 10
        c["j"] = np.arange(contacts, dtype=np.int64) + 11
        c["force"] = np.ones((contacts, 3))
        c["branch"] = np.full((contacts, 3), 0.02)
        w = f.create_group("contacts/wall")
        w["id"] = np.array([10], dtype=np.int64)
        w["wall"] = np.array([0], dtype=np.int32)
        w["force"] = np.array([[0.0, 0.0, 1.0]])
        w["point"] = np.array([[0.0, 0.0, 0.0]])
        f.create_group("parameters").attrs["dim"] = 3
    return pos, vel


def test_snapshot_layout(tmp_path):
    pos, vel = write_h5md_snapshot(str(tmp_path / "snap.h5"))
    s = read_snapshot(str(tmp_path / "snap.h5"))
    np.testing.assert_allclose(s["position"], pos)
    np.testing.assert_allclose(s["velocity"], vel)
    assert s["id"].tolist() == [10, 11, 12, 13, 14]
    assert s["time"] == 0.5 and s["step"] == 1234
    assert s["pair_contacts"]["force"].shape == (3, 3)
    assert s["wall_contacts"]["wall"].tolist() == [0]


def test_snapshot_missing_dataset(tmp_path):
    h5py = pytest.importorskip("h5py")
    with h5py.File(tmp_path / "bad.h5", "w") as f:
        f.create_group("particles/all")
    with pytest.raises(ReadError, match="missing dataset"):
        read_snapshot(str(tmp_path / "bad.h5"))


def test_list_snapshots_in_step_order(tmp_path):
    (tmp_path / "snapshots").mkdir()
    for step in (200, 10, 3000):
        (tmp_path / "snapshots" / f"snap_{step:012d}.h5").write_text("")
    (tmp_path / "snapshots" / "other.h5").write_text("")
    names = [os.path.basename(p) for p in hourglass.list_snapshots(str(tmp_path))]
    assert names == ["snap_000000000010.h5", "snap_000000000200.h5", "snap_000000003000.h5"]


def test_tracking_csv(tmp_path):
    import gzip

    text = "frame,time,id,x,y\n0,0.0,1,0.1,0.2\n1,0.01,1,0.1,0.19\n"
    path = tmp_path / "track.csv"
    path.write_text(text)
    t = hourglass.read_tracking_csv(str(path))
    assert t["id"].dtype == np.int64 and t["y"][1] == pytest.approx(0.19)
    with gzip.open(tmp_path / "track.csv.gz", "wt") as f:  # compressed, as the C++ reader takes it
        f.write(text)
    z = hourglass.read_tracking_csv(str(tmp_path / "track.csv.gz"))
    assert all(np.array_equal(t[k], z[k]) for k in t)
    (tmp_path / "cut.gz").write_bytes((tmp_path / "track.csv.gz").read_bytes()[:20])
    with pytest.raises(ReadError, match="gzip-compressed data is corrupt or truncated"):
        hourglass.read_tracking_csv(str(tmp_path / "cut.gz"))


def test_find_analyses(tmp_path):
    for sub in ("3d", "2d"):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "analysis.json").write_text('{"format": "hourglass-analysis"}')
    assert [os.path.basename(os.path.dirname(p)) for p in find_analyses(str(tmp_path))] == ["2d", "3d"]
    (tmp_path / "x.json").write_text('{"format": "other"}')
    with pytest.raises(ReadError, match="not an hourglass analysis"):
        hourglass.read_analysis(str(tmp_path / "x.json"))


def test_cg_field_file_layout(tmp_path):
    h5py = pytest.importorskip("h5py")
    path = tmp_path / "fields.h5"
    stored = np.arange(35.0).reshape(7, 1, 5)  # as the file holds it: (nz, 1, nr), r fastest
    with h5py.File(path, "w") as f:
        f.attrs["kernel"] = "gaussian"
        f.attrs["width"] = 0.0156
        f.attrs["grid_kind"] = "axisymmetric"
        f.attrs["plane"] = "xz"
        f["grid/r"] = np.linspace(0, 1, 5)
        f["grid/z"] = np.linspace(0, 2, 7)
        d = f.create_dataset("fields/kinetic_pressure", data=stored)
        d.attrs["unit"] = "Pa"
        f["fields/kinetic_pressure_stderr"] = np.zeros((7, 1, 5))
        f["fields/velocity"] = np.zeros((7, 1, 5, 3))
    out = hourglass.read_cg_fields(str(path))
    assert out["attributes"]["kernel"] == "gaussian"
    assert out["axes"]["z"].shape == (7,)
    assert out["fields"]["kinetic_pressure"]["unit"] == "Pa"
    # The package's one layout: (n_r, n_z), value [i_r, i_z] = stored [i_z, 0, i_r].
    mean = out["fields"]["kinetic_pressure"]["mean"]
    assert mean.shape == (5, 7) and mean[3, 6] == stored[6, 0, 3]
    assert out["fields"]["kinetic_pressure"]["stderr"].shape == (5, 7)
    assert out["fields"]["velocity"]["mean"].shape == (5, 7, 3)
    assert "kinetic_pressure_stderr" not in out["fields"]
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(ReadError, match="not a coarse-graining field file"):
        hourglass.read_cg_fields(str(tmp_path / "other.h5"))


def test_archive_layout(tmp_path):
    h5py = pytest.importorskip("h5py")
    path = tmp_path / "checkpoint.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = b"hourglass archive"
        f["config_text"] = np.bytes_("[run]\nseed = 1\n")
        f["n_owned"] = np.int64(3)
        f["particle_radius"] = np.full(3, 0.01)
    a = hourglass.read_archive(str(path))
    assert a["config_text"].startswith("[run]") and a["n_owned"] == 3
    assert a["particle_radius"].shape == (3,)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(ReadError, match="not an hourglass archive"):
        hourglass.read_archive(str(tmp_path / "other.h5"))
