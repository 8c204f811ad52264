"""The slab seen as the experiment sees it: a camera's tracking of the plane.

``write`` turns the snapshots of a slab run into a 2D tracking CSV (the format io/tracking_csv
reads: ``frame, time, id, x, y``, y the image's vertical = the slab's z), positions only, every
``--every``-th snapshot (the camera's frame interval), grains inside a window; a grain re-inserted
at the top between two frames starts a new track (a new id, as a tracker would give it). ``to-run`` turns
such a CSV back into a run directory that ``hourglass analyze`` reads: the velocities from the
frame-to-frame displacements (central difference over frames f-1 and f+1, one-sided at a track's
ends, a detection alone in its track dropped: the rule of io/tracking_csv), the grains in the
plane y = 0 (a camera sees no depth), no contacts; the run's ``run_info.json`` (snapshot interval
set to the frame interval) and ``discharge.csv`` (the flow rate) are carried over.

    python3 -m hourglass.tracking_view write RUN_DIR tracks.csv.gz --every 2 --x-max 0.025 --z-max 0.05
    python3 -m hourglass.tracking_view to-run tracks.csv.gz RUN_DIR OUT_DIR
    hourglass analyze OUT_DIR --acceleration-dt <frame interval>
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import shutil
import sys
from typing import Dict, List

import numpy as np

from .readers import list_snapshots, read_snapshot, read_tracking_csv


_REINSERTED = 0.01  # m: a grain that rose this much between two frames was re-inserted
_LIFE = 1_000_000_000  # id offset of a re-inserted grain's next track


def write_tracking_csv(run_dir: str, path: str, every: int = 2, x_max: float = np.inf, z_max: float = np.inf) -> Dict:
    """Positions of the run's snapshots, every ``every``-th, |x| <= x_max and 0 <= z <= z_max, as a CSV."""
    files = list_snapshots(run_dir)[::every]
    if len(files) < 3:
        raise ValueError(f"{run_dir}: {len(files)} frames; the central difference needs at least 3")
    opener = gzip.open if path.endswith(".gz") else open
    rows = 0
    times: List[float] = []
    last: Dict[int, float] = {}
    life: Dict[int, int] = {}
    with opener(path, "wt") as f:
        f.write(f"# tracking view of {os.path.basename(os.path.normpath(run_dir))}: every {every} snapshot(s), "
                f"|x| <= {x_max:g} m, 0 <= z <= {z_max:g} m; y is the slab's z\n")
        f.write("frame,time,id,x,y\n")
        for frame, name in enumerate(files):
            s = read_snapshot(name, contacts=False)
            p = s["position"]
            keep = (np.abs(p[:, 0]) <= x_max) & (p[:, 2] >= 0.0) & (p[:, 2] <= z_max)
            t = float(s["time"])
            times.append(t)
            for i, x, z in zip(s["id"][keep].tolist(), p[keep, 0].tolist(), p[keep, 2].tolist()):
                if z > last.get(i, np.inf) + _REINSERTED:
                    life[i] = life.get(i, 0) + 1
                last[i] = z
                f.write(f"{frame},{t:.9g},{i + _LIFE * life.get(i, 0)},{x:.9g},{z:.9g}\n")
            rows += int(keep.sum())
    dt = np.diff(times)
    return {"frames": len(files), "rows": rows, "frame_interval": float(np.mean(dt)),
            "frame_interval_spread": float(np.ptp(dt)) if dt.size else 0.0}


def central_velocities(frames: np.ndarray, ids: np.ndarray, time: np.ndarray, pos: np.ndarray):
    """Per detection the velocity (n, 2) from the displacements to frames f-1 and f+1 (central),
    or to the one present (one-sided); a detection in neither has none (mask False)."""
    order = np.lexsort((frames, ids))
    f, i, t, p = frames[order], ids[order], time[order], pos[order]
    same_prev = np.r_[False, (i[1:] == i[:-1]) & (f[1:] == f[:-1] + 1)]
    same_next = np.r_[same_prev[1:], False]
    v = np.full_like(p, np.nan)
    both = same_prev & same_next
    prev = np.roll(np.arange(len(f)), 1)
    nxt = np.roll(np.arange(len(f)), -1)
    for sel, a, b in ((both, prev, nxt), (same_next & ~same_prev, np.arange(len(f)), nxt),
                      (same_prev & ~same_next, prev, np.arange(len(f)))):
        k = np.nonzero(sel)[0]
        v[k] = (p[b[k]] - p[a[k]]) / (t[b[k]] - t[a[k]])[:, None]
    ok = np.empty(len(f), dtype=bool)
    vel = np.empty_like(v)
    ok[order] = same_prev | same_next
    vel[order] = v
    return vel, ok


