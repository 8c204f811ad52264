"""hourglass.tracking_view: a slab run seen by a camera, on grains with known motion."""

import json
import os

import numpy as np
import pytest

core = pytest.importorskip("hourglass._core")
from hourglass import read_snapshot, read_tracking_csv, tracking_view  # noqa: E402

G, DT = 9.81, 0.0018


def _write_falling_slab(folder, n=200, snaps=9, seed=3):
    """Grains in the plane falling from rest at g/2; grain 0 re-inserted 5 cm up at snapshot 5."""
    rng = np.random.default_rng(seed)
    x0 = np.column_stack([(rng.random(n) - 0.5) * 0.02, (rng.random(n) - 0.5) * 1e-4, 0.01 + rng.random(n) * 0.03])
    os.makedirs(os.path.join(folder, "snapshots"))
    for k in range(snaps):
        tau = k * DT
        pos = x0.copy()
        pos[:, 2] -= 0.25 * G * tau * tau
        vel = np.zeros((n, 3))
        vel[:, 2] = -0.5 * G * tau
        if k >= 5:
            pos[0, 2] += 0.05
        snap = {"time": 1.0 + tau, "step": 100 * (k + 1), "id": np.arange(n, dtype=np.int64), "position": pos,
                "velocity": vel, "radius": np.full(n, 5e-4), "mass": np.full(n, 4e-6), "dim": 3}
        core.write_snapshot(os.path.join(folder, "snapshots", f"snap_{100 * (k + 1):012d}.h5"), snap)
    with open(os.path.join(folder, "run_info.json"), "w") as f:
        json.dump({"geometry": "slab", "snapshot_interval": DT, "dt": DT / 100, "particle_radius": 5e-4, "particle_mass": 4e-6}, f)
    for name in ("discharge.csv", "config.toml"):
        open(os.path.join(folder, name), "w").close()
    return x0


def test_the_camera_frames_give_the_exact_velocity_of_a_uniform_acceleration(tmp_path):
    run, view = str(tmp_path / "run"), str(tmp_path / "view")
    _write_falling_slab(run)
    csv = str(tmp_path / "tracks.csv.gz")
    info = tracking_view.write_tracking_csv(run, csv, every=2)
    assert info["frames"] == 5 and info["frame_interval"] == pytest.approx(2 * DT)
    d = read_tracking_csv(csv)
    assert set(d) >= {"frame", "time", "id", "x", "y"} and "vx" not in d
    # Grain 0 rose 5 cm between frames 2 and 3: the tracker gives it a new id there.
    assert (1_000_000_000 in set(np.asarray(d["id"]).tolist())) and (0 in set(np.asarray(d["id"]).tolist()))
    out = tracking_view.tracking_to_run(csv, run, view, 5e-4, 4e-6)
    assert out["frames"] == 5 and out["frame_interval"] == pytest.approx(2 * DT)
    snaps = sorted(os.listdir(os.path.join(view, "snapshots")))
    assert len(snaps) == 5
    for k, name in enumerate(snaps):
        s = read_snapshot(os.path.join(view, "snapshots", name), contacts=False)
        tau = 2 * k * DT
        others = s["id"] != 0
        others &= s["id"] != 1_000_000_000
        want = -0.5 * G * tau
        if 0 < k < 4:  # central difference: exact for a uniform acceleration (positions kept to 9 digits)
            np.testing.assert_allclose(s["velocity"][others, 2], want, rtol=0, atol=1e-8)
        else:  # one-sided at the track's ends: off by half the frame's change of speed
            err = 0.5 * G * (2 * DT) / 2
            np.testing.assert_allclose(np.abs(s["velocity"][others, 2] - want), err, rtol=1e-6)
        assert np.all(s["position"][:, 1] == 0.0)  # the camera sees no depth
        assert np.all(s["velocity"][:, 0] == 0.0)
    with open(os.path.join(view, "run_info.json")) as f:
        assert json.load(f)["snapshot_interval"] == pytest.approx(2 * DT)


def test_a_detection_alone_in_its_track_is_dropped():
    frames = np.array([0, 1, 2, 0, 2])
    ids = np.array([7, 7, 7, 8, 8])  # grain 8 is missing from frame 1: two lone detections
    time = frames * 0.01
    pos = np.column_stack([np.zeros(5), np.array([0.0, -0.1, -0.2, 1.0, 0.5])])
    vel, ok = tracking_view.central_velocities(frames, ids, time, pos)
    assert ok.tolist() == [True, True, True, False, False]
    np.testing.assert_allclose(vel[:3, 1], -10.0)
