"""One panel of one sweep each: the drawing behind every figure of :mod:`hourglass.figures`.

A panel takes an axes and an analysis document (:func:`hourglass.readers.read_analysis`) and never
fails on a null: what is missing is written into the panel. Pressures are -tr(sigma), positive
under compression.
"""

from __future__ import annotations

import math
import textwrap
from typing import List, Optional, Tuple

import numpy as np

import matplotlib.pyplot as plt

from .plotstyle import legend
from .values import block, finite, get, need, num, pm, signed_term, why

FIGURE_RADIUS_RP = 16.0  # Figs. 1 and 2 of the paper are at R = 16 r_p
DEFAULT_MAXIMA_WINDOW = (0.1, 3.0)  # [R] where analyze looks for the kinetic-pressure maximum


def kind(doc: dict) -> str:
    return "quasi-2D slab" if doc.get("dim") == 2 else "3D silo"


def horizontal(doc: dict) -> str:
    return "x" if doc.get("dim") == 2 else "r"


def pressure_unit(doc: dict) -> str:
    return block(doc, "units").get("pressure", "Pa")


def rp_of(doc: dict) -> float:
    return need(doc, "particle_radius", "")


def runs_labelled(doc: dict) -> List[Tuple[dict, str, tuple]]:
    """(run, 'R = n r_p', colour) by outlet radius; a run without an outlet radius cannot be placed
    and is left out (the report lists it)."""
    rp = rp_of(doc)
    runs = sorted((r for r in doc.get("runs", []) if finite(r.get("outlet_radius"))), key=lambda r: r["outlet_radius"])
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, max(len(runs), 1)))
    return [(run, f"R = {run['outlet_radius'] / rp:.0f} $r_p$", c) for run, c in zip(runs, colours)]


def no_data(ax, text: str, y: float = 0.5) -> None:
    """States in the panel what is missing, where the data would be."""
    wrapped = "\n".join(textwrap.fill(line, 44) for line in text.split("\n"))
    t = ax.text(0.5, y, wrapped, transform=ax.transAxes, ha="center", va="center", fontsize=7,
                bbox=dict(boxstyle="round", fc="white", ec="0.6", lw=0.5))
    t.set_in_layout(False)  # a note must not squeeze the axes


def _array(block, key) -> np.ndarray:
    v = block.get(key) if isinstance(block, dict) else None
    try:
        return np.full(0, np.nan) if v is None else np.asarray(v, dtype=float)
    except (TypeError, ValueError):  # not an array of numbers: treated as no data
        return np.full(0, np.nan)


def _any(a) -> bool:
    return a.size > 0 and bool(np.any(np.isfinite(a)))


def maps_run(doc: dict) -> Optional[dict]:
    """The run whose maps Figs. 1-2 show: the one nearest the paper's R = 16 r_p."""
    with_maps = [r for r in doc.get("runs", []) if isinstance(r.get("maps"), dict) and finite(r.get("outlet_radius"))]
    if not with_maps:
        return None
    rp = rp_of(doc)
    return min(with_maps, key=lambda r: abs(r["outlet_radius"] / rp - FIGURE_RADIUS_RP))


def map_scale(doc: dict) -> Tuple[float, str]:
    """Map coordinates in mm where the outlet region is under 10 cm across, else in m."""
    run = maps_run(doc)
    return (1e3, "mm") if run is not None and 4.0 * run["outlet_radius"] < 0.1 else (1.0, "m")


