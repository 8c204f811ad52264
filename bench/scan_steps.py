#!/usr/bin/python3
"""Throughput against N, measured in turns so that every N sees the same machine (its speed drifts
by up to 25 % from one minute to the next here, which a scan of one run per N cannot tell apart
from a trend in N).

    bench/scan_steps.py BENCH_DEM_STEPS CONFIG... [--threads 1] [--rounds 8] [--particle-steps 1.5e7]

Starts one resident bench_dem_steps per CONFIG (each names a prepared state, as the configs that
`compare.py scan` writes under its scratch folder do), all on the same cores, then advances them in
turns, about `--particle-steps` particle-steps each per turn, the order rotated every round. Prints
every round and, per N, the median particle-steps/s with its range and its ratio to the median of
the smallest N."""
import argparse
import statistics

from dem_steps_process import start, step, stop


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binary")
    ap.add_argument("configs", nargs="+")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--particle-steps", type=float, default=1.5e7)
    a = ap.parse_args()
    cores = "0" if a.threads == 1 else f"0-{a.threads - 1}"
    runs = [start(a.binary, c, a.threads, cores) for c in a.configs]
    steps = [max(20, int(a.particle_steps / n)) for _, n in runs]
    for (p, _), s in zip(runs, steps):
        step(p, s)  # warm-up
    rates = [[] for _ in runs]
    for r in range(a.rounds):
        order = list(range(len(runs)))
        order = order[r % len(order):] + order[:r % len(order)]
        for k in order:
            rates[k].append(step(runs[k][0], steps[k]))
        print(f"round {r + 1:2d}: " + "  ".join(f"N={runs[k][1]} {rates[k][-1]:.3e}" for k in range(len(runs))),
              flush=True)
    stop(p for p, _ in runs)
    base = statistics.median(rates[0])
    for k, (_, n) in enumerate(runs):
        m = statistics.median(rates[k])
        print(f"N={n:7d} threads={a.threads} steps/turn={steps[k]:5d}: median {m:.3e} p-s/s "
              f"[{min(rates[k]):.3e}..{max(rates[k]):.3e}], {m / base:.3f} of N={runs[0][1]}")


if __name__ == "__main__":
    main()
