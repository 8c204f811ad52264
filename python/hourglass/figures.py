"""The paper's figures (Rubio-Largo et al., PRL 114, 238002) from ``analysis.json`` files.

    python3 -m hourglass.figures DIR [--out FIGDIR] [--only fig1,...] [--no-report]

DIR holds ``analysis.json`` or subdirectories that do (e.g. ``results/3d``, ``results/2d``). Each
figure is a 300-dpi PNG beside a vector PDF at its printed size (one column 3.4 in, two columns
7 in). Per sweep: NAME (3D) or NAME_2d (slab); with one 3D and one 2D sweep also NAME_3d2d, the
paper's side-by-side layout (3D left, 2D right). A figure that cannot be drawn (no maps, a null
particle radius) is skipped with the reason on stderr and in the report.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Callable, Dict, List, Optional

from . import figure_panels as P
from .plotstyle import DOUBLE, SINGLE, figure, save, styled
from .readers import ReadError, find_analyses, read_analysis
from .values import MissingData, block, num


def _need_maps(*docs):
    for doc in docs:
        if P.maps_run(doc) is None:
            raise MissingData(f"{P.kind(doc)}: no maps in analysis.json (run analyze with --maps-radius)")


def _maps_title(doc: dict) -> str:
    run = P.maps_run(doc)
    rp = P.rp_of(doc)
    w = num(block(doc, "settings").get("cg_width")) / rp
    kernel = str(block(doc, "settings").get("cg_kernel", "gaussian")).capitalize()
    cg = f"{kernel} CG w = {w:.2g} $r_p$" if math.isfinite(w) else "CG width not recorded"
    return f"{P.kind(doc)}, R = {run['outlet_radius'] / rp:.0f} $r_p$, {cg}"


def _fig1_column(axes, doc, letters):
    P.map_panel(axes[0], doc, "velocity_z", "$v_z$ [m/s]", "viridis", f"({letters[0]}) vertical velocity")
    frac = block(doc, "units").get("solid_fraction", "volume fraction")
    P.map_panel(axes[1], doc, "solid_fraction", f"$\\phi$ [-] ({frac})", "magma", f"({letters[1]}) solid fraction")


def _fig2_column(axes, doc, letters):
    pu = P.pressure_unit(doc)
    P.map_panel(axes[0], doc, "contact_pressure", f"$-\\mathrm{{tr}}\\,\\sigma^c$ [{pu}]", "cividis",
                f"({letters[0]}) contact pressure")
    if P.map_panel(axes[1], doc, "kinetic_pressure", f"$-\\mathrm{{tr}}\\,\\sigma^k$ [{pu}]", "inferno",
                   f"({letters[1]}) kinetic pressure"):
        P.maxima_and_dome(axes[1], doc)


def _fig3_column(axes, doc, letters):
    P.contact_axial_panel(axes[0], doc, f"({letters[0]}) contact pressure, r ≤ 2 $r_p$")
    P.kinetic_axial_panel(axes[1], doc, f"({letters[1]}) kinetic pressure, r = 0")


# --- one sweep -------------------------------------------------------------------------------


@styled
def figure_1(doc: dict):
    _need_maps(doc)
    fig, ax = figure(DOUBLE, 3.3, 1, 2)
    _fig1_column(ax[0], doc, "ab")
    fig.suptitle(_maps_title(doc))
    return fig


@styled
def figure_2(doc: dict):
    _need_maps(doc)
    fig, ax = figure(DOUBLE, 3.3, 1, 2)
    _fig2_column(ax[0], doc, "ab")
    fig.suptitle(_maps_title(doc))
    return fig


@styled
def figure_3(doc: dict):
    fig, ax = figure(DOUBLE, 2.8, 1, 2)
    _fig3_column(ax[0], doc, "ab")
    fig.suptitle(f"{P.kind(doc)}: axial profiles, ±1 standard error shaded")
    return fig


@styled
def figure_4(doc: dict):
    fig, ax = figure(SINGLE, 3.2)
    P.maxima_panel(ax[0, 0], doc, P.kind(doc))
    return fig


@styled
def figure_5(doc: dict):
    fig, ax = figure(SINGLE, 2.8)
    P.acceleration_panel(ax[0, 0], doc, P.kind(doc))
    return fig


@styled
def figure_flow_rate(doc: dict):
    fig, ax = figure(SINGLE, 2.7)
    P.flow_rate_panel(ax[0, 0], doc, P.kind(doc))
    return fig


@styled
def figure_outlet_velocity(doc: dict):
    fig, ax = figure(SINGLE, 3.5)
    P.outlet_velocity_panel(ax[0, 0], doc, P.kind(doc))
    return fig


# --- 3D | 2D side by side ----------------------------------------------------------------------


def _columns(rows: int, height: float, draw: Callable, d3: dict, d2: dict, letters=("ab", "cd")):
    fig, ax = figure(DOUBLE, height, rows, 2)
    for col, (doc, ls) in enumerate(zip((d3, d2), letters)):
        draw(ax[:, col], doc, ls)
    return fig


def _titled(draw):
    """A single-panel drawer as a column drawer: '(a) 3D silo' over the panel."""
    return lambda axes, doc, ls: draw(axes[0], doc, f"({ls[0]}) {P.kind(doc)}")


@styled
def combined_1(d3, d2):
    _need_maps(d3, d2)
    fig = _columns(2, 6.2, _fig1_column, d3, d2)
    fig.suptitle(f"left: {_maps_title(d3)}; right: {_maps_title(d2)}", fontsize=7)
    return fig


@styled
def combined_2(d3, d2):
    _need_maps(d3, d2)
    fig = _columns(2, 6.2, _fig2_column, d3, d2)
    fig.suptitle(f"left: {_maps_title(d3)}; right: {_maps_title(d2)}", fontsize=7)
    return fig


@styled
def combined_3(d3, d2):
    fig = _columns(2, 5.2, _fig3_column, d3, d2)
    fig.suptitle("axial profiles, ±1 standard error shaded: 3D silo (left), quasi-2D slab (right)")
    return fig


@styled
def combined_4(d3, d2):
    return _columns(1, 3.3, _titled(P.maxima_panel), d3, d2, ("a", "b"))


@styled
def combined_5(d3, d2):
    return _columns(1, 2.9, _titled(P.acceleration_panel), d3, d2, ("a", "b"))


@styled
def combined_flow_rate(d3, d2):
    return _columns(1, 2.7, _titled(P.flow_rate_panel), d3, d2, ("a", "b"))


@styled
def combined_outlet_velocity(d3, d2):
    return _columns(1, 3.7, _titled(P.outlet_velocity_panel), d3, d2, ("a", "b"))


# name for --only: (file name, one-sweep builder, 3D|2D builder, caption for the report)
FIGURES = {
    "fig1": ("fig1_velocity_solid_fraction", figure_1, combined_1,
             "Fig. 1: vertical velocity and solid fraction near the outlet (run nearest R = 16 r_p)."),
    "fig2": ("fig2_pressure_maps", figure_2, combined_2,
             "Fig. 2: contact and kinetic pressure maps; dots: maxima z_c(r), line: that run's parabola."),
    "fig3": ("fig3_axial_pressures", figure_3, combined_3,
             "Fig. 3: axial contact pressure (band r ≤ 2 r_p; faint: r = 0; dashed: ramp-plateau fit) and kinetic "
             "pressure (r = 0), ±1 standard error shaded; inset: p_k over its maximum within the analysis's "
             "maxima window, against z/R."),
    "fig4": ("fig4_maxima_dome", figure_4, combined_4,
             "Fig. 4: height of the kinetic-pressure maximum z_c/R against r/R, with the sweep's dome fit."),
    "fig5": ("fig5_acceleration", figure_5, combined_5,
             "Fig. 5: effective acceleration a_eff/g on the axis against h = z/R; shaded: the free-fall arch."),
    "flow_rate": ("flow_rate_beverloo", figure_flow_rate, combined_flow_rate,
                  "Mass flow rate against R with the Beverloo fit."),
    "outlet_velocity": ("outlet_velocity", figure_outlet_velocity, combined_outlet_velocity,
                        "Measured outlet velocity against √(2γgR), each run's own γ; shaded ±10 %."),
}


def suffix(doc: dict) -> str:
    return "_2d" if doc.get("dim") == 2 else ""


def _names(only: Optional[List[str]]) -> List[str]:
    unknown = [n for n in only or [] if n not in FIGURES]
    if unknown:
        raise RuntimeError(f"unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURES)}")
    return list(only or FIGURES)


def build_all(docs: List[dict], only: Optional[List[str]] = None, skipped: Optional[Dict[str, str]] = None):
    """(file name, figure) for every figure of every document, then the 3D|2D pairs where there is
    exactly one 3D and one 2D sweep. A figure that cannot be drawn goes into ``skipped``
    (file name -> reason) instead."""
    names = _names(only)
    skipped = {} if skipped is None else skipped

    def attempt(name, build, *args):
        try:
            fig = build(*args)
        except MissingData as e:
            skipped[name] = str(e)
            return
        yield name, fig

    d3 = [d for d in docs if d.get("dim") != 2]
    d2 = [d for d in docs if d.get("dim") == 2]
    for doc in docs:
        for n in names:
            base, one, _, _ = FIGURES[n]
            yield from attempt(base + suffix(doc), one, doc)
    if len(d3) == 1 and len(d2) == 1:
        for n in names:
            base, _, both, _ = FIGURES[n]
            yield from attempt(base + "_3d2d", both, d3[0], d2[0])


def make_all(directory: str, out_dir: Optional[str] = None, only: Optional[List[str]] = None,
             skipped: Optional[Dict[str, str]] = None) -> Dict[str, List[str]]:
    """Every figure (or those named in ``only``, keys of FIGURES) for every analysis.json under
    ``directory``; returns {analysis path or '3d|2d': files written}."""
    names = _names(only)
    analyses = find_analyses(directory)
    if not analyses:
        raise FileNotFoundError(f"{directory}: no analysis.json here or in its subdirectories (run 'hourglass analyze' first)")
    out_dir = out_dir or os.path.join(directory, "figures")
    os.makedirs(out_dir, exist_ok=True)
    docs = [read_analysis(p) for p in analyses]
    by_name = {}
    for path, doc in zip(analyses, docs):
        for n in names:
            by_name[FIGURES[n][0] + suffix(doc)] = path
    written: Dict[str, List[str]] = {p: [] for p in analyses}
    for name, fig in build_all(docs, names, skipped):
        written.setdefault(by_name.get(name, "3d|2d"), []).extend(save(fig, out_dir, name))
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="hourglass figures", description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", help="results directory holding analysis.json (or subdirectories that do)")
    parser.add_argument("--out", help="where the figures go (default DIR/figures)")
    parser.add_argument("--no-report", action="store_true", help="skip DIR/report.md and DIR/configs.md")
    parser.add_argument("--only", help=f"comma-separated subset of: {', '.join(FIGURES)}")
    args = parser.parse_args(argv)
    skipped: Dict[str, str] = {}
    try:
        written = make_all(args.directory, args.out, args.only.split(",") if args.only else None, skipped)
    except (FileNotFoundError, RuntimeError, ReadError) as e:
        print(f"hourglass figures: error: {e}", file=sys.stderr)
        return 2
    for path, files in written.items():
        print(f"{path}: {len(files)} files")
    for name, reason in skipped.items():
        print(f"hourglass figures: warning: {name} not drawn: {reason}", file=sys.stderr)
    if not args.no_report:
        from .report import write_report

        report = write_report(args.directory, args.out or os.path.join(args.directory, "figures"), skipped)
        print(f"report: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