def tracking_to_run(csv_path: str, run_dir: str, out_dir: str, radius: float, mass: float) -> Dict:
    """The CSV as a run directory for ``hourglass analyze`` (velocities from the displacements)."""
    from ._core import write_snapshot

    d = read_tracking_csv(csv_path)
    frames = np.asarray(d["frame"], dtype=np.int64)
    ids = np.asarray(d["id"], dtype=np.int64)
    time = np.asarray(d["time"], dtype=float)
    pos = np.column_stack([d["x"], d["y"]]).astype(float)
    vel, ok = central_velocities(frames, ids, time, pos)
    os.makedirs(os.path.join(out_dir, "snapshots"), exist_ok=True)
    with open(os.path.join(run_dir, "run_info.json")) as f:
        info = json.load(f)
    uniq = np.unique(frames)
    dt = float(np.mean(np.diff([time[frames == k][0] for k in uniq])))
    dropped = 0
    for k in uniq:
        sel = (frames == k) & ok
        dropped += int(((frames == k) & ~ok).sum())
        n = int(sel.sum())
        zeros = np.zeros(n)
        t = float(time[frames == k][0])
        step = int(round(t / info["dt"]))  # the run's step at the frame's time (analyze reads times from steps)
        snap = {
            "time": t, "step": step, "dim": 3,
            "id": ids[sel], "radius": np.full(n, radius), "mass": np.full(n, mass),
            "position": np.column_stack([pos[sel, 0], zeros, pos[sel, 1]]),
            "velocity": np.column_stack([vel[sel, 0], zeros, vel[sel, 1]]),
            "angular_velocity": np.zeros((n, 3)),
        }
        write_snapshot(os.path.join(out_dir, "snapshots", f"snap_{step:012d}.h5"), snap)
    info["snapshot_interval"] = dt
    info["tracking_view"] = {"csv": os.path.basename(csv_path), "frames": int(uniq.size), "frame_interval": dt,
                             "dropped_alone": dropped}
    with open(os.path.join(out_dir, "run_info.json"), "w") as f:
        json.dump(info, f, indent=1)
    for name in ("discharge.csv", "config.toml"):
        shutil.copy(os.path.join(run_dir, name), os.path.join(out_dir, name))
    return info["tracking_view"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m hourglass.tracking_view", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="a slab run's snapshots as a tracking CSV")
    w.add_argument("run_dir")
    w.add_argument("csv")
    w.add_argument("--every", type=int, default=2, help="snapshots per camera frame (default 2: t_d/4 at t_d/8)")
    w.add_argument("--x-max", type=float, default=np.inf, help="window |x| <= this [m]")
    w.add_argument("--z-max", type=float, default=np.inf, help="window z <= this [m]")
    r = sub.add_parser("to-run", help="a tracking CSV as a run directory for hourglass analyze")
    r.add_argument("csv")
    r.add_argument("run_dir", help="the run the CSV was made from (its run_info.json, discharge.csv)")
    r.add_argument("out_dir")
    a = ap.parse_args(argv)
    if a.cmd == "write":
        if a.every < 1:
            ap.error("--every must be >= 1")
        print(json.dumps(write_tracking_csv(a.run_dir, a.csv, a.every, a.x_max, a.z_max)))
    else:
        with open(os.path.join(a.run_dir, "run_info.json")) as f:
            info = json.load(f)
        print(json.dumps(tracking_to_run(a.csv, a.run_dir, a.out_dir, info["particle_radius"], info["particle_mass"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