def map_panel(ax, doc: dict, key: str, label: str, cmap: str, title: str) -> bool:
    """A field on (r >= 0, z) mirrored to -r, over the outlet region |r| < 2R, z < 4R; False where
    there is no such field to draw."""
    run = maps_run(doc)
    s, unit = map_scale(doc)
    ax.set_xlabel(f"{horizontal(doc)} [{unit}]")
    ax.set_ylabel(f"z [{unit}]")
    ax.set_title(title)
    if run is None:
        no_data(ax, "no maps in analysis.json\n(analyze --maps-radius)")
        return False
    maps = run["maps"]
    r, z, f = _array(maps, "r"), _array(maps, "z"), _array(maps, key)
    if not (_any(f) and _any(r) and _any(z)) or f.shape != (r.size, z.size):
        no_data(ax, f"{key}: no data ({why(maps.get(key))})")
        return False
    x = np.concatenate([-r[:0:-1], r]) * s
    full = np.concatenate([f[:0:-1], f], axis=0)
    mesh = ax.pcolormesh(x, z * s, full.T, shading="auto", cmap=cmap, rasterized=True)
    ax.set_aspect("equal")
    ax.figure.colorbar(mesh, ax=ax, label=label, shrink=0.9, pad=0.02)
    R = run["outlet_radius"] * s
    ax.plot([-R, R], [0, 0], color="white", lw=2.5, solid_capstyle="butt")
    half = min(2.0 * R, float(np.nanmax(r)) * s)
    ax.set_xlim(-half, half)
    ax.set_ylim(0.0, min(4.0 * R, float(np.nanmax(z)) * s))
    return True


def maxima_and_dome(ax, doc: dict) -> None:
    """z_c(r) of the maps' run and that run's own parabola, over the kinetic-pressure map."""
    run = maps_run(doc)
    if run is None:
        return
    s, _ = map_scale(doc)
    R = run["outlet_radius"]
    zc = block(run, "z_c")
    r, z = _array(zc, "r"), _array(zc, "z")
    if _any(r) and r.shape == z.shape:
        ax.plot(np.concatenate([-r[::-1], r]) * s, np.concatenate([z[::-1], z]) * s, "o", ms=1.5, color="cyan",
                label="maxima $z_c$")
    dome = run.get("dome")
    h = horizontal(doc)
    if isinstance(dome, dict) and finite(dome.get("a"), dome.get("b")):
        x = np.linspace(-1.0, 1.0, 101) * setting(doc, "dome_x_max", 1.0)
        term = signed_term(dome["b"], f"\\,({h}/R)^2")
        ax.plot(x * R * s, R * s * (dome["a"] - dome["b"] * x**2), "-", color="white", lw=1.0,
                label=f"$z_c/R = {dome['a']:.2f}{term}$")
    elif dome is not None:
        no_data(ax, f"dome fit: not computed ({why(dome)})", y=0.85)
    legend(ax, loc="upper right", frameon=True, framealpha=0.85, edgecolor="none")


def setting(doc: dict, key: str, default: float) -> float:
    """A number of the analysis settings; ``default`` where it is null or absent."""
    v = num(block(doc, "settings").get(key))
    return v if math.isfinite(v) else default


def _band(ax, z, mean, err, colour, **kw) -> bool:
    """A profile with its ±1 standard-error band; False (nothing drawn) where the arrays disagree."""
    if z.shape != mean.shape:
        return False
    ax.plot(z, mean, color=colour, **kw)
    if err.shape == mean.shape and _any(err):
        ax.fill_between(z, mean - err, mean + err, color=colour, alpha=0.25, lw=0)
    return True


def contact_axial_panel(ax, doc: dict, title: str) -> None:
    """Contact pressure near the axis for every R, ±1 standard error shaded; dashed: the ramp fit."""
    pu = pressure_unit(doc)
    ax.set_xlabel("z [m]")
    ax.set_ylabel(f"contact pressure $-\\mathrm{{tr}}\\,\\sigma^c$ [{pu}]")
    ax.set_title(title)
    drawn = False
    for run, label, colour in runs_labelled(doc):
        axial = block(run, "axial")
        band = run.get("contact_pressure_band")
        z0, p0 = _array(axial, "z"), _array(axial, "contact_pressure")
        if isinstance(band, dict) and _any(_array(band, "mean")):
            if _any(p0):  # the r = 0 line holds ~2 grains per height: faint
                ax.plot(z0, p0, color=colour, alpha=0.3, lw=0.5)
            zb, pm = _array(band, "z"), _array(band, "mean")
            if _band(ax, zb, pm, _array(band, "error"), colour, label=label):
                _ramp(ax, block(run, "contact_pressure_gradient"), zb, pm, colour)
                drawn = True
        elif _any(p0):
            drawn = _band(ax, z0, p0, _array(axial, "contact_pressure_error"), colour, label=label) or drawn
    if not drawn:
        no_data(ax, "contact pressure: no data (contact stress not coarse-grained?)")
    legend(ax, loc="lower center")


