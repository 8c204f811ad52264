"""hourglass: Python layer of the silo-discharge toolkit.

Readers for every output of ``hourglass run``/``analyze``/``cg`` (:mod:`hourglass.readers`), the
figure scripts (:mod:`hourglass.figures`), the Markdown report (:mod:`hourglass.report`) and, when
the compiled module is importable, the C++ analysis and coarse-graining functions on numpy arrays
(``hourglass.core``, i.e. ``hourglass._core``; ``hourglass.CoarseGrainer`` and
``hourglass.coarse_grain`` for short).

SI units throughout. One array layout for every field on a grid: indexed in the grid's axis order,
components last (``field[i_r, i_z]``, ``field[i_x, i_y, i_z]``), as
``numpy.meshgrid(..., indexing="ij")``. Install with ``pip install --no-build-isolation .`` from
the repository (docs/python.md).
"""

import pkgutil as _pkgutil

# The compiled module may sit in a build tree's copy of this package (build/python/hourglass) while
# the sources come from python/hourglass: search every copy on sys.path for submodules.
__path__ = _pkgutil.extend_path(__path__, __name__)

from .readers import (  # noqa: F401
    list_snapshots,
    read_analysis,
    read_archive,
    read_cg_fields,
    read_discharge,
    read_run_info,
    read_snapshot,
    read_tracking_csv,
)

try:  # the compiled part is optional: figures and report work from JSON alone
    from . import _core as core  # noqa: F401
except ImportError:  # pragma: no cover - depends on the build
    core = None

if core is not None:
    CoarseGrainer = core.CoarseGrainer
    coarse_grain = core.coarse_grain

try:  # written by CMake (and so by pip install) from the project version in CMakeLists.txt
    from ._version import __version__
except ImportError:  # pragma: no cover - a source tree that was never built
    __version__ = "unknown"

__all__ = [
    "__version__",
    "core",
    "list_snapshots",
    "read_analysis",
    "read_archive",
    "read_cg_fields",
    "read_discharge",
    "read_run_info",
    "read_snapshot",
    "read_tracking_csv",
]
if core is not None:
    __all__ += ["CoarseGrainer", "coarse_grain"]
