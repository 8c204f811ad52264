"""DIR/report.md (a summary table against the paper first, then each sweep's numbers, notes and
figures) and DIR/configs.md (every run's deck), from the analysis.json files under DIR.

    python3 -m hourglass.report DIR [FIGDIR]    (also written by ``hourglass figures DIR``)

Every number is read through :mod:`hourglass.values`: a null prints as 'n/a' and is listed under
"Not computed" with the reason ``analyze`` gave. Paths are relative to DIR (:mod:`hourglass.paths`).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import values as V
from .paths import relativize, sweep_origin
from .readers import find_analyses, read_analysis
from .values import block, get, num, pm

# Rubio-Largo et al., PRL 114, 238002 (2015), and the works it cites for the same quantities.
PAPER_GAMMA = {3: (1.09, "1.09 (numerics, Fig. 5b)"), 2: (1.10, "1.10 (experiment, Fig. 5a)")}
JANDA = (1.07, 0.015)  # Janda et al., PRL 108, 248001 (2012): 2D fit of v_c(R)


def _kind(doc: dict) -> str:
    return "quasi-2D slab, slit outlet" if doc.get("dim") == 2 else "3D cylinder, circular outlet"


def _f(x, spec: str = ".3g") -> str:
    v = num(x)
    return format(v, spec) if math.isfinite(v) else "n/a"


def _deviation(value, error, reference) -> str:
    """'+x% (n σ)' of a measured value from a reference; 'n/a' where the value is missing."""
    v, e = num(value), num(error)
    if not math.isfinite(v):
        return "n/a"
    rel = 100.0 * (v - reference) / reference
    if math.isfinite(e) and e > 0:
        return f"{rel:+.1f}%, {abs(v - reference) / e:.1f} σ"
    return f"{rel:+.1f}%"


def _ratios(doc: dict) -> List[float]:
    return [get(r, "outlet_velocity", "ratio") for r in doc.get("runs", [])]


def _gradient_ratio(doc: dict) -> Tuple[float, float]:
    grad = block(block(doc, "sweep"), "contact_pressure_gradient")
    ref = get(grad, "rho_b_g")
    return get(grad, "mean") / ref, get(grad, "error") / ref


def _cell(value, error, reference=None, extra: str = "") -> str:
    """'v ± e' (with the deviation from ``reference``), or 'not computed' (listed under Not computed)."""
    if not V.finite(value):
        return "not computed"
    dev = f" ({_deviation(value, error, reference)})" if reference is not None else ""
    return pm(value, error) + dev + extra


def summary_rows(doc: dict) -> List[Tuple[str, str, str]]:
    """(quantity, this work, paper) for one sweep."""
    s = block(doc, "sweep")
    dim = doc.get("dim", 3)
    g, gv, zc0, dome, bev = (block(s, k) for k in ("gamma", "gamma_from_outlet_velocity", "z_c0_over_R", "dome", "beverloo"))
    ref, ref_text = PAPER_GAMMA[2 if dim == 2 else 3]
    ratios = [v for v in _ratios(doc) if math.isfinite(v)]
    gr, gre = _gradient_ratio(doc)
    ab = (f"a = {pm(dome.get('a'), dome.get('a_error'))}, b = {pm(dome.get('b'), dome.get('b_error'))}"
          if V.finite(dome.get("a"), dome.get("b")) else "not computed")
    return [
        ("γ = ∫ a/g dh, mean over R", _cell(g.get("mean"), g.get("error"), ref), ref_text),
        ("γ from v_c² = 2γgR", _cell(gv.get("gamma"), gv.get("error"), JANDA[0]), f"{JANDA[0]} ± {JANDA[1]} (Janda 2012, 2D exp.)"),
        ("v_c / √(2γgR), per R", f"{min(ratios):.2f}–{max(ratios):.2f}" if ratios else "not computed", "1"),
        ("z_c(0)/R, mean over R", _cell(zc0.get("mean"), zc0.get("error"), extra=f" (χ²/dof {_f(zc0.get('reduced_chi2'), '.1f')})"),
         "collapses with R (Figs. 3b, 4)"),
        ("dome z_c/R = a − b (r/R)²", ab, "parabola (Fig. 4), no values"),
        ("axial dp_c/dz / (ρ_b g)", _cell(gr, gre), "of order 1, ~independent of R"),
        ("Beverloo C", _cell(bev.get("C"), bev.get("C_error")), "≈ 0.58 (3D literature)"),
        ("Beverloo k", _cell(bev.get("k"), bev.get("k_error")), "1–3 (literature)"),
    ]


def summary_section(docs: List[dict]) -> List[str]:
    head = "| quantity | " + " | ".join(f"{_kind(d).split(',')[0]}: this work | paper" for d in docs) + " |"
    lines = ["## Summary", "", head, "|---" * (1 + 2 * len(docs)) + "|"]
    rows = [summary_rows(d) for d in docs]
    for k, (quantity, _, _) in enumerate(rows[0]):
        lines.append(f"| {quantity} | " + " | ".join(f"{r[k][1]} | {r[k][2]}" for r in rows) + " |")
    lines += ["", "Errors are one standard error (block averages over the steady window); the differences "
              "in brackets are from the paper's value. The paper's 2D numbers are from an experiment, ours from a "
              "simulated slab.", ""]
    return lines


def missing_section(docs: List[dict], skipped: Dict[str, str]) -> List[str]:
    items = []
    for doc in docs:
        rp = num(doc.get("particle_radius"))
        kind = _kind(doc).split(",")[0]
        for run in doc.get("runs", []):
            if not V.finite(run.get("outlet_radius")):
                items.append(f"{kind}, run {run.get('directory', '?')}: outlet_radius null (left out of the figures)")
            name = f"R = {num(run.get('outlet_radius')) / rp:.0f} r_p" if V.finite(run.get("outlet_radius"), rp) else \
                f"run {run.get('directory', '?')}"
            items += [f"{kind}, {m}" for m in V.missing_in_run(run, name)]
        items += [f"{kind}, {m}" for m in V.missing_in_sweep(block(doc, "sweep"))]
        for label, key in (("bulk density ρ_b", "bulk_density"),):
            m = V.missing(f"{kind}, sweep, {label}", doc.get(key), "value")
            items += [m] if m else []
        for key in ("particle_radius", "gravity"):
            items += [] if V.finite(doc.get(key)) else [f"{kind}, {key}: null or missing in analysis.json"]
    items += [f"figure {name}: not drawn ({reason})" for name, reason in sorted(skipped.items())]
    if not items:
        return []
    return ["## Not computed", ""] + [f"- {i}" for i in items] + [""]


def _monotonic(run: dict) -> str:
    """Whether the contact pressure near the axis never drops with height by more than 2σ between
    neighbouring grid heights over the fitted window (the band average where there is one)."""
    band = run.get("contact_pressure_band")
    src, key, ekey = (band, "mean", "error") if isinstance(band, dict) else (block(run, "axial"), "contact_pressure", "contact_pressure_error")
    z = np.asarray(src.get("z", []), dtype=float)
    p = np.asarray(src.get(key, []), dtype=float)
    e = np.asarray(src.get(ekey, np.zeros_like(p)), dtype=float)
    win = block(run, "contact_pressure_gradient").get("z_window")
    if z.size < 3 or p.shape != z.shape or e.shape != z.shape or win is None or len(win) != 2:
        return "n/a"
    sel = (z >= num(win[0])) & (z <= num(win[1])) & np.isfinite(p)
    if np.count_nonzero(sel) < 3:
        return "n/a"
    de = np.hypot(e[sel][1:], e[sel][:-1])
    drops = int(np.count_nonzero(np.diff(p[sel]) < -2.0 * np.where(np.isfinite(de), de, 0.0)))
    return "yes" if drops == 0 else f"no ({drops} drops > 2σ)"


def _per_run_table(doc: dict) -> List[str]:
    rp = num(doc.get("particle_radius"))
    pu = block(doc, "units").get("pressure", "Pa")
    lines = ["### Per outlet radius", "",
             f"| R [r_p] | W [kg/s] | z_c(0)/R | dome a, b (this R) | dp_c/dz [{pu}/m] | p_c monotonic | γ | v_c meas. [m/s] | √(2γgR) [m/s] | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for run in sorted(doc.get("runs", []), key=lambda r: num(r.get("outlet_radius"))):
        d = run.get("dome") or {}
        km, ov, fr = block(run, "kinetic_pressure_maximum"), block(run, "outlet_velocity"), block(run, "flow_rate")
        g, gam = block(run, "contact_pressure_gradient"), block(run, "gamma")
        grad = pm(g.get("value"), g.get("error"))
        if V.finite(g.get("break_z")):
            grad += f" (ramp to {g['break_z'] / rp:.1f} r_p)"
        lines.append(
            f"| {_f(num(run.get('outlet_radius')) / rp, '.0f')} | {pm(fr.get('value'), fr.get('error'))} | "
            f"{pm(km.get('z_over_R'), km.get('z_over_R_error'))} | {pm(d.get('a'), d.get('a_error'))}, {pm(d.get('b'), d.get('b_error'))} | "
            f"{grad} | {_monotonic(run)} | {pm(gam.get('value'), gam.get('error'))} | {pm(ov.get('measured'), ov.get('error'))} | "
            f"{pm(ov.get('predicted'), ov.get('predicted_error'))} | {pm(ov.get('ratio'), ov.get('ratio_error'))} |")
    return lines + [""]


def _sweep_table(doc: dict) -> List[str]:
    """The sweep-level fits with their goodness of fit (the summary gives them against the paper)."""
    s = block(doc, "sweep")
    g, gv, zc0, dome, grad, bev = (block(s, k) for k in (
        "gamma", "gamma_from_outlet_velocity", "z_c0_over_R", "dome", "contact_pressure_gradient", "beverloo"))
    pu = block(doc, "units").get("pressure", "Pa")
    chi = lambda b: _f(b.get("reduced_chi2"), ".2f")  # noqa: E731
    return ["### Across the sweep", "", "| combined | value | χ²/dof | detail |", "|---|---|---|---|",
            f"| γ, weighted mean over R | {pm(g.get('mean'), g.get('error'))} | {chi(g)} | {_f(g.get('n'), '.0f')} radii |",
            f"| γ from v_c² = 2γgR | {pm(gv.get('gamma'), gv.get('error'))} | {chi(gv)} | fit over R |",
            f"| z_c(0)/R, weighted mean | {pm(zc0.get('mean'), zc0.get('error'))} | {chi(zc0)} | values {V.values(zc0.get('values', []))} |",
            f"| dome a, b | {pm(dome.get('a'), dome.get('a_error'))}, {pm(dome.get('b'), dome.get('b_error'))} | {chi(dome)} | "
            f"{_f(dome.get('points'), '.0f')} maxima, all R |",
            f"| dp_c/dz, weighted mean [{pu}/m] | {pm(grad.get('mean'), grad.get('error'))} | {chi(grad)} | spread over R "
            f"{_f(100 * num(grad.get('relative_spread')), '.0f')}%; ρ_b g = {_f(grad.get('rho_b_g'), '.4g')} {pu}/m |",
            f"| Beverloo C, k | {pm(bev.get('C'), bev.get('C_error'))}, {pm(bev.get('k'), bev.get('k_error'))} | {chi(bev)} | "
            f"exponent {_f(bev.get('exponent'), 'g')}, D = 2R |", ""]


def _notes(doc: dict) -> List[str]:
    s = block(doc, "sweep")
    dim = doc.get("dim", 3)
    rp = num(doc.get("particle_radius"))
    pu = block(doc, "units").get("pressure", "Pa")
    g, zc0, grad = block(s, "gamma"), block(s, "z_c0_over_R"), block(s, "contact_pressure_gradient")
    ref = PAPER_GAMMA[2 if dim == 2 else 3][0]
    notes = []
    if V.finite(g.get("mean"), g.get("error")) and abs(g["mean"] - ref) > 2 * g["error"]:
        notes.append(
            f"γ differs from the paper's {ref} ({_deviation(g['mean'], g['error'], ref)}). Candidate causes: the tail cut "
            "of the integral (it drops the part of the profile below noise, biasing γ low by about a/g at the cut "
            "times the decay length), the finite number of snapshot pairs, the first bin held constant down to "
            "h = 0, and a different friction coefficient (the paper does not give μ).")
    ratios = [v for v in _ratios(doc) if math.isfinite(v)]
    if ratios and max(abs(v - 1) for v in ratios) > 0.10:
        notes.append("Some outlet velocities deviate from √(2γgR) by more than 10%: the CG velocity at the outlet "
                     "plane is smoothed over w and the outlet rim.")
    if num(zc0.get("reduced_chi2")) > 4.0:
        notes.append(f"z_c(0)/R is not the same for every R within the errors (χ²/dof {zc0['reduced_chi2']:.1f}, values "
                     f"{V.values(zc0.get('values', []))}): the collapse of the kinetic-pressure maximum with R is not "
                     "reproduced to that precision; more snapshots, taller columns (the free surface close above 3R "
                     "shifts the profile) or a wider R range may tell why.")
    runs = sorted(doc.get("runs", []), key=lambda r: num(r.get("outlet_radius")))
    g0 = block(runs[0], "contact_pressure_gradient") if runs else {}
    if "break_z" in g0 and len(g0.get("z_window", [])) == 2:
        fixed = [block(block(r, "contact_pressure_gradient"), "fixed_window") for r in runs]
        fv = [get(f, "value") for f in fixed]
        fw = [num(v) for v in fixed[0].get("z_window", [math.nan, math.nan])]
        spread = (max(fv) - min(fv)) / abs(float(np.mean(fv))) if all(math.isfinite(v) for v in fv) else math.nan
        notes.append(
            f"dp_c/dz is the slope of the ramp-plateau fit p = a + G min(z, z_b) to the contact pressure averaged over "
            f"r ≤ {_f(num(g0.get('band_r_max')) / rp, 'g')} r_p, over z = {_f(num(g0['z_window'][0]) / rp, 'g')} r_p to "
            "8 r_p below the free surface: in this short column the axial contact pressure rises from the outlet and "
            "then saturates (Janssen), so a straight line over a fixed window mixes the two regimes. For comparison, "
            f"the straight line on the r = 0 profile over {_f(fw[0] / rp, 'g')}–{_f(fw[1] / rp, 'g')} r_p gives "
            f"{V.values(fv, 4)} {pu}/m (spread {_f(100 * spread, '.0f')}%).")
    if num(grad.get("relative_spread")) > 0.2:
        notes.append(f"The axial contact-pressure gradient varies by {100 * grad['relative_spread']:.0f}% across R (more than 20%).")
    elif num(grad.get("reduced_chi2")) > 2.0:
        notes.append(f"The axial contact-pressure gradients agree within {100 * num(grad.get('relative_spread')):.0f}% across R, "
                     f"but not within their errors (χ²/dof {grad['reduced_chi2']:.1f}): a weak dependence on R, or block "
                     "errors too small for a time series correlated over more than a block, remains.")
    return ["Notes:", ""] + [f"- {n}" for n in notes] + [""] if notes else []


def _figure_lines(figure_dir: str, base_dir: str, match) -> List[str]:
    from .figures import FIGURES

    lines = []
    for base, _, _, caption in FIGURES.values():
        for name in (n for n in (base, base + "_2d", base + "_3d2d") if match(n)):
            png = os.path.join(figure_dir, name + ".png")
            if os.path.isfile(png):
                rel = os.path.relpath(png, base_dir)
                lines += [f"![{name}]({rel})", "", f"*{caption}* ([PDF]({rel[:-4]}.pdf))", ""]
    return lines


def sweep_section(doc: dict, path: str, figure_dir: str, base_dir: str) -> List[str]:
    rp = num(doc.get("particle_radius"))
    st = block(doc, "settings")
    bd = block(doc, "bulk_density")
    lines = [f"## {_kind(doc)}", ""]
    if doc.get("synthetic"):
        lines += ["> **Synthetic data** (test fixture shaped like real output): these numbers are not results.", ""]
    local = st.get("kinetic_stress") == "local"
    lines += [f"Source: `{os.path.relpath(path, base_dir)}`. Particle radius r_p = {_f(rp, 'g')} m, particle density "
              f"{_f(doc.get('particle_density'), 'g')} kg/m³, g = {_f(doc.get('gravity'), 'g')} m/s², bulk density "
              f"ρ_b = {pm(bd.get('value'), bd.get('error'), 4)} kg/m³.", "",
              f"Coarse-graining: {st.get('cg_kernel', 'n/a')} kernel, w = {_f(num(st.get('cg_width')) / rp, 'g')} r_p, cut at "
              f"{_f(st.get('cg_cutoff'), 'g')} w; kinetic stress with V "
              f"{'at the field point in the same snapshot (Eq. 2)' if local else 'time-averaged first (mean-flow variant)'}; "
              f"pressures are {st.get('pressure_convention', 'n/a')}. Acceleration from snapshot pairs "
              f"{_f(st.get('acceleration_dt'), '.4g')} s apart in cubic bins of {_f(num(st.get('acceleration_bin_width')) / rp, 'g')} r_p.", ""]
    lines += _per_run_table(doc) + _sweep_table(doc) + _notes(doc)
    two = doc.get("dim") == 2
    figs = _figure_lines(figure_dir, base_dir, lambda n: n.endswith("_2d") == two and not n.endswith("_3d2d"))
    return lines + (["### Figures", ""] + figs if figs else [])


def configs_text(entries: List[Tuple[str, dict]], base_dir: str) -> str:
    """configs.md: each run's deck as ``hourglass run`` recorded it, with the paths in it relative to
    its sweep's folder (where analysis.json lies; :mod:`hourglass.paths`)."""
    lines = ["# Configs of every run", "",
             "Each run's config.toml as `hourglass run` wrote it (the deck it read with every `--set` applied). "
             "Paths in a deck are relative to its sweep's folder, which stands for the folder the sweep was made in.", ""]
    for path, doc in entries:
        origin = sweep_origin(doc)
        folder = os.path.relpath(os.path.dirname(os.path.abspath(path)), os.path.abspath(base_dir))
        rp = num(doc.get("particle_radius"))
        lines += [f"## {_kind(doc)}: `{folder}/`", ""]
        for run in sorted(doc.get("runs", []), key=lambda r: num(r.get("outlet_radius"))):
            text = run.get("config") or "(no config recorded)"
            if origin:
                text = relativize(text, origin)[0]
            lines += [f"### R = {_f(num(run.get('outlet_radius')) / rp, '.0f')} r_p (`{folder}/{run.get('directory', '')}`)",
                      "", "```toml", text.rstrip(), "```", ""]
    return "\n".join(lines)


