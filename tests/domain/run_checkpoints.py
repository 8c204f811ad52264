"""`hourglass run` under mpirun on 1, 2 and 3 ranks (1 thread each, oversubscribed) and alone on 2
threads: a small silo (examples/tiny.toml, 8800 grains, outlet open from the start, re-insertion on)
for 2000 steps. The checkpoints of the decomposed runs are the same bits, every dataset but the run's own
id, directory and wall time; the single engine's grains (by id) and its springs are those bits too
(its list was rebuilt on other steps, so its list datasets differ). Exits non-zero on a difference.

usage: run_checkpoints.py HOURGLASS_BINARY MPIEXEC SOURCE_DIR WORK_DIR
"""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

OWN = {"run_id", "run_directory", "wall_time", "config_text", "config_effective", "config_hash"}
# The outlet open from the first log row, wide (R = 9.6 r_p) and gravity 4 g: grains leave and are
# re-inserted within the 2000 steps.
SETS = ["--set", "fill.settle_min_time=0.0", "--set", "fill.settle_max_time=0.001", "--set", "run.gravity=40",
        "--set", "outlet.radius=0.15", "--set", "run.discharge_time=0.1104", "--set", "reinsert.check_interval=0.0012"]


def run(cmd, out):
    if os.path.exists(out):
        shutil.rmtree(out)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_WAIT_POLICY="passive")
    p = subprocess.run(cmd + ["--out", out], env=env, capture_output=True, text=True, timeout=1200)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return p.stderr


def datasets(path):
    with h5py.File(path, "r") as f:
        return {k: np.array(f[k][()]) for k in f.keys() if isinstance(f[k], h5py.Dataset)}


def by_id(d):
    order = np.argsort(d["id"], kind="stable")
    return {k: v[order] for k, v in d.items() if k.startswith("particle_")} | {"id": d["id"][order]}


def springs(d):
    """(lower id, higher id) -> spring from the lower id's grain, for springs with a value."""
    out = {}
    ids, off, part, s = d["id"], d["offsets"], d["partners"], d["pair_shear"].reshape(-1, 3)
    for i in range(len(off) - 1):
        for k in range(off[i], off[i + 1]):
            if not s[k].any():
                continue
            a, b = int(ids[i]), int(ids[part[k]])
            out[(min(a, b), max(a, b))] = tuple((s[k] if a < b else -s[k]) + 0.0)
    return out


def main():
    binary, mpiexec, source, work = sys.argv[1:5]
    deck = os.path.join(source, "examples", "tiny.toml")
    os.makedirs(work, exist_ok=True)
    runs = {}
    for n in (1, 2, 3):
        log = run([mpiexec, "--oversubscribe", "-np", str(n), binary, "run", deck, "--threads", "1"] + SETS,
                  os.path.join(work, f"np{n}"))
        runs[n] = datasets(os.path.join(work, f"np{n}", "checkpoint.h5"))
        print(f"{n} rank(s): {log.strip().splitlines()[-1]}")
    run([binary, "run", deck, "--threads", "2"] + SETS, os.path.join(work, "alone"))
    alone = datasets(os.path.join(work, "alone", "checkpoint.h5"))
    base = runs[1]
    assert int(base["step"]) >= 2000, base["step"]
    assert int(base["discharged_count"]) > 50, f"only {base['discharged_count']} grains discharged: not flowing"
    bad = []
    for n in (2, 3):
        for k in sorted(set(base) | set(runs[n])):
            if k in OWN:
                continue
            if k not in runs[n] or k not in base or base[k].shape != runs[n][k].shape or \
                    base[k].tobytes() != runs[n][k].tobytes():
                bad.append(f"{n} ranks: dataset {k} differs from 1 rank's")
    a, b = by_id(base), by_id(alone)
    for k in a:
        if a[k].tobytes() != b[k].tobytes():
            bad.append(f"one engine on 2 threads: {k} differs")
    sa, sb = springs(base), springs(alone)
    if sa != sb:
        bad.append(f"one engine on 2 threads: springs differ ({len(sa)} and {len(sb)} with a value)")
    for k in ("discharged_count", "discharged_mass", "rng_state", "step", "time"):
        if base[k].tobytes() != alone[k].tobytes():
            bad.append(f"one engine on 2 threads: {k} differs")
    print(f"{len(a['id'])} grains, {len(sa)} springs, {int(base['discharged_count'])} grains discharged, "
          f"{int(base['rebuilds'])} list builds")
    if bad:
        sys.exit("\n".join(bad))
    print("the checkpoints of 1, 2 and 3 ranks are the same bits, and one engine's state on 2 threads")


if __name__ == "__main__":
    main()
