#!/usr/bin/python3
"""Steady mass flow rate with an error bar, from the thermo output of the LIGGGHTS discharge deck
(in.discharge: 'step time atoms f_mflow[1] f_mflow[2] ...', f_mflow[1] = cumulative mass through
the counting disk) or from an hourglass discharge.csv (time,step,discharged_mass,...).

Time is measured from the opening of the outlet: for hourglass, time - t_open of run_info.json;
for LIGGGHTS logs it is (step - step_open) * dt,
with step_open the first thermo step of --open-log (the run that removed the plug), because the
'time' column of a restarted LIGGGHTS run does not tell reliably when the outlet opened.

Rate and error: the window [t0, t1] is cut into K blocks of length tau; each block gives a rate
(mass crossing in that block) / tau; the rate is their mean (= total mass / window length) and the
error bar is the standard error of the mean, std(ddof=1) / sqrt(K). The error is printed for a
range of block lengths: blocks shorter than the correlation time of the flow underestimate it, so
the quoted error bar is the largest over block lengths with K >= 8 (a plateau when the window is
long enough). The least-squares slope of M(t) is printed as a check.

usage:
  flowrate_blocks.py liggghts --open-log LOG_A --dt DT --window T0 T1 LOG [LOG ...] [--json OUT]
  flowrate_blocks.py hourglass --window T0 T1 DIR/discharge.csv [--json OUT]
  flowrate_blocks.py --selftest      (coverage of the error bar on synthetic Poisson arrivals)
"""
import argparse
import json
import math
from pathlib import Path

import numpy as np

GRAIN_MASS = 7520.0 * math.pi / 6.0 * (1.0 / 32.0) ** 3   # kg, the benchmark grain


def thermo_rows(path):
    """(step, mass) rows of LIGGGHTS thermo blocks whose header starts 'Step Time Atoms mflow[1]'
    (LIGGGHTS 3.8 prints the f_mflow[1] column as 'mflow[1]')."""
    rows, in_block = [], False
    with open(path, errors="replace") as f:
        for line in f:
            p = line.split()
            if p[:3] == ["Step", "Time", "Atoms"] and len(p) > 3 and p[3].endswith("mflow[1]"):
                in_block = True
                continue
            if line.startswith("Loop time"):
                in_block = False
            elif in_block and p and p[0].isdigit() and len(p) >= 4:
                # insertion INFO lines interleave with the rows; only numeric rows count
                try:
                    rows.append((int(p[0]), float(p[3])))
                except ValueError:
                    pass
    return rows


def first_step(path):
    rows = thermo_rows(path)
    if not rows:
        raise SystemExit(f"{path}: no massflow thermo rows")
    return rows[0][0]


def liggghts_series(logs, open_log, dt):
    step_open = first_step(open_log)
    by_step = {}
    for lg in logs:
        for step, mass in thermo_rows(lg):
            by_step[step] = mass   # restarts repeat the boundary step: same value
    steps = np.array(sorted(by_step))
    return (steps - step_open) * dt, np.array([by_step[s] for s in steps])


def hourglass_series(csv_path):
    """discharge.csv times are absolute; run_info.json beside it says when the outlet opened."""
    info_path = Path(csv_path).with_name("run_info.json")
    t_open = float(json.loads(info_path.read_text())["t_open"])
    if t_open < 0:
        raise SystemExit(f"{info_path}: the outlet never opened (t_open = {t_open})")
    data = np.genfromtxt(csv_path, delimiter=",", names=True)
    t = np.asarray(data["time"], float) - t_open
    keep = t >= -1e-12
    return t[keep], np.asarray(data["discharged_mass"], float)[keep]


def block_rates(t, m, t0, t1, tau):
    k = int(math.floor((t1 - t0) / tau + 1e-9))
    edges = t0 + tau * np.arange(k + 1)
    me = np.interp(edges, t, m)
    return np.diff(me) / tau


