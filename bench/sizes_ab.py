#!/usr/bin/python3
"""Throughput of a polydisperse (+-20 %, uniform in [0.8, 1.2] r_p) silo of the flow20k size
against the monodisperse one, in turns (issue 19).

  sizes_ab.py [--pairs 5] [--steps 10000] [--threads 1 2] [--hourglass PATH]

Both columns are bench/hg_cases/silo.toml (the flow20k silo: 20000 grains, R = 8 r_p, re-insertion)
made the same way, with the N scan's soft law (kn = 1e6 N/m, nu_n = 100 1/s: compare.py SOFT) so
that a state takes about a minute instead of the stiff law's ten: gas at volume fraction 0.3,
settled >= 0.55 s at dt = 5e-5 s (within the bound of the smallest poly pair, 5.5e-5 s), opened at
R = 8 r_p for 0.4 s; then each timed run steps the flowing state `--steps` steps at dt = 1e-6 s
(the displacement per step, hence the list rebuilds, is flow20k's). Pairs alternate the order (mono
first in even pairs). Ratio = poly / mono p-steps per CPU-second within a pair (and of the wall
rates, which a loaded machine moves more). States under $SCRATCH/hg/,
results in peer_results/sizes_ab.json.
"""
import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import compare as C

POLY = 'distribution = "uniform"\nradius_min = 0.0125\nradius_max = 0.01875'
PREP = dict(C.SOFT, DT="5.0e-5")
KINDS = {"mono": {}, "poly": {"PARTICLE_SIZE": POLY}}
for kind, size in KINDS.items():
    C.STATES[f"soft_settled20k_{kind}"] = (dict(PREP, **size), None)
    C.STATES[f"soft_flow20k_{kind}"] = (dict(PREP, **size, **C.OPEN_AT_ONCE, T_DISCHARGE=0.4),
                                        f"soft_settled20k_{kind}")


def timed(binary, kind, threads, steps, tag):
    values = dict(C.BASE, **C.SOFT, **KINDS[kind], **C.OPEN_AT_ONCE, DT="1.0e-6", T_DISCHARGE=f"{steps * 1e-6:.9g}",
                  LOG_INTERVAL=5e-4, STATE=C.hg_state(binary, f"soft_flow20k_{kind}"))
    d = C.SCRATCH / "sizes" / tag
    out, wall, rss, twall = C.hg_run(binary, d, values, threads)
    # The end line gives the wall rate and the rate per CPU-second of each thread ("if every thread
    # had its own core"); the latter, compare.py's measure, is what a loaded machine leaves intact.
    rates = C.HG_RATE.findall(out)
    if len(rates) < 2:
        raise RuntimeError(f"{d}: no particle-steps/s in the output")
    info = json.loads((d / "out" / "run_info.json").read_text())
    return {"kind": kind, "threads": threads, "pss": float(rates[-1]), "pss_wall": float(rates[-2]),
            "atoms": int(info["n_particles"]),
            "wall_s": twall or wall, "cpu_share": C.cpu_share(d / "hg", threads), "load": os.getloadavg()}


def others():
    """What else ran: the busiest processes other than ours, for the record."""
    ps = subprocess.run(["ps", "-eo", "pcpu,comm", "--sort=-pcpu"], capture_output=True, text=True).stdout
    return [line.strip() for line in ps.splitlines()[1:6]]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--hourglass")
    ap.add_argument("--json", default=str(C.HERE / "peer_results" / "sizes_ab.json"))
    a = ap.parse_args()
    C.ONE_WORKER_CORE = "0"
    binary = C.hourglass_binary(a.hourglass)
    t0 = time.monotonic()
    for kind in KINDS:
        C.hg_state(binary, f"soft_flow20k_{kind}")
    print(f"states ready ({time.monotonic() - t0:.0f} s); busiest processes: {others()}", flush=True)
    rows, summary = [], []
    for threads in a.threads:
        ratios = []
        for k in range(a.pairs):
            order = ["mono", "poly"] if k % 2 == 0 else ["poly", "mono"]
            pair = {kind: timed(binary, kind, threads, a.steps, f"w{threads}_p{k}_{kind}") for kind in order}
            pair["ratio"] = pair["poly"]["pss"] / pair["mono"]["pss"]
            pair["ratio_wall"] = pair["poly"]["pss_wall"] / pair["mono"]["pss_wall"]
            pair["others"] = others()
            ratios.append(pair["ratio"])
            rows.append(pair)
            print(f"threads {threads} pair {k} ({'/'.join(order)}): mono {pair['mono']['pss']:.3e} "
                  f"(cpu {pair['mono']['cpu_share']:.2f}), poly {pair['poly']['pss']:.3e} "
                  f"(cpu {pair['poly']['cpu_share']:.2f}) p-s/s, ratio {pair['ratio']:.3f}; load "
                  f"{pair['poly']['load'][0]:.2f}", flush=True)
        sel = [r for r in rows if r["mono"]["threads"] == threads]
        s = {"threads": threads, "pairs": len(sel), "ratio_median": statistics.median(ratios),
             "ratio_min": min(ratios), "ratio_max": max(ratios),
             "ratio_wall_median": statistics.median(r["ratio_wall"] for r in sel),
             "mono_pss_median": statistics.median(r["mono"]["pss"] for r in sel),
             "poly_pss_median": statistics.median(r["poly"]["pss"] for r in sel)}
        summary.append(s)
        print(f"  {threads} thread(s): mono {s['mono_pss_median']:.3e}, poly {s['poly_pss_median']:.3e} p-s/s "
              f"(medians); ratio {s['ratio_median']:.3f} [{s['ratio_min']:.3f}..{s['ratio_max']:.3f}], of the wall rates "
              f"{s['ratio_wall_median']:.3f}", flush=True)
    Path(a.json).write_text(json.dumps({"steps": a.steps, "summary": summary, "pairs": rows}, indent=1) + "\n")
    print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
