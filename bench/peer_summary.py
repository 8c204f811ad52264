#!/usr/bin/python3
"""Throughput and memory of LIGGGHTS / LAMMPS runs made by peer_lib.sh:run_peer.

For each TAG: the last 'Loop time of T on P procs for S steps with N atoms' of log.TAG gives
particle-steps/s = N * S / T (N = atoms at the end of the timed run, as in the peer README);
the time breakdown (percent of loop time) comes from the same run's section table; peak memory is
the sum over ranks of max RSS in TAG.time.<rank> (/usr/bin/time -v), divided by N; 'cpu' is the
share of its cores the run got, (user + sys) / (wall x ranks), and 'load' the 1-min load average at
the end of the run: on the shared 2-core machine a number with cpu < 0.9 was squeezed.

usage: peer_summary.py [--json OUT] TAG [TAG ...]     (run in the scratch dir)
"""
import glob
import json
import re
import sys

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
# LIGGGHTS 3.8: "Pair  time (%) = 48.4 (68.9)"; LAMMPS 2021: "Pair    | 1.2 | 1.3 | 1.4 | 0.5 | 68.9"
OLD_SECTION = re.compile(r"^(\w+)\s+time \(%\) = [0-9.eE+-]+ \(([0-9.eE+-]+)\)")
NEW_SECTION = re.compile(r"^(\w+)\s+\|.*\|\s*([0-9.eE+-]+)\s*$")
RSS = re.compile(r"Maximum resident set size \(kbytes\): (\d+)")
USER = re.compile(r"User time \(seconds\): ([0-9.]+)")
SYS = re.compile(r"System time \(seconds\): ([0-9.]+)")
WALL = re.compile(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([0-9.]+)")


def summarise(tag):
    with open("log." + tag, errors="replace") as f:
        lines = f.read().splitlines()
    last = None
    for k, line in enumerate(lines):
        if LOOP.search(line):
            last = k
    if last is None:
        raise RuntimeError(f"log.{tag}: no 'Loop time' line (run unfinished?)")
    t, procs, steps, atoms = LOOP.search(lines[last]).groups()
    t, procs, steps, atoms = float(t), int(procs), int(steps), int(atoms)
    breakdown = {}
    for line in lines[last + 1:last + 30]:
        m = OLD_SECTION.match(line) or NEW_SECTION.match(line)
        if m and m.group(1) not in ("Section",):
            breakdown[m.group(1)] = float(m.group(2))
    rss_kb, cpu_s, wall_s = [], 0.0, 0.0
    for fn in sorted(glob.glob(tag + ".time.*")):
        with open(fn) as f:
            txt = f.read()
        m = RSS.search(txt)
        if m:
            rss_kb.append(int(m.group(1)))
        cpu_s += sum(float(r.search(txt).group(1)) for r in (USER, SYS) if r.search(txt))
        m = WALL.search(txt)
        if m:
            wall_s = max(wall_s, int(m.group(1) or 0) * 3600 + int(m.group(2)) * 60 + float(m.group(3)))
    load = load_end = None
    try:
        with open(tag + ".load") as f:
            rows = [l.split() for l in f.read().splitlines() if l.strip()]
        load = float(rows[0][0])
        load_end = float(rows[-1][0]) if len(rows) > 1 else None
    except (OSError, IndexError):
        pass
    out = {"tag": tag, "ranks": procs, "atoms": atoms, "steps": steps, "loop_s": t,
           "particle_steps_per_s": atoms * steps / t, "breakdown_percent": breakdown,
           "load1_at_start": load, "load1_at_end": load_end}
    if cpu_s > 0 and wall_s > 0:
        # share of the cores this run actually got: a run squeezed by other jobs shows < 1, and its
        # p-steps/s is then not comparable with the peer README's quiet-machine numbers.
        out["cpu_share"] = cpu_s / (wall_s * procs)
        out["process_wall_s"] = wall_s
        # throughput per CPU-second actually received: removes time-slicing, not cache/SMT contention
        out["particle_steps_per_cpu_s"] = out["particle_steps_per_s"] / out["cpu_share"]
    if rss_kb:
        out["max_rss_sum_bytes"] = 1024 * sum(rss_kb)
        out["bytes_per_grain"] = 1024 * sum(rss_kb) / atoms
    return out


def main(argv):
    json_out = None
    if len(argv) > 2 and argv[1] == "--json":
        json_out = argv[2]
        argv = argv[:1] + argv[3:]
    rows = [summarise(tag) for tag in argv[1:]]
    print(f"{'tag':32s} {'ranks':>5s} {'atoms':>7s} {'steps':>6s} {'loop s':>8s} {'p-steps/s':>10s} "
          f"{'B/grain':>8s} {'load':>5s} {'cpu':>5s} {'p-s/cpu-s':>10s}  breakdown %")
    for r in rows:
        bd = "/".join(f"{v:.1f}" for v in r["breakdown_percent"].values())
        print(f"{r['tag']:32s} {r['ranks']:5d} {r['atoms']:7d} {r['steps']:6d} {r['loop_s']:8.2f} "
              f"{r['particle_steps_per_s']:10.3e} {r.get('bytes_per_grain', float('nan')):8.0f} "
              f"{r['load1_at_end'] if r['load1_at_end'] is not None else float('nan'):5.2f} "
              f"{r.get('cpu_share', float('nan')):5.2f} {r.get('particle_steps_per_cpu_s', float('nan')):10.3e}  "
              f"{'/'.join(r['breakdown_percent'].keys())} {bd}")
    if json_out:
        with open(json_out, "w") as f:
            json.dump(rows, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main(sys.argv)
