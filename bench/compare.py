#!/usr/bin/python3
"""Side-by-side throughput of hourglass and its peers (issue 4), and the flow-rate cross-check.

  compare.py throughput CASE [--threads 1 2] [--pairs 5] [--steps S] [--quick] ...
  compare.py flowrate [--radii 8 12] [--window 0.2 0.8] ...
  compare.py scan [--sizes 5000 10000 20000 60000 100000 200000] [--threads 1 2] ...

CASE      peer                                          hourglass (its own state, same gas)
flow20k   LIGGGHTS in.bench from restart flow_R8_b      20k gas settled 0.55 s, R = 8 r_p open 0.4 s
          (~21.4k grains, 0.4 s after opening)          (as the peer's flow_R8_b), then timed at dt 1e-6
flow60k   LIGGGHTS in.bench from flow60k_R8_a           60k gas settled >= 1 s, open 0.1 s, timed
flow20k_hertz  flow20k with Hertz-Mindlin on both sides: LIGGGHTS `hertz` (../shared/peers/liggghts/
          hertz/common.in, its decks' wall model switched by the same sed as its README), hourglass
          contact.model = "hertz_mindlin"; E = 2e11 Pa, nu = 0.3, e = 0.962, mu = 0.5 (grains, walls),
          both from the same linear-law states as flow20k
closed20k LAMMPS in.lammps_closed on data.settled20k    20k settled column, outlet closed, timed
closed60k LAMMPS on data.fill60k                        60k settled column, outlet closed, timed

hourglass's initial.state reads only an hourglass checkpoint, so it cannot start from the peer's
grains; it settles its own column from the same gas (20000 grains at volume fraction 0.3 in the
same silo, same contact law), as the issue allows. `compare.py prepare` makes those states once
(under $SCRATCH/hg/); the other subcommands make any that are missing.

Each pair runs the peer and hourglass back to back, the order alternating between pairs (peer first
in even pairs), at the same number of workers (MPI ranks for the peer, threads for hourglass). Peer
throughput = atoms x steps / loop time of the timed run (its 200-step warm-up run excluded);
hourglass throughput = the particle-steps/s its run reports for the stepping loop, or, when its
output has none, N x steps / wall time of the whole process (start-up and output included, so it
understates hourglass; the output says which was used). Peak memory per grain = sum over ranks of
max RSS (/usr/bin/time -v) / N. 'cpu' = (user + sys) / (wall x workers) of each run: below ~0.9
the run shared its cores with other jobs and the pair is less trustworthy. Ratio = hourglass / peer within a pair; median and min..max over
pairs are printed, with each code's median.

The peer states come from bench/peer_prepare.sh (run it first); every hourglass config is
bench/hg_cases/silo.toml with its placeholders filled here.
Results: JSON under bench/peer_results/ (raw per-run numbers), logs under $SCRATCH/cmp/.
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
# Defaults beside the repository (../shared holds the peers' decks); the environment overrides them.
PEER_DECKS = Path(os.environ.get("PEER_DECKS", REPO.parent / "shared" / "peers" / "liggghts"))
SCRATCH = Path(os.environ.get("SCRATCH", REPO.parent / "scratch" / "bench"))
PY = "/usr/bin/python3"
NICE = os.environ.get("NICE", "5")

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
RSS = re.compile(r"Maximum resident set size \(kbytes\): (\d+)")
WALL = re.compile(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([0-9.]+)")
# hourglass's own throughput report; the last match in its output counts
HG_RATE = re.compile(r"([0-9.]+(?:[eE][+-]?\d+)?)\s*particle[- ]steps/s")
# The done line's wall-clock rate ("... (R particle-steps/s on N threads; ... CPU: R' particle-steps/s if every
# thread had its own core ...)"): R is the throughput; R' (per CPU-second) only equals it on an idle machine.
HG_WALL_RATE = re.compile(r"([0-9.]+(?:[eE][+-]?\d+)?)\s*particle-steps/s on \d+ threads?")

CASES = {
    "flow20k": dict(peer="liggghts", steps=20000, quick_steps=2000, restart="flow_R8_b", zins=(0.70, 0.80)),
    "flow20k_hertz": dict(peer="liggghts", steps=20000, quick_steps=2000, restart="flow_R8_b", zins=(0.70, 0.80),
                          hertz=True),
    "flow60k": dict(peer="liggghts", steps=10000, quick_steps=1000, restart="flow60k_R8_a", zins=(2.03, 2.13)),
    "closed20k": dict(peer="lmp", steps=20000, quick_steps=2000, data="data.settled20k"),
    "closed60k": dict(peer="lmp", steps=10000, quick_steps=1000, data="data.fill60k"),
}


def rel(path):
    """A path as recorded in peer_results/: relative to the repository (no folder of this machine)."""
    return os.path.relpath(str(path), str(REPO))


def sh(cmd, cwd, log=None):
    """Run cmd (list) at lower priority; return wall seconds. Raises with the log tail on failure."""
    t0 = time.monotonic()
    with open(log, "w") if log else open(os.devnull, "w") as out:
        rc = subprocess.call(["nice", "-n", NICE] + cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)
    wall = time.monotonic() - t0
    if rc != 0:
        tail = Path(log).read_text(errors="replace")[-2000:] if log else ""
        raise RuntimeError(f"command failed (rc {rc}): {' '.join(map(str, cmd))}\n{tail}")
    return wall


CPU_TIME = re.compile(r"(?:User|System) time \(seconds\): ([0-9.]+)")


def time_records(prefix):
    """Per-process /usr/bin/time -v records: max RSS list [bytes], wall [s] of the longest."""
    rss, wall = [], None
    for fn in sorted(Path(prefix).parent.glob(Path(prefix).name + ".time.*")):
        txt = fn.read_text()
        m = RSS.search(txt)
        if m:
            rss.append(int(m.group(1)) * 1024)
        m = WALL.search(txt)
        if m:
            w = int(m.group(1) or 0) * 3600 + int(m.group(2)) * 60 + float(m.group(3))
            wall = max(wall or 0.0, w)
    return rss, wall


def cpu_share(prefix, workers):
    """(user + sys) / (wall x workers) of a run: below ~0.9 the run was squeezed by other jobs."""
    cpu, wall = 0.0, 0.0
    for fn in Path(prefix).parent.glob(Path(prefix).name + ".time.*"):
        txt = fn.read_text()
        cpu += sum(float(v) for v in CPU_TIME.findall(txt))
        m = WALL.search(txt)
        if m:
            wall = max(wall, int(m.group(1) or 0) * 3600 + int(m.group(2)) * 60 + float(m.group(3)))
    return cpu / (wall * workers) if wall > 0 else float("nan")


# The core every one-worker run is pinned to (both codes). The two cores of this machine do not run
# equally fast (bench/speedup_steps.py measured one 1.27x the other), and an unpinned run lands on
# either: one-worker ratios are only fair with both codes on the same core.
ONE_WORKER_CORE = "0"


def timed(prefix, np_, exe_args, mpi, workers=None):
    """Wrap exe_args so each process (rank) writes its /usr/bin/time -v record to prefix.time.<rank>;
    a one-worker run is pinned to ONE_WORKER_CORE."""
    inner = ["sh", "-c", 'exec /usr/bin/time -v -o "$0.time.${OMPI_COMM_WORLD_RANK:-0}" "$@"', str(prefix)]
    pin = ["taskset", "-c", ONE_WORKER_CORE] if (workers or np_) == 1 else []
    if mpi:
        # --bind-to none: Open MPI's own binding would override the pinning.
        return pin + ["mpirun", "--allow-run-as-root", "--bind-to", "none" if pin else "core", "-np", str(np_)] + inner + exe_args
    return pin + inner + exe_args


# ---------------------------------------------------------------- peer side
def hertz_dir():
    """A LIGGGHTS working dir for the Hertz runs: the hertz common.in, the decks' wall model switched
    (../shared/peers/liggghts/hertz/README.md), meshes/ and restart/ of the scratch dir linked."""
    d = SCRATCH / "hertz"
    d.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(PEER_DECKS / "hertz" / "common.in", d / "common.in")
    deck = (PEER_DECKS / "in.bench").read_text().replace("hooke/stiffness", "hertz")
    (d / "in.bench_hertz").write_text(deck)
    for sub in ("meshes", "restart"):
        if not (d / sub).exists():
            (d / sub).symlink_to(SCRATCH / sub)
    return d


def run_peer(case, np_, steps, tag):
    c = CASES[case]
    prefix = SCRATCH / "cmp" / tag
    prefix.parent.mkdir(parents=True, exist_ok=True)
    log = SCRATCH / "cmp" / f"log.{tag}"
    cwd = SCRATCH
    if c.get("hertz"):
        cwd = hertz_dir()
        args = ["liggghts", "-log", str(log), "-in", "in.bench_hertz",
                "-var", "RESTART", f"restart/{c['restart']}.restart", "-var", "PLATE", "meshes/plate_R8.stl",
                "-var", "NRUN", str(steps), "-var", "THERMO", "5000",
                "-var", "ZINS0", str(c["zins"][0]), "-var", "ZINS1", str(c["zins"][1])]
    elif c["peer"] == "liggghts":
        args = ["liggghts", "-log", str(log), "-in", str(PEER_DECKS / "in.bench"),
                "-var", "RESTART", f"restart/{c['restart']}.restart", "-var", "PLATE", "meshes/plate_R8.stl",
                "-var", "NRUN", str(steps), "-var", "THERMO", "5000",
                "-var", "ZINS0", str(c["zins"][0]), "-var", "ZINS1", str(c["zins"][1])]
    else:
        args = ["lmp", "-log", str(log), "-in", str(PEER_DECKS / "in.lammps_closed"),
                "-var", "DATA", c["data"], "-var", "NRUN", str(steps), "-var", "THERMO", "5000"]
    for old in prefix.parent.glob(prefix.name + ".time.*"):
        old.unlink()
    sh(timed(prefix, np_, args, mpi=True), cwd=cwd, log=str(prefix) + ".out")
    txt = log.read_text(errors="replace")
    loops = LOOP.findall(txt)
    if not loops:
        raise RuntimeError(f"{log}: no Loop time line")
    t, procs, st, atoms = loops[-1]
    t, st, atoms = float(t), int(st), int(atoms)
    rss, _ = time_records(prefix)
    return {"code": c["peer"], "workers": int(procs), "atoms": atoms, "steps": st, "loop_s": t,
            "pss": atoms * st / t, "timing": "loop", "rss_bytes": sum(rss), "cpu_share": cpu_share(prefix, np_),
            "bytes_per_grain": sum(rss) / atoms, "log": rel(log)}


# ---------------------------------------------------------------- hourglass side
# hourglass cannot read a LIGGGHTS state as its initial state (initial.state takes an hourglass
# checkpoint), so it makes its own from the peer's gas parameters (the issue allows either):
# settle -> settledNk/out/checkpoint.h5 ; open (R = 8 r_p) -> flowNk/out/checkpoint.h5.
RP = 0.015625
BASE = {"SEED": 20151, "DT": "5.0e-6", "T_DISCHARGE": 0.0, "COUNT": 20000, "SILO_RADIUS": 0.5,
        "HEIGHT": 1.6, "OUTLET_RADIUS": 8 * RP, "VOLUME_FRACTION": 0.3, "SETTLE_ENERGY": 3.7e-4,
        "SETTLE_MIN": 0.55, "SETTLE_MAX": 2.0, "LOG_INTERVAL": 0.005, "STATE": "",
        "KN": "1.0e8", "KT": "2.857142857e7", "NU_N": 1000.0, "NU_T": 333.3333333,
        "PARTICLE_SIZE": f"radius = {RP}"}
# The N scan's grains: kn = 1e6 N/m with nu_n = 100 1/s (the reduced preset's law: restitution
# unchanged, contact time 10x longer), so a column settles at dt = 5e-5 s in 12000 steps instead
# of 120000. The per-step cost of a contact does not depend on kn, so its throughput at dt = 1e-6
# stands for the stiff column's; what changes is only how fast the state was made.
SOFT = {"KN": "1.0e6", "KT": "2.857142857e5", "NU_N": 100.0, "NU_T": 33.33333333}
# opened at the first log step: settle_min 0 and an energy bound every state is below
OPEN_AT_ONCE = {"SETTLE_MIN": 0.0, "SETTLE_MAX": 0.0, "SETTLE_ENERGY": 1.0e9}
STATES = {   # name: (values over BASE, state it starts from)
    "settled20k": ({}, None),
    "flow20k": (dict(OPEN_AT_ONCE, T_DISCHARGE=0.4), "settled20k"),          # peer: flow_R8_b, 0.4 s
    # gas column 4.34 m high: free fall ~0.94 s, so settle at least 1 s
    "settled60k": ({"COUNT": 60000, "HEIGHT": 4.6, "SETTLE_MIN": 1.0, "SETTLE_MAX": 3.0}, None),
    "flow60k": (dict(OPEN_AT_ONCE, COUNT=60000, HEIGHT=4.6, T_DISCHARGE=0.1), "settled60k"),  # peer: 0.1 s
}
# The Hertz-Mindlin law of the peer's hertz/common.in, in hourglass keys (replaces [contact]).
HERTZ_CONTACT = """[contact]
model = "hertz_mindlin"
particle_material = "steel"
impact_velocity = 1.0              # m/s (only for the printed t_c and the dt bound)

