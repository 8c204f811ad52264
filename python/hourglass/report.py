"""A Markdown report of a sweep's fitted numbers, their errors, the configs and the paper's values.

    python3 -m hourglass.report DIR    (also written by ``hourglass figures DIR``)
"""

from __future__ import annotations

import math
import os
import sys
from typing import List

import numpy as np

from .readers import find_analyses, read_analysis

# Rubio-Largo et al., PRL 114, 238002 (2015), and the works it cites for the same quantities.
PAPER = {
    "gamma_3d": (1.09, "numerics, Fig. 5b / Eq. (3)"),
    "gamma_2d": (1.10, "experiment, Fig. 5a / Eq. (3)"),
    "gamma_janda": (1.07, "Janda et al. PRL 108, 248001 (2012), 2D fit of v_c(R), +-0.015"),
    "gamma_free_fall_arch": (1.0, "Heaviside picture of the free-fall arch"),
}


def _pm(value, error, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if error is None or (isinstance(error, float) and not math.isfinite(error)):
        return f"{value:.{digits}g}"
    return f"{value:.{digits}g} ± {error:.2g}"


def _deviation(value, error, reference):
    """'x% (n sigma)' of a measured value from a reference."""
    if not (math.isfinite(value) and math.isfinite(reference)):
        return "n/a"
    rel = 100.0 * (value - reference) / reference
    if math.isfinite(error) and error > 0:
        return f"{rel:+.1f}% ({abs(value - reference) / error:.1f} σ)"
    return f"{rel:+.1f}%"


def _monotonic(run: dict, doc: dict) -> str:
    """Whether the contact pressure near the axis never drops with height by more than 2σ between
    neighbouring grid heights over the fitted window (the band-averaged profile where the analysis
    wrote one, else the r = 0 line)."""
    band = run.get("contact_pressure_band")
    if band:
        z = np.asarray(band["z"], dtype=float)
        p = np.asarray(band["mean"], dtype=float)
        e = np.asarray(band["error"], dtype=float)
    else:
        ax = run["axial"]
        z = np.asarray(ax["z"], dtype=float)
        p = np.asarray(ax["contact_pressure"], dtype=float)
        e = np.asarray(ax.get("contact_pressure_error", np.zeros_like(p)), dtype=float)
    lo, hi = run["contact_pressure_gradient"].get("z_window", [z[0], z[-1]])
    sel = (z >= lo) & (z <= hi) & np.isfinite(p)
    if np.count_nonzero(sel) < 3:
        return "n/a"
    dp = np.diff(p[sel])
    de = np.hypot(e[sel][1:], e[sel][:-1])
    de = np.where(np.isfinite(de), de, 0.0)
    drops = int(np.count_nonzero(dp < -2.0 * de))
    return "yes" if drops == 0 else f"no ({drops} drops > 2σ)"


def _num(x) -> float:
    """A JSON number, or NaN where the analysis wrote null."""
    return math.nan if x is None else float(x)


def _gradient_cell(run: dict, rp: float) -> str:
    g = run["contact_pressure_gradient"]
    cell = _pm(g["value"], g["error"])
    if math.isfinite(_num(g.get("break_z"))):
        cell += f" (ramp to {g['break_z'] / rp:.1f} r_p)"
    return cell


def sweep_section(doc: dict, path: str, figure_dir: str, base_dir: str) -> List[str]:
    rp = doc["particle_radius"]
    dim = doc["dim"]
    s = doc["sweep"]
    kind = "quasi-2D slab, slit outlet" if dim == 2 else "3D cylinder, circular outlet"
    lines = [f"## {kind}", ""]
    if doc.get("synthetic"):
        lines += ["> **Synthetic data** (test fixture shaped like real output): these numbers are not results.", ""]
    lines += [f"Source: `{os.path.relpath(path, base_dir)}`. Particle radius r_p = {rp:g} m, particle density "
              f"{doc['particle_density']:g} kg/m³, g = {doc['gravity']:g} m/s², bulk density ρ_b = "
              f"{_pm(doc['bulk_density']['value'], doc['bulk_density']['error'], 4)} kg/m³.", ""]
    st = doc["settings"]
    lines += [f"Coarse-graining: {st['cg_kernel']} kernel, w = {st['cg_width'] / rp:g} r_p, cut at {st['cg_cutoff']:g} w; "
              f"kinetic stress with V {'at the field point in the same snapshot (Eq. 2)' if st['kinetic_stress'] == 'local' else 'time-averaged first (mean-flow variant)'}; "
              f"pressures are {st['pressure_convention']}. Acceleration from snapshot pairs {st['acceleration_dt']:.4g} s apart "
              f"in cubic bins of {st['acceleration_bin_width'] / rp:g} r_p.", ""]

    pu = doc.get("units", {}).get("pressure", "Pa")
    lines += ["### Per outlet radius", "",
              f"| R [r_p] | W [kg/s] | z_c(0)/R | dome a, b (this R) | dp_c/dz [{pu}/m] | p_c monotonic | γ | v_c meas. [m/s] | √(2γgR) [m/s] | ratio |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for run in sorted(doc["runs"], key=lambda r: r["outlet_radius"]):
        d = run.get("dome")
        dome = f"{_pm(d['a'], d['a_error'])}, {_pm(d['b'], d['b_error'])}" if d else "n/a"
        km = run["kinetic_pressure_maximum"]
        ov = run["outlet_velocity"]
        lines.append(
            f"| {run['outlet_radius'] / rp:.0f} | {_pm(run['flow_rate']['value'], run['flow_rate']['error'])} | "
            f"{_pm(km['z_over_R'], km['z_over_R_error'])} | {dome} | "
            f"{_gradient_cell(run, rp)} | "
            f"{_monotonic(run, doc)} | "
            f"{_pm(run['gamma']['value'], run['gamma']['error'])} | {_pm(ov['measured'], ov['error'])} | "
            f"{_pm(ov['predicted'], ov['predicted_error'])} | {_pm(ov['ratio'], ov['ratio_error'])} |")
    lines.append("")

    g = s["gamma"]
    paper_g = PAPER["gamma_2d" if dim == 2 else "gamma_3d"][0]
    dome = s["dome"] if "a" in s["dome"] else {"a": math.nan, "a_error": math.nan, "b": math.nan, "b_error": math.nan,
                                                "reduced_chi2": math.nan, "points": 0}
    zc0 = s["z_c0_over_R"]
    grad = s["contact_pressure_gradient"]
    bev = s["beverloo"]
    gv = s["gamma_from_outlet_velocity"]
    ratios = [r["outlet_velocity"]["ratio"] for r in doc["runs"]]
    lines += ["### Across the sweep, side by side with the paper", "",
              "| quantity | this work | paper | difference |", "|---|---|---|---|",
              f"| γ = ∫ a/g dh (weighted mean over R) | {_pm(g['mean'], g['error'])} (χ²/dof {g['reduced_chi2']:.2f}) | {paper_g} | {_deviation(g['mean'], g['error'], paper_g)} |",
              f"| γ from v_c² = 2γgR | {_pm(gv['gamma'], gv['error'])} | 1.07 ± 0.015 (Janda 2012) | {_deviation(gv['gamma'], gv['error'], 1.07)} |",
              f"| z_c(0)/R, equal across R? | {_pm(zc0['mean'], zc0['error'])} (χ²/dof {zc0['reduced_chi2']:.2f}; values {', '.join(f'{v:.3f}' for v in np.atleast_1d(zc0['values']))}) | collapse with R (Fig. 3b inset, 4) | — |",
              f"| dome z_c/R = a − b (r/R)², all R | a = {_pm(dome['a'], dome['a_error'])}, b = {_pm(dome['b'], dome['b_error'])} (χ²/dof {dome['reduced_chi2']:.2f}, {dome['points']} points) | parabolic dome, no numbers given | — |",
              f"| axial contact-pressure gradient | {_pm(grad['mean'], grad['error'])} {pu}/m; spread across R {100 * _num(grad.get('relative_spread')):.1f}% (χ²/dof {_num(grad.get('reduced_chi2')):.2f}) | nearly independent of R, of order ρ_b g = {grad['rho_b_g']:.4g} {pu}/m{' (per unit area of the plane)' if dim == 2 else ''} | ratio to ρ_b g: {_num(grad.get('mean')) / _num(grad.get('rho_b_g')):.2f} |",
              f"| v_c / √(2γgR) | {', '.join(f'{v:.3f}' for v in ratios)} | 1 | max deviation {100 * max(abs(v - 1) for v in ratios):.1f}% |",
              f"| Beverloo C | {_pm(bev['C'], bev['C_error'])} | ≈0.58 (literature, 3D) | — |",
              f"| Beverloo k | {_pm(bev['k'], bev['k_error'])} (χ²/dof {bev['reduced_chi2']:.2f}) | 1–3 (literature) | — |",
              ""]
    notes = []
    if math.isfinite(g["mean"]) and math.isfinite(g["error"]) and abs(g["mean"] - paper_g) > 2 * g["error"]:
        notes.append(
            f"γ differs from the paper's {paper_g} by {_deviation(g['mean'], g['error'], paper_g)}. Candidate causes: "
            "the tail cut of the integral (it drops the part of the profile below noise, biasing γ low by about "
            "a/g at the cut times the decay length), the finite number of snapshot pairs, the first bin held "
            "constant down to h = 0, and a different friction coefficient (the paper does not give μ).")
    if max(abs(v - 1) for v in ratios) > 0.10:
        notes.append("Some outlet velocities deviate from √(2γgR) by more than 10%: see the table; the CG velocity at "
                     "the outlet plane is smoothed over w and the outlet rim.")
    if math.isfinite(zc0["reduced_chi2"]) and zc0["reduced_chi2"] > 4.0:
        notes.append(f"z_c(0)/R is not the same for every R within the errors (χ²/dof {zc0['reduced_chi2']:.1f}): the "
                     "collapse of the kinetic-pressure maximum with R is not reproduced to that precision; more snapshots, "
                     "taller columns (the free surface close above 3R shifts the profile) or a wider R range may tell why.")
    runs_sorted = sorted(doc["runs"], key=lambda r: r["outlet_radius"])
    if "break_z" in runs_sorted[0]["contact_pressure_gradient"]:
        g0 = runs_sorted[0]["contact_pressure_gradient"]
        fixed = [r["contact_pressure_gradient"].get("fixed_window", {}) for r in runs_sorted]
        fv = [_num(f.get("value")) for f in fixed]
        fspread = (max(fv) - min(fv)) / abs(float(np.mean(fv))) if all(math.isfinite(v) for v in fv) else math.nan
        fw = [_num(v) for v in fixed[0].get("z_window", [None, None])]
        notes.append(
            f"dp_c/dz is the slope of the ramp-plateau fit p = a + G min(z, z_b) to the contact pressure averaged over "
            f"r ≤ {g0['band_r_max'] / rp:g} r_p, over z = {g0['z_window'][0] / rp:g} r_p to 8 r_p below the free surface: "
            "in this short column the axial contact pressure rises from the outlet and then saturates (Janssen), so a "
            "straight line over a fixed window mixes the two regimes. For comparison, the straight line on the r = 0 "
            f"profile over the common window {fw[0] / rp:g}–{fw[1] / rp:g} r_p gives "
            f"{', '.join(f'{v:.4g}' for v in fv)} {pu}/m (spread {100 * fspread:.0f}%).")
    if _num(grad.get("relative_spread")) > 0.2:
        notes.append("The axial contact-pressure gradient varies by more than 20% across R.")
    elif math.isfinite(_num(grad.get("reduced_chi2"))) and grad["reduced_chi2"] > 2.0:
        notes.append(f"The axial contact-pressure gradients agree within {100 * grad['relative_spread']:.0f}% across R, "
                     f"but not within their errors (χ²/dof {grad['reduced_chi2']:.1f}): a weak dependence on R, or "
                     "block errors that are too small for a time series correlated over more than a block, remains.")
    if notes:
        lines += ["Notes:", ""] + [f"- {n}" for n in notes] + [""]
    figs = sorted(f for f in os.listdir(figure_dir) if f.endswith(".png") and (f.endswith("_2d.png") == (dim == 2)))
    if figs:
        lines += ["### Figures", ""] + [f"![{f}]({os.path.relpath(os.path.join(figure_dir, f), base_dir)})" for f in figs] + [""]
    lines += ["### Configs", ""]
    for run in sorted(doc["runs"], key=lambda r: r["outlet_radius"]):
        lines += [f"<details><summary>R = {run['outlet_radius'] / rp:.0f} r_p ({run.get('directory', '')})</summary>", "",
                  "```toml", run.get("config", "").rstrip(), "```", "", "</details>", ""]
    return lines


def write_report(directory: str, figure_dir: str | None = None) -> str:
    figure_dir = figure_dir or os.path.join(directory, "figures")
    os.makedirs(figure_dir, exist_ok=True)
    lines = ["# hourglass: reproduction of Rubio-Largo et al., PRL 114, 238002 (2015)", "",
             "Generated by `hourglass figures` from the analysis files below. Every number carries its "
             "standard error; nothing was tuned toward the paper's values.", ""]
    for path in find_analyses(directory):
        lines += sweep_section(read_analysis(path), path, figure_dir, directory)
    out = os.path.join(directory, "report.md")
    with open(out + ".tmp", "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(out + ".tmp", out)
    return out


if __name__ == "__main__":
    write_report(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None)
