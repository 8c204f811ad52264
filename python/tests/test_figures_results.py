"""The figures and report regenerated from the checked-in results/ JSON: 300 dpi at column width,
labelled axes with units, no empty legend, the Fig. 3 inset normalisation, Fig. 5's range, and
analysis files with nulls (issue 22, item 4)."""

import contextlib
import io
import json
import os
import re
import shutil
import subprocess

import pytest

from hourglass import figures, paths, readers
from hourglass.plotstyle import DOUBLE, DPI, LEGEND_PT, SINGLE

PIL = pytest.importorskip("PIL.Image")  # Debian's python3-matplotlib depends on python3-pil
RESULTS = os.path.join(os.path.dirname(__file__), "..", "..", "results")
UNITS = re.compile(r"\[[^\]]+\]")


@pytest.fixture(scope="module")
def copied(tmp_path_factory):
    """results/{3d,2d}/analysis.json in a temp dir (the report is written next to them)."""
    base = tmp_path_factory.mktemp("results")
    for dim in ("3d", "2d"):
        os.makedirs(base / dim)
        shutil.copy(os.path.join(RESULTS, dim, "analysis.json"), base / dim / "analysis.json")
    return base


@pytest.fixture(scope="module")
def docs(copied):
    return [readers.read_analysis(str(copied / d)) for d in ("3d", "2d")]


@pytest.fixture(scope="module")
def built(docs):
    """{file name: matplotlib figure} for every figure of both sweeps and the 3D|2D layouts."""
    import matplotlib.pyplot as plt

    skipped = {}
    with plt.rc_context({"figure.max_open_warning": 0}):
        out = dict(figures.build_all(docs, skipped=skipped))
    assert skipped == {}
    yield out
    plt.close("all")


def _all_axes(fig):
    for ax in fig.axes:
        yield ax
        yield from ax.child_axes  # insets


def test_every_figure_and_layout_is_built(built):
    for base, _, _, _ in figures.FIGURES.values():
        for suffix in ("", "_2d", "_3d2d"):
            assert base + suffix in built


def test_every_axis_has_a_label_with_units(built):
    for name, fig in built.items():
        for ax in _all_axes(fig):
            if ax.get_label() == "<colorbar>":
                labels = [ax.get_ylabel() or ax.get_xlabel()]
            else:
                labels = [ax.get_xlabel(), ax.get_ylabel()]
            for label in labels:
                assert UNITS.search(label), f"{name}: axis label {label!r} has no [unit]"


