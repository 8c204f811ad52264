#!/usr/bin/python3
"""How much one core slows down while the other works: two resident one-thread bench_dem_steps on
the same state, one pinned to core 0 and one to core 1, stepped alone in turns and then both at
once.

    bench/together_steps.py BENCH_DEM_STEPS CONFIG [--steps 1000] [--rounds 10]

Prints, per core, the median [range] over rounds of its rate while the other core runs the same
work over its rate alone. Below 1.00 is what the machine itself takes from a two-thread run
(shared cache, memory, the host), whatever the engine does."""
import argparse
import statistics

from dem_steps_process import start, step, step_together, stop


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binary")
    ap.add_argument("config")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=10)
    a = ap.parse_args()
    procs = [start(a.binary, a.config, 1, core)[0] for core in ("0", "1")]
    for p in procs:
        step(p, a.steps)  # warm-up
    ratios = [[], []]
    for _ in range(a.rounds):
        alone = [step(p, a.steps) for p in procs]
        together = step_together(procs, a.steps)
        for k in range(2):
            ratios[k].append(together[k] / alone[k])
    stop(procs)
    for k in range(2):
        r = ratios[k]
        print(f"core {k}: together/alone {statistics.median(r):.3f} [{min(r):.3f}..{max(r):.3f}]")


if __name__ == "__main__":
    main()
