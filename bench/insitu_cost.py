#!/usr/bin/python3
"""Cost and savings of in-situ sampling ([cg] + [acceleration] in the run deck, analysis/insitu.hpp).

One `hourglass run` of examples/tiny.toml (8800 grains, 3D) with snapshot files AND in-situ
sampling at the same times, on the analysis grid of `hourglass analyze` (w = r_p, spacing r_p/2,
r up to the silo radius, z up to the silo top), then the post-processed path over the same
snapshots (`hourglass cg`, `hourglass analyze --source snapshots`) and analyze from the in-situ
outputs (`--source insitu`). Prints one JSON object:
  insitu_seconds_per_snapshot   wall time of the sampling per snapshot, inside the run
  dem_seconds_per_snapshot      wall time of the stepping over one snapshot interval (the run's
                                mean time per step, snapshot files included, times the interval's steps)
  cg_post_seconds_per_snapshot  `hourglass cg` over the snapshot files, per snapshot (reading included)
  snapshot_bytes_per_snapshot   one snapshot file with its contacts
  insitu_bytes                  everything in-situ sampling wrote (field file, blocks, acceleration)
  analyze_seconds               analyze from snapshots / from in-situ outputs
usage: bench/insitu_cost.py [--build build] [--threads 1] [--keep DIR]
About a minute on one free core.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
R_P = 0.015625

CG = f"""
[cg]
[cg.kernel]
width = {R_P}
[cg.grid]
kind = "axisymmetric"
r_min = 0.0
r_max = 0.375
r_spacing = {R_P / 2}
z_min = 0.0
z_max = 1.4
z_spacing = {R_P / 2}
[cg.statistics]
blocks = 4

[acceleration]
"""


def run(cmd, **kw):
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return time.monotonic() - t0, p.stderr


def size(paths):
    return sum(p.stat().st_size for p in paths if p.is_file())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--keep", help="work in this directory and keep it")
    a = ap.parse_args()
    exe = str(Path(a.build) / "bin" / "hourglass")
    work = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="hourglass_insitu_bench_"))
    work.mkdir(parents=True, exist_ok=True)
    deck = work / "deck.toml"
    deck.write_text((ROOT / "examples/tiny.toml").read_text() + CG)
    out = work / "run"
    shutil.rmtree(out, ignore_errors=True)
    t_d = (4 * R_P / 9.81) ** 0.5
    sets = {"fill.settle_max_time": 0.3, "run.discharge_time": 0.2, "output.snapshot_interval": t_d / 8,
            "output.snapshot_start": 0.0}
    cmd = [exe, "run", str(deck), "--out", str(out), "--threads", str(a.threads)]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={v!r}"]
    _, log = run(cmd)
    m = re.search(r"done at t = \S+ s, (\d+) steps in ([0-9.]+) s wall", log)
    steps, run_wall = int(m.group(1)), float(m.group(2))
    man = json.loads((out / "insitu/insitu.json").read_text())
    n = man["snapshots"]
    snaps = sorted((out / "snapshots").glob("snap_*.h5"))
    assert len(snaps) == n, (len(snaps), n)
    insitu_files = [out / "cg.h5", out / "cg.h5.xdmf"] + list((out / "insitu").iterdir())

    cg_deck = work / "cg.toml"
    body = CG.split("[cg]\n", 1)[1].split("[acceleration]")[0].replace("[cg.", "[")
    cg_deck.write_text(body + f'[input]\nformat = "hourglass"\npath = "{out}"\n[output]\npath = "{work}/post.h5"\n')
    cg_wall, _ = run([exe, "cg", str(cg_deck), "--quiet", "--threads", str(a.threads)])
    an = [exe, "analyze", str(out), "--blocks", "4", "--threads", str(a.threads), "--quiet"]
    snap_wall, _ = run(an + ["--source", "snapshots", "--out", str(work / "a_snap.json")])
    insitu_wall, _ = run(an + ["--source", "insitu", "--out", str(work / "a_insitu.json")])

    result = {
        "grains": 8800, "snapshots": n, "threads": a.threads, "grid_points": 49 * (round(1.4 / (R_P / 2)) + 1),
        "insitu_seconds_per_snapshot": man["seconds_per_snapshot"],
        # The stepping (and snapshot-file writing) time of one snapshot interval, settling included
        # in the average.
        "dem_seconds_per_snapshot": (run_wall - man["sampling_seconds"]) / steps * round(sets["output.snapshot_interval"] / 6e-5),
        "run_wall_seconds": run_wall,
        "cg_post_seconds_per_snapshot": cg_wall / n,
        "snapshot_bytes_per_snapshot": size(snaps) / n,
        "snapshot_bytes": size(snaps),
        "insitu_bytes": size(insitu_files),
        "analyze_seconds": {"snapshots": snap_wall, "insitu": insitu_wall},
        "load_average": os.getloadavg(),
    }
    print(json.dumps(result, indent=1))
    if not a.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
