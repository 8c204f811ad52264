#!/usr/bin/python3
"""A/B timing of two builds of the DEM engine on a machine whose speed drifts by up to 25 % from
one minute to the next and whose two cores are not always equally fast.

    bench/ab_steps.py OLD_BENCH_DEM_STEPS NEW_BENCH_DEM_STEPS CONFIG [--threads 1] [--rounds 12]
                      [--steps 300]

Both builds' bench_dem_steps load the same state (CONFIG, as for `hourglass run`) and stay
resident; they then advance it in turns, `--steps` steps at a time, on the same cores (taskset), the
order swapped every round, so that both see the same machine within about a second. Prints every
round's particle-steps/s and new/old ratio, and the median ratio with its quartiles."""
import argparse
import statistics

from dem_steps_process import start, step, stop


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("config")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--steps", type=int, default=300)
    a = ap.parse_args()
    cores = "0" if a.threads == 1 else f"0-{a.threads - 1}"
    (old, _), (new, _) = start(a.old, a.config, a.threads, cores), start(a.new, a.config, a.threads, cores)
    step(old, a.steps)  # warm-up of both
    step(new, a.steps)
    ratios = []
    for r in range(a.rounds):
        if r % 2:
            n_rate, o_rate = step(new, a.steps), step(old, a.steps)
        else:
            o_rate, n_rate = step(old, a.steps), step(new, a.steps)
        ratios.append(n_rate / o_rate)
        print(f"round {r + 1:2d}: old {o_rate:.3e}  new {n_rate:.3e} particle-steps/s  new/old {ratios[-1]:.3f}",
              flush=True)
    stop((old, new))
    q = statistics.quantiles(ratios, n=4) if len(ratios) >= 4 else [min(ratios), statistics.median(ratios), max(ratios)]
    print(f"new/old: median {statistics.median(ratios):.3f}, quartiles {q[0]:.3f}..{q[2]:.3f}, "
          f"range {min(ratios):.3f}..{max(ratios):.3f} over {len(ratios)} rounds")


if __name__ == "__main__":
    main()