def analyse(t, m, t0, t1):
    if len(t) == 0:
        raise SystemExit("no flow samples in the input")
    if t1 > t[-1] + 1e-9:
        # a run still in progress: use what there is, and say so (the JSON keeps the real window)
        print(f"note: data end at {t[-1]:.4f} s, before the requested window end {t1:.4f} s: window cut there")
        t1 = float(t[-1])
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    if sel.sum() < 10:
        raise SystemExit(f"only {sel.sum()} samples in window [{t0}, {t1}] (data covers {t[0]:.4f}..{t[-1]:.4f} s)")
    ts, ms = t[sel], m[sel]
    slope, _ = np.polyfit(ts, ms, 1)
    sample_dt = float(np.median(np.diff(ts)))
    # The counted mass may advance in batches (hourglass counts grains when it re-inserts them,
    # every reinsert.check_interval): a block length that is not a multiple of that period
    # aliases whole batches into neighbouring blocks and inflates the scatter, so such lengths
    # are skipped.
    changes = ts[1:][np.diff(ms) != 0]
    period = float(np.median(np.diff(changes))) if len(changes) > 2 else sample_dt
    period = max(period, sample_dt)
    scan = []
    for tau in (0.01, 0.02, 0.025, 0.04, 0.05, 0.075, 0.1, 0.15, 0.2):
        ratio = tau / period
        if tau < period * 0.999 or abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio):
            continue
        r = block_rates(t, m, t0, t1, tau)
        if len(r) < 4:
            continue
        scan.append({"tau_s": tau, "blocks": len(r), "rate_kg_s": float(r.mean()),
                     "stderr_kg_s": float(r.std(ddof=1) / math.sqrt(len(r)))})
    trusted = [s for s in scan if s["blocks"] >= 8]
    if not trusted:
        raise SystemExit("window too short for 8 blocks")
    err = max(s["stderr_kg_s"] for s in trusted)
    rate = (np.interp(t1, t, m) - np.interp(t0, t, m)) / (t1 - t0)
    return {"window_s": [t0, t1], "samples": int(sel.sum()), "sample_interval_s": sample_dt,
            "count_update_period_s": period,
            "rate_kg_s": float(rate), "stderr_kg_s": float(err), "rel_err": float(err / rate),
            "rate_grains_s": float(rate / GRAIN_MASS), "lsq_slope_kg_s": float(slope),
            "mass_in_window_kg": float(np.interp(t1, t, m) - np.interp(t0, t, m)),
            "block_scan": scan}


def selftest(trials=200, seed=1):
    """Coverage of the quoted error on synthetic Poisson arrivals at 1000 grains/s (the R = 8 r_p
    rate), sampled every 5 ms, counted continuously and in 10 ms batches as hourglass does."""
    rng = np.random.default_rng(seed)
    true = 1000.0 * GRAIN_MASS
    for batch in (None, 0.01):
        errs, devs = [], []
        for _ in range(trials):
            arr = np.sort(rng.uniform(0.0, 1.0, rng.poisson(1000)))
            if batch:
                arr = np.ceil(arr / batch) * batch + 1e-9
            t = np.arange(0.0, 1.0001, 0.005)
            r = analyse(t, np.searchsorted(arr, t, side="right") * GRAIN_MASS, 0.2, 0.8)
            errs.append(r["stderr_kg_s"])
            devs.append(r["rate_kg_s"] - true)
        cover = float(np.mean(np.abs(devs) < np.array(errs)))
        print(f"batches {batch or 'none'}: quoted error {np.mean(errs):.2f} kg/s, actual scatter "
              f"{np.std(devs):.2f} kg/s, 1-sigma coverage {cover:.2f} (Gaussian 0.68)")


def main():
    import sys
    if sys.argv[1:] == ["--selftest"]:
        selftest()
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=["liggghts", "hourglass"])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--open-log")
    ap.add_argument("--dt", type=float)
    ap.add_argument("--window", type=float, nargs=2, required=True, metavar=("T0", "T1"),
                    help="seconds after the outlet opened")
    ap.add_argument("--label", default="")
    ap.add_argument("--json")
    a = ap.parse_args()
    if a.kind == "liggghts":
        if not a.open_log or not a.dt:
            ap.error("liggghts needs --open-log and --dt")
        t, m = liggghts_series(a.files, a.open_log, a.dt)
    else:
        t, m = hourglass_series(a.files[0])
    res = analyse(t, m, *a.window)
    res.update({"source": a.kind, "files": a.files, "label": a.label})
    print(f"{a.label or a.kind}: window {res['window_s'][0]:.3f}-{res['window_s'][1]:.3f} s after opening, "
          f"{res['samples']} samples every {res['sample_interval_s']:.4f} s (count updates every "
          f"{res['count_update_period_s']:.4f} s), {res['mass_in_window_kg']:.1f} kg")
    for s in res["block_scan"]:
        print(f"   tau {s['tau_s']:.3f} s  K={s['blocks']:3d}  rate {s['rate_kg_s']:8.2f}  +- {s['stderr_kg_s']:6.2f} kg/s")
    print(f"  W = {res['rate_kg_s']:.2f} +- {res['stderr_kg_s']:.2f} kg/s ({100 * res['rel_err']:.1f} %), "
          f"{res['rate_grains_s']:.0f} grains/s; least-squares slope {res['lsq_slope_kg_s']:.2f} kg/s")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
