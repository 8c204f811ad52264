#!/usr/bin/python3
"""Two-thread speed-up on a machine whose two cores do not run equally fast: one thread on core 0,
one thread on core 1 and two threads on both, timed in turns on the same state.

    bench/speedup_steps.py BENCH_DEM_STEPS CONFIG [--rounds 8] [--steps 400]

Three resident bench_dem_steps advance the same prepared state (CONFIG names it, as for
`hourglass run`) `--steps` steps at a time, in turns, the order rotated every round. Prints every
round and the medians of
  core1/core0   how much faster one core runs than the other (1.00 on a symmetric machine),
  2T/core0, 2T/core1   the speed-up over one thread on each core,
  2T/(core0+core1)/2   the speed-up over the mean single core: 2.00 is perfect scaling, and the
                       ceiling for an even split of the grains is 2 min(r0, r1) / mean(r0, r1)."""
import argparse
import statistics

from dem_steps_process import start, step, stop


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binary")
    ap.add_argument("config")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--steps", type=int, default=400)
    a = ap.parse_args()
    runs = [start(a.binary, a.config, t, cores)[0] for t, cores in ((1, "0"), (1, "1"), (2, "0-1"))]
    for p in runs:
        step(p, a.steps)  # warm-up
    rows = []
    for r in range(a.rounds):
        order = [(r + k) % 3 for k in range(3)]
        rate = [0.0, 0.0, 0.0]
        for k in order:
            rate[k] = step(runs[k], a.steps)
        r0, r1, r2 = rate
        rows.append((r1 / r0, r2 / r0, r2 / r1, 2 * r2 / (r0 + r1), 2 * min(r0, r1) / (r0 + r1)))
        print(f"round {r + 1:2d}: core0 {r0:.3e}  core1 {r1:.3e}  2 threads {r2:.3e} p-s/s  "
              f"core1/core0 {rows[-1][0]:.3f}  2T/mean {rows[-1][3]:.3f}", flush=True)
    stop(runs)
    med = [statistics.median(c) for c in zip(*rows)]
    print(f"medians over {a.rounds} rounds: core1/core0 {med[0]:.3f}, 2T/core0 {med[1]:.3f}, 2T/core1 {med[2]:.3f}, "
          f"2T/mean core {med[3]:.3f} (even-split ceiling {2 * med[4]:.3f})")


if __name__ == "__main__":
    main()
