"""The paper's figures (Rubio-Largo et al., PRL 114, 238002) from ``analysis.json`` files.

    python3 -m hourglass.figures DIR [--out FIGDIR]

DIR holds ``analysis.json`` or subdirectories that do (e.g. ``results/3d``, ``results/2d``).
Every figure is written as PNG and PDF; 2D (slab) sweeps get the suffix ``_2d``. Pressures are
-tr(sigma), positive under compression, as the labels say.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Dict, List

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .readers import find_analyses, read_analysis, run_by_radius  # noqa: E402

FIGURE_RADIUS_RP = 16.0  # Figs. 1 and 2 of the paper are at R = 16 r_p


def _unit(doc: dict, key: str, default: str) -> str:
    return doc.get("units", {}).get(key, default)


def _suffix(doc: dict) -> str:
    return "_2d" if doc["dim"] == 2 else ""


def _horizontal(doc: dict) -> str:
    return "x" if doc["dim"] == 2 else "r"


def _label_runs(doc: dict) -> List[tuple]:
    rp = doc["particle_radius"]
    runs = sorted(doc["runs"], key=lambda r: r["outlet_radius"])
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(runs), 1)))
    return [(run, f"R = {run['outlet_radius'] / rp:.0f} $r_p$", c) for run, c in zip(runs, colours)]


def _save(fig, out_dir: str, name: str) -> List[str]:
    paths = []
    for ext in ("png", "pdf"):
        path = os.path.join(out_dir, f"{name}.{ext}")
        fig.savefig(path, dpi=120)
        paths.append(path)
    plt.close(fig)
    return paths


def _mirrored(maps: dict, key: str):
    """A field on (r >= 0, z) mirrored to -r so the map shows the whole outlet region."""
    r = maps["r"]
    z = maps["z"]
    f = maps[key]
    full = np.concatenate([f[:0:-1], f], axis=0)
    coords = np.concatenate([-r[:0:-1], r])
    return coords, z, full


def _map_panel(ax, doc, maps, key, label, cmap, scale=1.0):
    x, z, f = _mirrored(maps, key)
    mesh = ax.pcolormesh(x, z, (f * scale).T, shading="auto", cmap=cmap, rasterized=True)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{_horizontal(doc)} [m]")
    ax.set_ylabel("z [m]")
    plt.colorbar(mesh, ax=ax, label=label, shrink=0.85)
    return mesh


def _outlet_marks(ax, R, maps=None):
    """Marks the outlet and frames the outlet region (|r| < 2R clipped to the grid, z < 4R)."""
    ax.plot([-R, R], [0, 0], color="white", lw=3, solid_capstyle="butt")
    if maps is not None:
        half = min(2.0 * R, float(maps["r"][-1]))
        ax.set_xlim(-half, half)
        ax.set_ylim(0.0, min(4.0 * R, float(maps["z"][-1])))


def figure_1(doc: dict, out_dir: str) -> List[str]:
    run = _maps_run(doc)
    if run is None:
        return []
    maps = run["maps"]
    rp = doc["particle_radius"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), layout="constrained")
    _map_panel(axes[0], doc, maps, "velocity_z", "$v_z$ [m/s]", "viridis")
    _map_panel(axes[1], doc, maps, "solid_fraction", f"solid fraction $\\phi$ [-] ({_unit(doc, 'solid_fraction', 'volume fraction')})", "magma")
    for ax, title in zip(axes, ("(a) vertical velocity", "(b) solid fraction")):
        _outlet_marks(ax, run["outlet_radius"], maps)
        ax.set_title(title)
    fig.suptitle(f"Fig. 1 {_kind(doc)}: R = {run['outlet_radius'] / rp:.0f} $r_p$, Gaussian CG, w = {doc['settings']['cg_width'] / rp:.2g} $r_p$")
    return _save(fig, out_dir, "fig1_velocity_solid_fraction" + _suffix(doc))


def _kind(doc):
    return "(quasi-2D slab)" if doc["dim"] == 2 else "(3D silo)"


def _maps_run(doc):
    with_maps = [r for r in doc["runs"] if "maps" in r]
    if not with_maps:
        return None
    rp = doc["particle_radius"]
    return min(with_maps, key=lambda r: abs(r["outlet_radius"] / rp - FIGURE_RADIUS_RP))


def figure_2(doc: dict, out_dir: str) -> List[str]:
    run = _maps_run(doc)
    if run is None:
        return []
    maps = run["maps"]
    rp = doc["particle_radius"]
    R = run["outlet_radius"]
    has_contact = np.any(np.isfinite(maps["contact_pressure"]))
    fig, axes = plt.subplots(1, 2 if has_contact else 1, figsize=(11 if has_contact else 5.5, 5.5), squeeze=False,
                             layout="constrained")
    axes = axes[0]
    k = 0
    if has_contact:
        _map_panel(axes[0], doc, maps, "contact_pressure", f"contact pressure $-\\mathrm{{tr}}\\,\\sigma^c$ [{_unit(doc, 'pressure', 'Pa')}]", "cividis")
        axes[0].set_title("(a) contact pressure")
        _outlet_marks(axes[0], R, maps)
        k = 1
    ax = axes[k]
    _map_panel(ax, doc, maps, "kinetic_pressure", f"kinetic pressure $-\\mathrm{{tr}}\\,\\sigma^k$ [{_unit(doc, 'pressure', 'Pa')}]", "inferno")
    zc = run["z_c"]
    if len(zc["r"]):
        rr = np.concatenate([-zc["r"][::-1], zc["r"]])
        zz = np.concatenate([zc["z"][::-1], zc["z"]])
        ax.plot(rr, zz, "o", ms=2.5, color="cyan", label="maxima $z_c(r)$")
    dome = run.get("dome")
    if dome:
        x = np.linspace(-1.0, 1.0, 101) * doc["settings"]["dome_x_max"]
        ax.plot(x * R, R * (dome["a"] - dome["b"] * x**2), "-", color="white", lw=1.5,
                label=f"parabola $z_c/R = {dome['a']:.2f} - {dome['b']:.2f}(r/R)^2$")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(("(b)" if has_contact else "") + " kinetic pressure")
    _outlet_marks(ax, R, maps)
    fig.suptitle(f"Fig. 2 {_kind(doc)}: R = {R / rp:.0f} $r_p$; pressures are $-\\mathrm{{tr}}\\,\\sigma$ (positive under compression)")
    return _save(fig, out_dir, "fig2_pressure_maps" + _suffix(doc))


def figure_3(doc: dict, out_dir: str) -> List[str]:
    runs = _label_runs(doc)
    has_contact = any(np.any(np.isfinite(run["axial"]["contact_pressure"])) for run, _, _ in runs)
    fig, axes = plt.subplots(1, 2 if has_contact else 1, figsize=(11 if has_contact else 6, 4.5), squeeze=False,
                             layout="constrained")
    axes = axes[0]
    k = 0
    if has_contact:
        ax = axes[0]
        banded = all("contact_pressure_band" in run for run, _, _ in runs)
        rp = doc["particle_radius"]
        for run, label, colour in runs:
            if banded:
                # The r = 0 line holds ~2 grains per height: faint; the band the gradient is
                # fitted on, solid; the ramp-plateau fit, dashed over its window.
                ax.plot(run["axial"]["z"], run["axial"]["contact_pressure"], color=colour, alpha=0.25, lw=0.8)
                band = run["contact_pressure_band"]
                ax.plot(band["z"], band["mean"], color=colour, label=label)
                g = run["contact_pressure_gradient"]
                if g.get("value") is not None and g.get("break_z") is not None and np.isfinite(g["value"]):
                    lo, hi = g["z_window"]
                    zz = np.linspace(lo, hi, 200)
                    zb = g["break_z"]
                    zm = np.asarray(band["z"], dtype=float)
                    pm = np.asarray(band["mean"], dtype=float)
                    sel = (zm >= lo) & (zm <= hi)
                    # intercept of the mean profile's fit at the per-block mean gradient
                    a = float(np.mean(pm[sel] - g["value"] * np.minimum(zm[sel], zb)))
                    ax.plot(zz, a + g["value"] * np.minimum(zz, zb), color=colour, ls="--", lw=0.9)
            else:
                ax.plot(run["axial"]["z"], run["axial"]["contact_pressure"], color=colour, label=label)
        ax.set_xlabel("z [m]")
        ax.set_ylabel(f"contact pressure $-\\mathrm{{tr}}\\,\\sigma^c$ [{_unit(doc, 'pressure', 'Pa')}]")
        if banded:
            band_rp = runs[0][0]["contact_pressure_band"]["r_max"] / rp
            ax.set_title(f"(a) contact pressure, r \u2264 {band_rp:g} $r_p$ (faint: r = 0; dashed: ramp fit)", fontsize=10)
        else:
            ax.set_title("(a) contact pressure on the axis")
        ax.legend(fontsize=7)
        k = 1
    ax = axes[k]
    for run, label, colour in runs:
        ax.plot(run["axial"]["z"], run["axial"]["kinetic_pressure"], color=colour, label=label)
    ax.set_xlabel("z [m] (r = 0)")
    ax.set_ylabel(f"kinetic pressure $-\\mathrm{{tr}}\\,\\sigma^k$ [{_unit(doc, 'pressure', 'Pa')}]")
    ax.set_title(("(b)" if has_contact else "") + " kinetic pressure on the axis")
    ax.legend(fontsize=7, loc="upper right")
    inset = ax.inset_axes([0.45, 0.35, 0.5, 0.38])
    for run, label, colour in runs:
        z = run["axial"]["z"]
        p = run["axial"]["kinetic_pressure"]
        peak = np.nanmax(p) if np.any(np.isfinite(p)) else 1.0
        inset.plot(z / run["outlet_radius"], p / peak, color=colour)
    inset.set_xlim(0, 4)
    inset.set_xlabel("z/R", fontsize=7)
    inset.set_ylabel("$p_k / p_k^{max}$", fontsize=7)
    inset.tick_params(labelsize=6)
    fig.suptitle(f"Fig. 3 {_kind(doc)}: axial profiles for every outlet radius")
    return _save(fig, out_dir, "fig3_axial_pressures" + _suffix(doc))


def figure_4(doc: dict, out_dir: str) -> List[str]:
    fig, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
    for run, label, colour in _label_runs(doc):
        R = run["outlet_radius"]
        zc = run["z_c"]
        if len(zc["r"]) == 0:
            continue
        ax.errorbar(zc["r"] / R, zc["z"] / R, yerr=zc["error"] / R, fmt="o", ms=3, color=colour, label=label, capsize=1.5)
    dome = doc["sweep"].get("dome")
    if dome and "a" in dome:
        x = np.linspace(0, doc["settings"]["dome_x_max"], 100)
        ax.plot(x, dome["a"] - dome["b"] * x**2, "r-", lw=2,
                label=f"fit $z_c/R = ({dome['a']:.3f}\\pm{dome['a_error']:.3f}) - ({dome['b']:.3f}\\pm{dome['b_error']:.3f})(r/R)^2$")
    ax.set_xlabel(f"{_horizontal(doc)}/R [-]")
    ax.set_ylabel("$z_c/R$ [-]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    ax.set_title(f"Fig. 4 {_kind(doc)}: height of the kinetic-pressure maximum")
    return _save(fig, out_dir, "fig4_maxima_dome" + _suffix(doc))


def figure_5(doc: dict, out_dir: str) -> List[str]:
    fig, ax = plt.subplots(figsize=(6.5, 4.5), layout="constrained")
    ax.fill_between([0, 1], [1, 1], 0, color="0.85", label="free-fall arch: $a/g = \\Theta(1 - h)$")
    for run, label, colour in _label_runs(doc):
        a = run["acceleration"]
        R = run["outlet_radius"]
        ax.errorbar(np.asarray(a["z"]) / R, a["a_over_g"], yerr=a["error"], fmt="o-", ms=2.5, lw=0.8, color=colour,
                    capsize=1.2, label=f"{label}: $\\gamma$ = {run['gamma']['value']:.3f} $\\pm$ {run['gamma']['error']:.3f}")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlim(0, 4)
    ax.set_xlabel("h = z/R [-] (r = 0)")
    ax.set_ylabel("$a_{eff}/g$ [-] (downward)")
    g = doc["sweep"]["gamma"]
    ax.set_title(f"Fig. 5 {_kind(doc)}: effective acceleration; mean $\\gamma$ = {g['mean']:.3f} $\\pm$ {g['error']:.3f}")
    ax.legend(fontsize=7)
    return _save(fig, out_dir, "fig5_acceleration" + _suffix(doc))


def figure_flow_rate(doc: dict, out_dir: str) -> List[str]:
    rp = doc["particle_radius"]
    runs = sorted(doc["runs"], key=lambda r: r["outlet_radius"])
    R = np.asarray([r["outlet_radius"] for r in runs])
    W = np.asarray([r["flow_rate"]["value"] for r in runs])
    We = np.asarray([r["flow_rate"]["error"] for r in runs])
    fig, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
    ax.errorbar(R / rp, W, yerr=We, fmt="o", color="k", capsize=2, label="measured (steady state)")
    bev = doc["sweep"].get("beverloo")
    if bev and np.isfinite(bev.get("C", np.nan)):
        d = 2 * rp
        RR = np.linspace(max(bev["k"] * d / 2 * 1.01, 0.5 * R.min()), 1.1 * R.max(), 200)
        depth = doc.get("slab_gap", 1.0) if doc["dim"] == 2 else 1.0
        p = 1.5 if doc["dim"] == 2 else 2.5
        rho_b = doc["bulk_density"]["value"]
        curve = bev["C"] * rho_b * math.sqrt(doc["gravity"]) * depth * np.clip(2 * RR - bev["k"] * d, 0, None) ** p
        ax.plot(RR / rp, curve, "r-", label=(f"Beverloo, C = {bev['C']:.3f} $\\pm$ {bev['C_error']:.3f}, "
                                            f"k = {bev['k']:.2f} $\\pm$ {bev['k_error']:.2f}"))
    ax.set_xlabel("outlet radius R [$r_p$]")
    ax.set_ylabel("mass flow rate W [kg/s]")
    form = "$W = C\\rho_b\\sqrt{g}\\,T\\,(D-kd)^{3/2}$" if doc["dim"] == 2 else "$W = C\\rho_b\\sqrt{g}(D-kd)^{5/2}$"
    ax.set_title(f"Flow rate {_kind(doc)}: {form}, D = 2R")
    ax.legend(fontsize=7)
    return _save(fig, out_dir, "flow_rate_beverloo" + _suffix(doc))


def figure_outlet_velocity(doc: dict, out_dir: str) -> List[str]:
    runs = sorted(doc["runs"], key=lambda r: r["outlet_radius"])
    pred = np.asarray([r["outlet_velocity"]["predicted"] for r in runs])
    pred_e = np.asarray([r["outlet_velocity"]["predicted_error"] for r in runs])
    meas = np.asarray([r["outlet_velocity"]["measured"] for r in runs])
    meas_e = np.asarray([r["outlet_velocity"]["error"] for r in runs])
    fig, ax = plt.subplots(figsize=(5.5, 5), layout="constrained")
    top = 1.15 * max(np.nanmax(pred), np.nanmax(meas))
    line = np.linspace(0, top, 10)
    ax.fill_between(line, 0.9 * line, 1.1 * line, color="0.9", label="$\\pm$10%")
    ax.plot(line, line, "k--", lw=1, label="$v_c = \\sqrt{2\\gamma g R}$")
    for (run, label, colour), x, xe, y, ye in zip(_label_runs(doc), pred, pred_e, meas, meas_e):
        ax.errorbar(x, y, xerr=xe, yerr=ye, fmt="o", color=colour, label=label, capsize=2)
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("$\\sqrt{2\\gamma g R}$ [m/s] (each run's own $\\gamma$)")
    ax.set_ylabel("measured $|v_z|$ at the outlet centre [m/s]")
    gv = doc["sweep"].get("gamma_from_outlet_velocity", {})
    ax.set_title(f"Outlet velocity {_kind(doc)}; fit of $v_c^2 = 2\\gamma g R$: $\\gamma$ = {gv.get('gamma', float('nan')):.3f} $\\pm$ {gv.get('error', float('nan')):.3f}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    return _save(fig, out_dir, "outlet_velocity" + _suffix(doc))


ALL_FIGURES = (figure_1, figure_2, figure_3, figure_4, figure_5, figure_flow_rate, figure_outlet_velocity)
FIGURE_NAMES = {
    "fig1": figure_1, "fig2": figure_2, "fig3": figure_3, "fig4": figure_4, "fig5": figure_5,
    "flow_rate": figure_flow_rate, "outlet_velocity": figure_outlet_velocity,
}


def make_all(directory: str, out_dir: str | None = None, only: List[str] | None = None) -> Dict[str, List[str]]:
    """Every figure (or those named in ``only``, keys of FIGURE_NAMES) for every analysis.json
    under ``directory``; returns {analysis path: files}."""
    if only:
        unknown = [n for n in only if n not in FIGURE_NAMES]
        if unknown:
            raise RuntimeError(f"unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURE_NAMES)}")
    makers = [FIGURE_NAMES[n] for n in only] if only else list(ALL_FIGURES)
    analyses = find_analyses(directory)
    if not analyses:
        raise FileNotFoundError(f"{directory}: no analysis.json here or in its subdirectories (run 'hourglass analyze' first)")
    out_dir = out_dir or os.path.join(directory, "figures")
    os.makedirs(out_dir, exist_ok=True)
    written: Dict[str, List[str]] = {}
    for path in analyses:
        doc = read_analysis(path)
        files: List[str] = []
        for make in makers:
            files += make(doc, out_dir)
        written[path] = files
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="hourglass figures", description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", help="results directory holding analysis.json (or subdirectories that do)")
    parser.add_argument("--out", help="where the figures go (default DIR/figures)")
    parser.add_argument("--no-report", action="store_true", help="skip DIR/report.md")
    parser.add_argument("--only", help=f"comma-separated subset of: {', '.join(FIGURE_NAMES)}")
    args = parser.parse_args(argv)
    try:
        written = make_all(args.directory, args.out, args.only.split(",") if args.only else None)
    except (FileNotFoundError, RuntimeError) as e:
        print(f"hourglass figures: error: {e}", file=sys.stderr)
        return 2
    for path, files in written.items():
        print(f"{path}: {len(files)} files")
    if not args.no_report:
        from .report import write_report

        report = write_report(args.directory, args.out or os.path.join(args.directory, "figures"))
        print(f"report: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