def _write(path: str, text: str) -> None:
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.write(text if text.endswith("\n") else text + "\n")
    os.replace(path + ".tmp", path)


def write_report(directory: str, figure_dir: Optional[str] = None, skipped: Optional[Dict[str, str]] = None) -> str:
    """Writes DIR/report.md and DIR/configs.md; returns the report's path."""
    figure_dir = figure_dir or os.path.join(directory, "figures")
    os.makedirs(figure_dir, exist_ok=True)
    entries = sorted(((p, read_analysis(p)) for p in find_analyses(directory)), key=lambda e: e[1].get("dim") == 2)
    docs = [d for _, d in entries]
    lines = ["# hourglass: reproduction of Rubio-Largo et al., PRL 114, 238002 (2015)", "",
             "Generated by `hourglass figures` from the analysis files below. Every number carries its standard "
             "error; nothing was tuned toward the paper's values. The configs of every run: [configs.md](configs.md).", ""]
    if docs:
        lines += summary_section(docs)
    lines += missing_section(docs, skipped or {})
    both = _figure_lines(figure_dir, directory, lambda n: n.endswith("_3d2d"))
    if both:
        lines += ["## Figures, 3D (left) and quasi-2D (right) side by side", ""] + both
    for path, doc in entries:
        lines += sweep_section(doc, path, figure_dir, directory)
    _write(os.path.join(directory, "configs.md"), configs_text(entries, directory))
    out = os.path.join(directory, "report.md")
    _write(out, "\n".join(lines))
    return out


if __name__ == "__main__":
    write_report(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None)