def _ramp(ax, g: dict, zm, pm, colour) -> None:
    """The ramp-plateau fit p = a + G min(z, z_b) over its window (a from the mean profile)."""
    window = _array(g, "z_window")
    if not (finite(g.get("value"), g.get("break_z")) and window.size == 2 and np.all(np.isfinite(window))):
        return
    lo, hi = window
    sel = (zm >= lo) & (zm <= hi) & np.isfinite(pm)
    if not np.any(sel):
        return
    G, zb = g["value"], g["break_z"]
    a = float(np.mean(pm[sel] - G * np.minimum(zm[sel], zb)))
    zz = np.linspace(lo, hi, 200)
    ax.plot(zz, a + G * np.minimum(zz, zb), color=colour, ls="--", lw=0.7)


def kinetic_axial_panel(ax, doc: dict, title: str, inset: bool = True) -> None:
    """Kinetic pressure on the axis for every R, ±1 standard error shaded; inset: p_k / its
    outlet-region maximum against z/R (the collapse of Fig. 3b)."""
    pu = pressure_unit(doc)
    ax.set_xlabel("z [m] (r = 0)")
    ax.set_ylabel(f"kinetic pressure $-\\mathrm{{tr}}\\,\\sigma^k$ [{pu}]")
    ax.set_title(title)
    win = _array(block(doc, "settings"), "maxima_z_window_over_R")
    lo, hi = win if win.size == 2 and np.all(np.isfinite(win)) else DEFAULT_MAXIMA_WINDOW
    curves = []
    for run, label, colour in runs_labelled(doc):
        axial = block(run, "axial")
        z, p = _array(axial, "z"), _array(axial, "kinetic_pressure")
        if not _any(p) or not _band(ax, z, p, _array(axial, "kinetic_pressure_error"), colour, label=label):
            continue
        R = run["outlet_radius"]
        # Normalised by the maximum the analysis looks for (lo R <= z <= hi R): the grains falling
        # onto the free surface make a second, taller rise far from the outlet.
        near = (z >= lo * R) & (z <= hi * R) & np.isfinite(p)
        if np.any(near) and np.max(p[near]) > 0:
            curves.append((z / R, p / np.max(p[near]), colour))
    if not curves:
        no_data(ax, "kinetic pressure: no data")
        return
    if inset:
        ins = ax.inset_axes([0.33, 0.4, 0.5, 0.54])  # clear of the free-surface rise at the right
        for x, y, colour in curves:
            ins.plot(x, y, color=colour, lw=0.8)
        ins.set_xlim(0, 4)
        ins.set_ylim(0, 1.1)
        ins.set_xlabel("z/R [-]", fontsize=7, labelpad=1)
        ins.set_ylabel("$p_k/p_k^{max}$ [-]", fontsize=7, labelpad=1)
        ins.tick_params(labelsize=6, length=2, pad=1)