def test_no_empty_legend_and_legible_text(built):
    legends = 0
    for name, fig in built.items():
        for ax in _all_axes(fig):
            leg = ax.get_legend()
            if leg is not None:
                legends += 1
                texts = [t.get_text().strip() for t in leg.get_texts()]
                assert texts and all(texts), f"{name}: empty legend entry"
                assert all(t.get_fontsize() >= LEGEND_PT for t in leg.get_texts())
                # a range or a fit reads "0.28 + 0.21", never "0.28- -0.21"
                assert not any(re.search(r"[-−+]\s*[-−]\s*\d", t) for t in texts), texts
        for text in fig.findobj(lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text")):
            if text.get_text().strip() and text.get_visible():
                assert text.get_fontsize() >= 6, f"{name}: {text.get_text()!r} at {text.get_fontsize()} pt"
    assert legends >= 20


def test_fig3_inset_curves_peak_at_one(built):
    """Each curve is normalised by its maximum in the analysis's maxima window (0.1-3 R): the free
    surface's rise far above the outlet (z/R ~ 8.7 for the slab's R = 16 r_p) no longer sets the scale."""
    for name in ("fig3_axial_pressures", "fig3_axial_pressures_2d"):
        insets = [c for ax in built[name].axes for c in ax.child_axes]
        assert len(insets) == 1
        lines = insets[0].get_lines()
        assert len(lines) == 4
        for line in lines:
            x, y = line.get_xdata(), line.get_ydata()
            window = (x >= 0.1) & (x <= 3.0)
            assert y[window].max() == pytest.approx(1.0, abs=1e-12)


def test_fig5_range_spans_the_data_shown(built, docs):
    ax = built["fig5_acceleration"].axes[0]
    lo, hi = ax.get_ylim()
    assert -0.3 < lo < 0 and 1.0 < hi < 1.4  # the data for h <= 4 (the R = 10 r_p point at -1.04 lies beyond)
    assert ax.get_xlim() == (0.0, 4.0)


def test_fig3_has_error_bands(built):
    from matplotlib.collections import PolyCollection

    for name in ("fig3_axial_pressures", "fig3_axial_pressures_2d"):
        for ax in built[name].axes:
            bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
            assert len(bands) == 4, name  # one ±1 standard-error band per outlet radius


def test_written_files_300_dpi_column_width(copied):
    out = copied / "figs"
    written = figures.make_all(str(copied), str(out), only=["fig4", "fig5"])  # both widths; the rest alike
    files = [f for fs in written.values() for f in fs]
    pngs = [f for f in files if f.endswith(".png")]
    assert len(pngs) == 3 * 2
    for png in pngs:
        with PIL.open(png) as im:
            assert im.info["dpi"][0] == pytest.approx(DPI, abs=0.1)
            width = im.size[0] / DPI
        assert min(abs(width - SINGLE), abs(width - DOUBLE)) < 0.02, f"{png}: {width:.2f} in wide"
        with open(png[:-4] + ".pdf", "rb") as f:
            assert f.read(5) == b"%PDF-"


def _null_copy(src: str, dst: str) -> None:
    """results/3d/analysis.json with nulls where analyze writes them when a step fails."""
    with open(src, encoding="utf-8") as f:
        d = json.load(f)
    r = d["runs"]
    r[0]["gamma"].update(value=None, error=None, failure="integrate_gamma: 2 bins above noise; at least 3 are needed")
    r[0]["acceleration"]["a_over_g"] = [None] * len(r[0]["acceleration"]["a_over_g"])
    r[1]["flow_rate"]["value"] = None
    r[2]["outlet_velocity"]["measured"] = None
    r[3]["kinetic_pressure_maximum"]["z_over_R"] = None
    r[3]["maps"]["kinetic_pressure"] = [[None] * len(row) for row in r[3]["maps"]["kinetic_pressure"]]
    d["sweep"]["gamma"].update(mean=None, error=None, reduced_chi2=None)
    d["sweep"]["dome"] = {"failure": "fit_dome: 2 maxima within r/R <= 1; the dome fit needs at least 3"}
    d["sweep"]["beverloo"]["C"] = None
    d["bulk_density"]["value"] = None
    d["settings"]["cg_width"] = None
    os.makedirs(os.path.dirname(dst))
    with open(dst, "w", encoding="utf-8") as f:
        json.dump(d, f)


def _all_null_copy(src: str, dst: str) -> None:
    """Every number null but the three a figure needs to place anything."""
    keep = {"particle_radius", "outlet_radius", "dim", "version"}

    def walk(n):
        if isinstance(n, dict):
            return {k: (v if k in keep else walk(v)) for k, v in n.items()}
        if isinstance(n, list):
            return [walk(v) for v in n]
        return None if isinstance(n, (int, float)) and not isinstance(n, bool) else n

    with open(src, encoding="utf-8") as f:
        d = walk(json.load(f))
    os.makedirs(os.path.dirname(dst))
    with open(dst, "w", encoding="utf-8") as f:
        json.dump(d, f)


def _run_figures(directory):
    """``hourglass figures DIR`` as the command runs it (in this process: the import is the slow part)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = figures.main([str(directory)])
    return subprocess.CompletedProcess([], rc, "", err.getvalue())


def test_nulls_give_figures_and_a_report_that_says_what_is_missing(tmp_path):
    _null_copy(os.path.join(RESULTS, "3d", "analysis.json"), str(tmp_path / "3d" / "analysis.json"))
    out = _run_figures(tmp_path)
    assert out.returncode == 0, out.stderr
    assert len([f for f in os.listdir(tmp_path / "figures") if f.endswith(".png")]) == len(figures.FIGURES)
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    summary = text[text.index("## Summary"):text.index("## Not computed")]
    assert "| γ = ∫ a/g dh, mean over R | not computed |" in summary
    missing = text[text.index("## Not computed"):text.index("## 3D cylinder")]
    for expected in ("R = 6 r_p, γ: not computed (integrate_gamma: 2 bins above noise",
                     "R = 6 r_p, acceleration profile a/g: no data",
                     "R = 7 r_p, flow rate W: not computed (null in analysis.json)",
                     "R = 8 r_p, measured v_c: not computed",
                     "R = 10 r_p, z_c(0)/R: not computed",
                     "R = 10 r_p, map of kinetic_pressure: no data",
                     "sweep, γ (mean over R): not computed",
                     "sweep, dome fit a, b: not computed (fit_dome: 2 maxima",
                     "sweep, Beverloo C, k: not computed",
                     "sweep, bulk density ρ_b: not computed"):
        assert expected in missing, expected
    # the figure says it too
    skipped = {}
    doc = readers.read_analysis(str(tmp_path / "3d"))
    fig5 = dict(figures.build_all([doc], only=["fig5"], skipped=skipped))["fig5_acceleration"]
    texts = [t.get_text() for t in fig5.findobj(lambda a: hasattr(a, "get_text"))]
    assert any("mean $\\gamma$: not computed" in t for t in texts)
    assert any("R = 6 $r_p$: no acceleration data" in t for t in texts)
    assert skipped == {}


def test_every_number_null_still_draws_and_reports(tmp_path):
    _all_null_copy(os.path.join(RESULTS, "3d", "analysis.json"), str(tmp_path / "3d" / "analysis.json"))
    out = _run_figures(tmp_path)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    assert len([f for f in os.listdir(tmp_path / "figures") if f.endswith(".png")]) == len(figures.FIGURES)
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert text.count("not computed") >= 30


def test_null_particle_radius_skips_figures_with_the_reason(tmp_path):
    src = os.path.join(RESULTS, "3d", "analysis.json")
    with open(src, encoding="utf-8") as f:
        d = json.load(f)
    d["particle_radius"] = None
    os.makedirs(tmp_path / "3d")
    (tmp_path / "3d" / "analysis.json").write_text(json.dumps(d), encoding="utf-8")
    out = _run_figures(tmp_path)
    assert out.returncode == 0, out.stderr
    assert "fig5_acceleration not drawn: particle_radius is null" in out.stderr
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "figure fig5_acceleration: not drawn (particle_radius is null" in text


def test_checked_in_results_name_no_machine_path():
    """results/ and bench/peer_results/ (every text file) name no folder of the machine that made them."""
    bad = re.compile(r"(?<![\w.])/(?:work|home|tmp|root|usr/local|scratch|data|mnt)/")
    peer = os.path.join(os.path.dirname(__file__), "..", "..", "bench", "peer_results")
    checked = 0
    for top in (RESULTS, peer):
        for folder, _, names in os.walk(top):
            for name in names:
                if name.endswith((".md", ".json", ".toml", ".txt", ".csv", ".log", ".sh", ".py", ".stl")):
                    with open(os.path.join(folder, name), encoding="utf-8") as f:
                        text = f.read()
                    m = bad.search(text)
                    assert not m, f"{os.path.join(folder, name)}: {text[max(0, m.start() - 60):m.end() + 60]!r}"
                    checked += 1
    assert checked > 100  # both folders were read


def test_paths_made_relative_to_the_sweep_folder():
    doc = {"runs": [{"path": "/data/x/runs/3d/R06"}, {"path": "/data/x/runs/3d/R08"}]}
    origin = paths.sweep_origin(doc)
    assert origin == "/data/x/runs/3d"
    text = ('# hourglass run: /data/x/examples/reduced.toml with overrides --set initial.state=/data/x/runs/3d/fill/'
            'checkpoint.h5\\nstate = \'/data/x/runs/3d/fill/checkpoint.h5\'\\nunits = "N/m/m"')
    new, n = paths.relativize(text, origin)
    assert n == 3
    assert "../../examples/reduced.toml" in new and "initial.state=fill/checkpoint.h5" in new
    assert "state = 'fill/checkpoint.h5'" in new and '"N/m/m"' in new
    assert paths.relativize(new, origin) == (new, 0)