[[material]]
name = "steel"
youngs_modulus = 2.0e11            # Pa
poisson_ratio = 0.3
density = 7520.0                   # kg/m^3
friction = 0.5
restitution = 0.962

"""
TIMED = {"flow20k": ("flow20k", {}), "flow20k_hertz": ("flow20k", {}), "flow60k": ("flow60k", {"COUNT": 60000, "HEIGHT": 4.6}),
         "closed20k": ("settled20k", {}), "closed60k": ("settled60k", {"COUNT": 60000, "HEIGHT": 4.6})}


def hourglass_binary(arg):
    for cand in [arg, REPO / "build-bench/bin/hourglass", REPO / "build/bin/hourglass"]:
        if cand and Path(cand).is_file() and os.access(cand, os.X_OK):
            if arg and Path(cand) != Path(arg):
                print(f"note: --hourglass {arg} is not an executable; using {cand}")
            stamp = time.strftime("%Y-%m-%d %H:%M", time.gmtime(Path(cand).stat().st_mtime))
            print(f"hourglass binary: {rel(Path(cand).resolve())} (built {stamp} UTC)", flush=True)
            return str(cand)
    raise SystemExit("no hourglass binary: build target hourglass_cli in build-bench (see bench/README.md) "
                     "or pass --hourglass PATH")


def config_text(values, hertz=False):
    text = (HERE / "hg_cases" / "silo.toml").read_text()
    if hertz:
        text, n = re.subn(r"^\[contact\]\n(?:.*\n)*?(?=\[silo\])", HERTZ_CONTACT, text, flags=re.M)
        if n != 1:
            raise SystemExit("hg_cases/silo.toml: no [contact] table before [silo] to replace")
    for k, v in values.items():
        text = text.replace(f"@{k}@", str(v))
    left = sorted(set(re.findall(r"@([A-Z0-9_]+)@", text)))
    if left:
        raise SystemExit(f"hg_cases/silo.toml: placeholders without a value: {left}")
    return text


def hg_run(binary, d, values, threads, timed_run=False, hertz=False):
    """One hourglass run in directory d (fresh); returns (stdout text, wall s, rss list, time-v wall)."""
    d = Path(d)
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    cfg = d / "config.in.toml"
    cfg.write_text(config_text(values, hertz))
    args = [binary, "run", str(cfg), "--out", str(d / "out"), "--threads", str(threads)]
    wall = sh(timed(d / "hg", 1, args, mpi=False, workers=threads), cwd=d, log=str(d / "hg.out"))
    rss, twall = time_records(d / "hg")
    return (d / "hg.out").read_text(errors="replace"), wall, rss, twall


def hg_state(binary, name, threads=2):
    """Checkpoint of a prepared hourglass state (made on first use, at `threads` threads)."""
    ck = SCRATCH / "hg" / name / "out" / "checkpoint.h5"
    if ck.exists():
        return ck
    over, parent = STATES[name]
    values = dict(BASE, **over)
    if parent:
        values["STATE"] = hg_state(binary, parent, threads)
    print(f"preparing hourglass state {name} (dt {values['DT']} s) ...", flush=True)
    t0 = time.monotonic()
    hg_run(binary, SCRATCH / "hg" / name, values, threads)
    if not ck.exists():
        raise RuntimeError(f"hourglass run for state {name} left no {ck}")
    print(f"  {name}: {time.monotonic() - t0:.0f} s", flush=True)
    return ck


def closed_values(steps):
    """Keys for `steps` steps at dt = 1e-6 of a closed column from `state`. Every prepared state
    was taken with its outlet open (a settle run ends by opening it), so a run from it is in its
    discharge phase from the first step and runs discharge_time past that: the orifice is shut by
    giving it zero radius, and discharge_time = steps x dt."""
    return {"OUTLET_RADIUS": 0.0, "T_DISCHARGE": f"{steps * 1e-6:.9g}", "LOG_INTERVAL": 1e-3}


STEPS_DONE = re.compile(r"done at t = [0-9.eE+-]+ s, (\d+) steps in ([0-9.]+) s wall")


def run_hourglass(binary, case, threads, steps, tag):
    state, over = TIMED[case]
    t_run = steps * 1e-6
    values = dict(BASE, **over, DT="1.0e-6", STATE=hg_state(binary, state))
    if case.startswith("flow"):
        # opens at the first log step (0.5 ms = 500 steps closed), then `steps` steps of discharge
        values.update(OPEN_AT_ONCE, T_DISCHARGE=f"{t_run:.9g}", LOG_INTERVAL=5e-4)
    else:
        values.update(closed_values(steps))
    d = SCRATCH / "cmp" / tag
    out, wall, rss, twall = hg_run(binary, d, values, threads, hertz=CASES.get(case, {}).get("hertz", False))
    info = json.loads((d / "out" / "run_info.json").read_text())
    n = int(info["n_particles"])
    rates = HG_WALL_RATE.findall(out) or HG_RATE.findall(out)
    done = STEPS_DONE.findall(out)
    total_steps = int(done[-1][0]) if done else steps
    if rates:
        pss, timing = float(rates[-1]), "reported"
    else:
        pss, timing = n * total_steps / (twall or wall), "wall (incl. start-up)"
    return {"code": "hourglass", "workers": threads, "atoms": n, "steps": total_steps,
            "wall_s": twall or wall, "pss": pss, "timing": timing, "rss_bytes": sum(rss),
            "cpu_share": cpu_share(d / "hg", threads),
            "bytes_per_grain": sum(rss) / n, "dir": rel(d)}


# ---------------------------------------------------------------- reporting
def spread(xs):
    return f"{statistics.median(xs):.3g} [{min(xs):.3g}..{max(xs):.3g}]"


def cmd_throughput(a):
    c = CASES[a.case]
    steps = a.steps or (c["quick_steps"] if a.quick else c["steps"])
    pairs = a.pairs or (2 if a.quick else 5)
    binary = None if a.peer_only else hourglass_binary(a.hourglass)
    rows = []
    for threads in a.threads:
        for k in range(pairs):
            order = ["peer", "hg"] if k % 2 == 0 else ["hg", "peer"]
            pair = {"case": a.case, "workers": threads, "pair": k, "order": order}
            for who in order:
                tag = f"{a.case}_w{threads}_p{k}_{who}"
                if who == "peer":
                    pair["peer"] = run_peer(a.case, threads, steps, tag)
                elif binary:
                    pair["hg"] = run_hourglass(binary, a.case, threads, steps, tag)
            if "hg" in pair:
                pair["ratio"] = pair["hg"]["pss"] / pair["peer"]["pss"]
            rows.append(pair)
            p, h = pair["peer"], pair.get("hg")
            print(f"{a.case} w={threads} pair {k} ({'/'.join(order)}): {p['code']} {p['pss']:.3e} p-s/s "
                  f"({p['bytes_per_grain']:.0f} B/grain, cpu {p['cpu_share']:.2f})"
                  + (f" | hourglass {h['pss']:.3e} p-s/s [{h['timing']}] ({h['bytes_per_grain']:.0f} B/grain, "
                     f"cpu {h['cpu_share']:.2f})"
                     f" | ratio {pair['ratio']:.2f}" if h else ""), flush=True)
    print(f"\nsummary {a.case}, {steps} steps/run, median [min..max] over pairs")
    summary = []
    for threads in a.threads:
        sel = [r for r in rows if r["workers"] == threads]
        s = {"workers": threads, "pairs": len(sel),
             "peer_pss_median": statistics.median(r["peer"]["pss"] for r in sel),
             "peer_bytes_per_grain": statistics.median(r["peer"]["bytes_per_grain"] for r in sel)}
        line = f"  {threads} worker(s): {sel[0]['peer']['code']} {spread([r['peer']['pss'] for r in sel])} p-s/s"
        if all("ratio" in r for r in sel) and sel:
            s.update({"hg_pss_median": statistics.median(r["hg"]["pss"] for r in sel),
                      "hg_bytes_per_grain": statistics.median(r["hg"]["bytes_per_grain"] for r in sel),
                      "ratio_median": statistics.median(r["ratio"] for r in sel),
                      "ratio_min": min(r["ratio"] for r in sel), "ratio_max": max(r["ratio"] for r in sel)})
            line += (f"; hourglass {spread([r['hg']['pss'] for r in sel])} p-s/s; "
                     f"ratio {spread([r['ratio'] for r in sel])}; memory {s['peer_bytes_per_grain']:.0f} vs "
                     f"{s['hg_bytes_per_grain']:.0f} B/grain")
        summary.append(s)
        print(line)
    if len(a.threads) > 1 and all("hg_pss_median" in s for s in summary):
        base = summary[0]["hg_pss_median"]
        for s in summary[1:]:
            print(f"  hourglass speed-up {s['workers']} vs {summary[0]['workers']} worker(s): "
                  f"{s['hg_pss_median'] / base:.2f}")
    out = Path(a.json or HERE / "peer_results" / f"compare_{a.case}{'_quick' if a.quick else ''}.json")
    out.write_text(json.dumps({"case": a.case, "steps": steps, "load_at_start": os.getloadavg(),
                               "summary": summary, "pairs": rows}, indent=1) + "\n")
    print(f"wrote {out}")


def flowrate_json(kind, files, window, label, js, open_log=None):
    cmd = [PY, str(HERE / "flowrate_blocks.py"), kind, *map(str, files), "--window", *map(str, window),
           "--label", label, "--json", str(js)]
    if open_log:
        cmd += ["--open-log", str(open_log), "--dt", "5e-6"]
    subprocess.check_call(cmd)
    return json.loads(Path(js).read_text())


def liggghts_rate(R, window):
    """LIGGGHTS rate at R r_p: the main chain (logs a, b, c of peer_prepare.sh) over `window`, and,
    where a replica continuation exists (log.flowR<R>r, in.discharge_seed from the 0.4 s restart with
    another insertion seed), that too over [0.45 s, window end]; the first 0.05 s of the replica are
    left out because it starts from the main chain's state. The two are averaged with weights
    proportional to their window lengths (not 1/sigma^2: the sigmas are estimates themselves)."""
    res = HERE / "peer_results"
    if not (SCRATCH / f"log.flowR{R}a").exists():
        # A machine without the peer's discharge runs (peer_prepare.sh takes hours): the result
        # they gave, as committed, so that a new hourglass build can still be checked against it.
        for name in (f"flowrate_liggghts_R{R}_combined.json", f"flowrate_liggghts_R{R}.json"):
            if (res / name).exists():
                stored = json.loads((res / name).read_text())
                span = stored.get("window_s")
                print(f"LIGGGHTS R={R} r_p: no peer logs under {SCRATCH}; using the stored result "
                      f"peer_results/{name}: {stored['rate_kg_s']:.2f} +- {stored['stderr_kg_s']:.2f} kg/s "
                      f"(its own window {span if span else 'per part'}; --window {window} does not apply)")
                return dict(stored, source=f"stored peer_results/{name}")
        raise SystemExit(f"LIGGGHTS R={R} r_p: no logs under {SCRATCH} and no stored result: run bench/peer_prepare.sh flow")
    main = flowrate_json("liggghts", [SCRATCH / f"log.flowR{R}{s}" for s in "bc"], window,
                         f"LIGGGHTS R={R} r_p", res / f"flowrate_liggghts_R{R}.json",
                         open_log=SCRATCH / f"log.flowR{R}a")
    rep_log = SCRATCH / f"log.flowR{R}r"
    if not rep_log.exists():
        return main
    t0 = max(window[0], 0.45)
    try:
        rep = flowrate_json("liggghts", [rep_log], [t0, window[1]], f"LIGGGHTS R={R} r_p replica",
                            res / f"flowrate_liggghts_R{R}_replica.json", open_log=SCRATCH / f"log.flowR{R}a")
    except subprocess.CalledProcessError:
        print(f"replica log {rep_log}: too short yet, main chain only")
        return main
    parts = [main, rep]
    w = [p["window_s"][1] - p["window_s"][0] for p in parts]
    rate = sum(wi * p["rate_kg_s"] for wi, p in zip(w, parts)) / sum(w)
    err = math.sqrt(sum((wi * p["stderr_kg_s"]) ** 2 for wi, p in zip(w, parts))) / sum(w)
    comb = {"rate_kg_s": rate, "stderr_kg_s": err, "rel_err": err / rate, "parts": parts,
            "combination": "window-length weighted mean of independent runs"}
    print(f"LIGGGHTS R={R} r_p combined ({w[0]:.2f} s + {w[1]:.2f} s): W = {rate:.2f} +- {err:.2f} kg/s "
          f"({100 * err / rate:.1f} %)")
    (res / f"flowrate_liggghts_R{R}_combined.json").write_text(json.dumps(comb, indent=1) + "\n")
    return comb


def cmd_flowrate(a):
    """LIGGGHTS rates from the peer_prepare discharge logs; hourglass from its own discharge runs."""
    binary = None if a.peer_only else hourglass_binary(a.hourglass)
    hg_window = a.hg_window or a.window
    results = []
    for R in a.radii:
        peer = liggghts_rate(R, a.window)
        row = {"R_over_rp": R, "liggghts": peer}
        if binary:
            d = SCRATCH / "cmp" / f"flowrate_hg_R{R}"
            if d.exists() and not a.reuse:
                shutil.rmtree(d)
            if not (d / "out" / "discharge.csv").exists():
                # same gas and settle as the peer's in.fill, then the window's length of discharge;
                # --from-settled skips the settle by opening the prepared settled20k column at once
                values = dict(BASE, OUTLET_RADIUS=R * RP, T_DISCHARGE=hg_window[1], SEED=a.seed)
                if a.from_settled:
                    values.update(OPEN_AT_ONCE, STATE=hg_state(binary, "settled20k", a.threads))
                hg_run(binary, d, values, a.threads)
            hg = flowrate_json("hourglass", [d / "out" / "discharge.csv"], hg_window, f"hourglass R={R} r_p",
                               HERE / "peer_results" / f"flowrate_hourglass_R{R}.json")
            comb = math.hypot(hg["stderr_kg_s"], peer["stderr_kg_s"])
            diff = hg["rate_kg_s"] - peer["rate_kg_s"]
            row.update({"hourglass": hg, "difference_kg_s": diff, "combined_err_kg_s": comb,
                        "agree_within_combined_error": abs(diff) <= comb})
            print(f"R={R} r_p: hourglass {hg['rate_kg_s']:.1f} +- {hg['stderr_kg_s']:.1f}, LIGGGHTS "
                  f"{peer['rate_kg_s']:.1f} +- {peer['stderr_kg_s']:.1f} kg/s; difference {diff:+.1f} = "
                  f"{diff / comb:+.2f} combined sigma -> {'agree' if abs(diff) <= comb else 'DISAGREE'}")
        results.append(row)
        (HERE / "peer_results" / f"flowrate_compare_R{R}.json").write_text(json.dumps(row, indent=1) + "\n")


def scan_geometry(n, geometry, settle):
    """(silo radius, gas height, settle min, settle max, state name) of the scan's N-grain column.
    wide: the radius grows as sqrt(N), every column as high as the 20k one (~0.7 m);
    tall: the paper's silo width (radius 32 r_p = 0.5 m) for every N, the gas (and the column)
    growing in height as N, as the 60k benchmark case does (gas 1.6 m high at 20k, 4.6 m at 60k)."""
    if geometry == "wide":
        return 0.5 * math.sqrt(n / 20000.0), 1.6, settle, 1.0, f"scan_soft_{n}"
    height = 0.1 + 1.5 * n / 20000.0
    fall = math.sqrt(2.0 * height / 9.81)  # free fall of the top of the gas
    lo = max(settle, fall + 0.4)
    return 0.5, height, lo, lo + 1.0, f"scan_tall_{n}"


def cmd_scan(a):
    """hourglass throughput against N: closed silos of either geometry (scan_geometry), each settled
    from the peer's gas with the SOFT contact law at dt = 5e-5 s, then timed at dt = 1e-6 s with the
    outlet closed."""
    binary = hourglass_binary(a.hourglass)
    rows = []
    for n in a.sizes:
        radius, height, settle_min, settle_max, name = scan_geometry(n, a.geometry, a.settle)
        geo = {"COUNT": n, "SILO_RADIUS": f"{radius:.6g}", "HEIGHT": f"{height:.6g}", **SOFT}
        ck = SCRATCH / "hg" / name / "out" / "checkpoint.h5"
        if not ck.exists():
            print(f"preparing {name} (silo radius {radius:.3f} m, gas {height:.2f} m high) ...", flush=True)
            hg_run(binary, SCRATCH / "hg" / name, dict(BASE, **geo, DT="5.0e-5", SETTLE_MIN=settle_min,
                                                        SETTLE_MAX=settle_max, SETTLE_ENERGY=1e-4), a.prepare_threads)
        steps = max(1000, int(a.particle_steps / n) // 1000 * 1000)
        for threads in ([] if a.prepare_only else a.threads):
            values = dict(BASE, **geo, DT="1.0e-6", STATE=ck, **closed_values(steps))
            run_dir = SCRATCH / "cmp" / f"{name}_w{threads}"
            out, wall, rss, twall = hg_run(binary, run_dir, values, threads)
            rates = HG_WALL_RATE.findall(out) or HG_RATE.findall(out)
            pss = float(rates[-1]) if rates else n * steps / (twall or wall)
            rows.append({"n": n, "threads": threads, "steps": steps, "geometry": a.geometry,
                         "silo_radius_m": radius, "gas_height_m": height, "pss": pss,
                         "timing": "reported" if rates else "wall", "bytes_per_grain": sum(rss) / n,
                         "cpu_share": cpu_share(run_dir / "hg", threads)})
            print(f"N={n:7d} threads={threads} steps={steps:6d}: {pss:.3e} p-s/s "
                  f"({rows[-1]['timing']}), {rows[-1]['bytes_per_grain']:.0f} B/grain, cpu {rows[-1]['cpu_share']:.2f}",
                  flush=True)
    if a.prepare_only:
        return
    ns = sorted({r["n"] for r in rows})
    for threads in a.threads:
        sel = {r["n"]: r["pss"] for r in rows if r["threads"] == threads}
        if len(sel) >= 2:
            # linear cost in N <=> constant p-s/s: report the spread of p-s/s over N
            v = [sel[k] for k in ns if k in sel]
            print(f"threads={threads}: p-s/s from {min(v):.3e} to {max(v):.3e} over N = {ns[0]}..{ns[-1]} "
                  f"(max/min {max(v) / min(v):.2f})")
    if len(a.threads) > 1:
        for n in ns:
            r1 = [r["pss"] for r in rows if r["n"] == n and r["threads"] == a.threads[0]]
            r2 = [r["pss"] for r in rows if r["n"] == n and r["threads"] == a.threads[-1]]
            if r1 and r2:
                print(f"N={n}: {a.threads[-1]} vs {a.threads[0]} threads speed-up {r2[0] / r1[0]:.2f}")
    out = Path(a.json or HERE / "peer_results" / "hg_scan.json")
    out.write_text(json.dumps(rows, indent=1) + "\n")
    print(f"wrote {out}")


def cmd_prepare(a):
    binary = hourglass_binary(a.hourglass)
    for name in a.states:
        print(f"{name}: {hg_state(binary, name, a.threads)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--core", default="0", help="the core of every one-worker run, both codes (default 0)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("throughput")
    t.add_argument("case", choices=sorted(CASES))
    t.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    t.add_argument("--pairs", type=int)
    t.add_argument("--steps", type=int)
    t.add_argument("--quick", action="store_true", help="2 pairs, 1/10 of the steps: smoke test")
    t.add_argument("--peer-only", action="store_true", help="no hourglass run (peer numbers only)")
    t.add_argument("--hourglass")
    t.add_argument("--json")
    f = sub.add_parser("flowrate")
    f.add_argument("--radii", type=int, nargs="+", default=[8, 12])
    f.add_argument("--window", type=float, nargs=2, default=[0.2, 0.8])
    f.add_argument("--hg-window", type=float, nargs=2,
                   help="hourglass's window [s after opening] when it differs from the peer's (a longer run)")
    f.add_argument("--threads", type=int, default=2)
    f.add_argument("--seed", type=int, default=12345)
    f.add_argument("--peer-only", action="store_true")
    f.add_argument("--reuse", action="store_true", help="keep an existing hourglass discharge run")
    f.add_argument("--from-settled", action="store_true",
                   help="open the prepared hourglass settled20k column instead of settling a new gas")
    f.add_argument("--hourglass")
    s = sub.add_parser("scan")
    s.add_argument("--sizes", type=int, nargs="+", default=[5000, 10000, 20000, 60000, 100000, 200000])
    s.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    s.add_argument("--geometry", choices=["wide", "tall"], default="wide",
                   help="wide: radius grows as sqrt(N), height fixed; tall: the paper's width, height grows")
    s.add_argument("--particle-steps", type=float, default=2e8, help="work per run: N x steps")
    s.add_argument("--settle", type=float, default=0.6, help="settling time of the prepared states [s]")
    s.add_argument("--prepare-threads", type=int, default=2, help="threads of the settling runs")
    s.add_argument("--prepare-only", action="store_true", help="make the settled states, time nothing")
    s.add_argument("--hourglass")
    s.add_argument("--json")
    p = sub.add_parser("prepare", help="make the hourglass states (settled / flowing) once")
    p.add_argument("states", nargs="*", default=list(STATES))
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--hourglass")
    a = ap.parse_args()
    global ONE_WORKER_CORE
    ONE_WORKER_CORE = a.core
    {"throughput": cmd_throughput, "flowrate": cmd_flowrate, "scan": cmd_scan, "prepare": cmd_prepare}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