def maxima_panel(ax, doc: dict, title: str) -> None:
    """z_c/R against r/R for every R with the sweep's dome fit (Fig. 4)."""
    h = horizontal(doc)
    for run, label, colour in runs_labelled(doc):
        R = run["outlet_radius"]
        zc = block(run, "z_c")
        r, z, e = _array(zc, "r"), _array(zc, "z"), _array(zc, "error")
        if _any(z) and r.shape == z.shape:
            ax.errorbar(r / R, z / R, yerr=e / R if e.shape == z.shape else None, fmt="o", ms=2, elinewidth=0.6,
                        color=colour, label=label)
    dome = block(doc, "sweep").get("dome")
    if isinstance(dome, dict) and finite(dome.get("a"), dome.get("b")):
        x = np.linspace(0, setting(doc, "dome_x_max", 1.0), 100)
        ax.plot(x, dome["a"] - dome["b"] * x**2, "r-", lw=1.2,
                label=(f"fit $z_c/R = a - b\\,({h}/R)^2$:\n"
                       f"a = {pm(dome['a'], dome.get('a_error'))}, b = {pm(dome['b'], dome.get('b_error'))}"))
    else:
        no_data(ax, f"dome fit: not computed ({why(dome)})", y=0.9)
    ax.set_xlabel(f"{h}/R [-]")
    ax.set_ylabel("$z_c/R$ [-]")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_title(title)
    legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, columnspacing=1.0)


def gamma_text(block) -> str:
    if finite(get(block, "value")):
        return f"$\\gamma$ = {block['value']:.3f} ± {num(block.get('error')):.3f}"
    return "$\\gamma$ not computed"


def acceleration_panel(ax, doc: dict, title: str) -> None:
    """a_eff/g on the axis against h = z/R for every R, Heaviside of the free-fall arch shaded (Fig. 5)."""
    h_max = 4.0
    ax.fill_between([0, 1], [1, 1], 0, color="0.87", lw=0, label="free-fall arch $\\Theta(1-h)$")
    lows, highs, notes = [0.0], [1.0], []
    for run, label, colour in runs_labelled(doc):
        a = block(run, "acceleration")
        R = run["outlet_radius"]
        z, f, e = _array(a, "z"), _array(a, "a_over_g"), _array(a, "error")
        if not _any(f) or z.shape != f.shape:
            notes.append(f"{label}: no acceleration data")
            continue
        e = e if e.shape == f.shape else np.zeros_like(f)
        ax.errorbar(z / R, f, yerr=e, fmt="o-", ms=2, lw=0.6, elinewidth=0.5, color=colour,
                    label=f"{label}: {gamma_text(run.get('gamma'))}")
        inside = (z / R <= h_max) & np.isfinite(f)
        err = np.where(np.isfinite(e), e, 0.0)
        if np.any(inside):
            lows.append(float(np.min(f[inside] - err[inside])))
            highs.append(float(np.max(f[inside] + err[inside])))
    ax.axhline(0, color="k", lw=0.4)
    ax.set_xlim(0, h_max)
    pad = 0.05 * (max(highs) - min(lows))
    ax.set_ylim(min(lows) - pad, max(highs) + pad)  # the data shown, not points beyond h = 4
    ax.set_xlabel("h = z/R [-] (r = 0)")
    ax.set_ylabel("$a_{eff}/g$ [-] (downward)")
    g = block(block(doc, "sweep"), "gamma")
    mean = (f"mean $\\gamma$ = {g['mean']:.3f} ± {num(g.get('error')):.3f}" if finite(get(g, "mean"))
            else "mean $\\gamma$: not computed")  # why: in the report
    ax.set_title(f"{title}; {mean}")
    if notes:
        no_data(ax, "\n".join(notes), y=0.3)
    legend(ax, loc="upper right")


