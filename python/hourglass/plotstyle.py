"""The figures' common look: journal column widths, fonts sized for the printed page, and the files
(a 300-dpi PNG beside a vector PDF).

Sizes are those of the final page (PRL: one column 3.4 in, two columns 7.0 in), so the 8 pt labels
and 7 pt legends stay 8 and 7 pt when printed.
"""

from __future__ import annotations

import functools
import os
from typing import List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SINGLE = 3.4  # [in] one column
DOUBLE = 7.0  # [in] two columns
DPI = 300  # PNG resolution at the final size
LEGEND_PT = 7

RC = {
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "figure.titlesize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": LEGEND_PT,
    "legend.frameon": False,
    "legend.handlelength": 1.6,
    "legend.borderaxespad": 0.3,
    "lines.linewidth": 1.0,
    "lines.markersize": 3.0,
    "errorbar.capsize": 1.5,
    "axes.linewidth": 0.6,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.major.size": 2.5,
    "ytick.major.size": 2.5,
    "savefig.dpi": DPI,
    "pdf.fonttype": 42,  # TrueType in the PDF: text stays text for journals' checkers
}


def styled(builder):
    """Runs a figure builder under the common style (rc parameters are read when artists are made)."""

    @functools.wraps(builder)
    def wrapper(*args, **kwargs):
        with plt.rc_context(RC):
            return builder(*args, **kwargs)

    return wrapper


def figure(width: float, height: float, rows: int = 1, cols: int = 1, **kwargs):
    """A figure of the final printed size (inches) with a constrained layout; axes as a 2D array."""
    return plt.subplots(rows, cols, figsize=(width, height), squeeze=False, layout="constrained", **kwargs)


def legend(ax, **kwargs):
    """A legend only where something is labelled (an empty legend box says nothing)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, **kwargs)


def save(fig, out_dir: str, name: str) -> List[str]:
    """NAME.png (300 dpi) and NAME.pdf (vector; no creation date, so reruns give the same file)."""
    paths = []
    with plt.rc_context(RC):
        for ext, meta in (("png", {"Software": None}), ("pdf", {"CreationDate": None})):
            path = os.path.join(out_dir, f"{name}.{ext}")
            fig.savefig(path + ".tmp", format=ext, dpi=DPI, metadata=meta)
            os.replace(path + ".tmp", path)
            paths.append(path)
    plt.close(fig)
    return paths
