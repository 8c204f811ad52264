#!/usr/bin/python3
"""Two-thread speed-up of several builds of the DEM engine, in turns on the same state:

    bench/speedup_ab.py CONFIG ROUNDS STEPS BENCH_DEM_STEPS...

For each build, three resident bench_dem_steps (1 thread on core 0, 1 thread on core 1, 2 threads
on both) advance the state CONFIG names (as for `hourglass run`) STEPS steps at a time; all of
them take turns, the order rotated and reversed from round to round, so that every build sees the
same machine within seconds. Prints per build the medians over ROUNDS rounds of
  1T mean       the mean of the two one-thread rates (particle-steps/s),
  2T            the two-thread rate,
  speedup/mean  2T over the mean core (2.00 is perfect scaling, whatever the cores' speeds),
  core1/core0   how much faster one core ran than the other,
and each build's 1T and 2T rates over the first build's, round by round."""
import statistics
import sys

from dem_steps_process import start, step, stop


def main():
    if len(sys.argv) < 5:
        raise SystemExit(__doc__)
    config, rounds, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    builds = sys.argv[4:]
    runs = [[start(b, config, t, cores)[0] for t, cores in ((1, "0"), (1, "1"), (2, "0-1"))] for b in builds]
    slots = [(b, k) for b in range(len(builds)) for k in range(3)]
    for b, k in slots:
        step(runs[b][k], steps)  # warm-up
    rate = {x: [] for x in slots}
    for r in range(rounds):
        order = slots[r % len(slots):] + slots[:r % len(slots)]
        if r % 2:
            order.reverse()
        for b, k in order:
            rate[(b, k)].append(step(runs[b][k], steps))
    for rr in runs:
        stop(rr)
    med = statistics.median
    for b, name in enumerate(builds):
        mean1 = [(rate[(b, 0)][r] + rate[(b, 1)][r]) / 2 for r in range(rounds)]
        speedup = [rate[(b, 2)][r] / mean1[r] for r in range(rounds)]
        cores = [rate[(b, 1)][r] / rate[(b, 0)][r] for r in range(rounds)]
        first1 = [m / ((rate[(0, 0)][r] + rate[(0, 1)][r]) / 2) for r, m in enumerate(mean1)]
        first2 = [rate[(b, 2)][r] / rate[(0, 2)][r] for r in range(rounds)]
        print(f"{name}: 1T mean {med(mean1):.3e} 2T {med(rate[(b, 2)]):.3e} speedup/mean {med(speedup):.3f} "
              f"[{min(speedup):.3f}..{max(speedup):.3f}] core1/core0 {med(cores):.3f}; "
              f"vs first: 1T {med(first1):.3f} 2T {med(first2):.3f}", flush=True)


if __name__ == "__main__":
    main()