def flow_rate_panel(ax, doc: dict, title: str) -> None:
    """W against R with the Beverloo fit."""
    rp = rp_of(doc)
    labelled = runs_labelled(doc)
    R = np.asarray([run["outlet_radius"] for run, _, _ in labelled])
    W = np.asarray([get(run, "flow_rate", "value") for run, _, _ in labelled])
    We = np.asarray([get(run, "flow_rate", "error") for run, _, _ in labelled])
    if _any(W):
        ax.errorbar(R / rp, W, yerr=np.where(np.isfinite(We), We, 0.0), fmt="o", ms=3, color="k", label="measured")
    else:
        no_data(ax, "flow rate: not computed")
    bev = block(block(doc, "sweep"), "beverloo")
    rho_b, g = get(doc, "bulk_density", "value"), num(doc.get("gravity"))
    dim = doc.get("dim", 3)
    depth = num(doc.get("slab_gap")) if dim == 2 else 1.0
    if finite(bev.get("C"), bev.get("k"), rho_b, g, depth) and R.size:
        d = 2 * rp
        RR = np.linspace(max(bev["k"] * d / 2 * 1.01, 0.5 * R.min()), 1.1 * R.max(), 200)
        p = 1.5 if dim == 2 else 2.5
        curve = bev["C"] * rho_b * math.sqrt(g) * depth * np.clip(2 * RR - bev["k"] * d, 0, None) ** p
        ax.plot(RR / rp, curve, "r-", label=f"Beverloo: C = {bev['C']:.3f} ± {num(bev.get('C_error')):.3f},\n"
                                            f"k = {bev['k']:.2f} ± {num(bev.get('k_error')):.2f}")
    else:
        reason = why(bev) if not finite(bev.get("C"), bev.get("k")) else "ρ_b, g or the slab gap is null"
        no_data(ax, f"Beverloo fit: not computed ({reason})", y=0.8)
    form = "$W = C\\rho_b\\sqrt{g}\\,T(D-kd)^{3/2}$" if dim == 2 else "$W = C\\rho_b\\sqrt{g}(D-kd)^{5/2}$"
    ax.set_xlabel("outlet radius R [$r_p$]")
    ax.set_ylabel("mass flow rate W [kg/s]")
    ax.set_title(f"{title}: {form}")
    legend(ax, loc="upper left")


def outlet_velocity_panel(ax, doc: dict, title: str) -> None:
    """Measured v_c against sqrt(2 gamma g R) per run, the identity and ±10 % shaded."""
    points = []
    for run, label, colour in runs_labelled(doc):
        ov = block(run, "outlet_velocity")
        points.append((get(ov, "predicted"), get(ov, "predicted_error"), get(ov, "measured"), get(ov, "error"),
                       label, colour))
    shown = [p for p in points if finite(p[0], p[2])]
    top = 1.15 * max([max(p[0], p[2]) for p in shown], default=1.0)
    line = np.linspace(0, top, 10)
    ax.fill_between(line, 0.9 * line, 1.1 * line, color="0.9", lw=0, label="±10 %")
    ax.plot(line, line, "k--", lw=0.8, label="$v_c = \\sqrt{2\\gamma g R}$")
    for x, xe, y, ye, label, colour in shown:
        ax.errorbar(x, y, xerr=xe if math.isfinite(xe) else None, yerr=ye if math.isfinite(ye) else None, fmt="o",
                    ms=3, color=colour, label=label)
    lost = [p[4] for p in points if not finite(p[0], p[2])]
    if lost:
        no_data(ax, "not computed (γ or $v_c$ null): " + ", ".join(lost), y=0.15)
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_aspect("equal")
    ax.set_xlabel("$\\sqrt{2\\gamma g R}$ [m/s] (each run's $\\gamma$)")
    ax.set_ylabel("measured $|v_z|$ at the outlet [m/s]")
    gv = block(block(doc, "sweep"), "gamma_from_outlet_velocity")
    fit = (f"fit $v_c^2 = 2\\gamma gR$: $\\gamma$ = {gv['gamma']:.3f} ± {num(gv.get('error')):.3f}"
           if finite(get(gv, "gamma")) else "fit of $v_c^2 = 2\\gamma gR$: not computed")  # why: in the report
    ax.set_title(f"{title}\n{fit}")
    legend(ax, loc="upper left")
