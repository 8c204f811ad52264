"""Readers for hourglass outputs, returning numpy arrays and plain dicts (SI units throughout).

A run directory (``hourglass run CONFIG --out DIR``) holds ``config.toml``, ``run_info.json``,
``discharge.csv``, ``snapshots/snap_<step>.h5`` and ``checkpoint.h5``; a sweep directory holds one
run directory per outlet radius and, after ``hourglass analyze``, ``analysis.json``.
"""

from __future__ import annotations

import csv
import gzip
import json
import os
import re
from typing import Dict, List, Optional

import numpy as np

DISCHARGE_COLUMNS = (
    "time",
    "step",
    "discharged_mass",
    "discharged_count",
    "column_height",
    "kinetic_energy",
    "contacts",
)


class ReadError(RuntimeError):
    """A missing or malformed hourglass output; the message names the file (and line)."""


def read_run_info(run_dir: str) -> dict:
    """``DIR/run_info.json`` as a dict (geometry, particle and silo sizes, dt, times, seed)."""
    path = os.path.join(run_dir, "run_info.json") if os.path.isdir(run_dir) else run_dir
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise ReadError(f"{path}: cannot read run info ({e.strerror})") from e
    except json.JSONDecodeError as e:
        raise ReadError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from e


def read_discharge(path: str) -> Dict[str, np.ndarray]:
    """Columns of ``discharge.csv`` (or of ``DIR/discharge.csv``) as float arrays, by name."""
    if os.path.isdir(path):
        path = os.path.join(path, "discharge.csv")
    try:
        f = open(path, encoding="utf-8", newline="")
    except OSError as e:
        raise ReadError(f"{path}: cannot read the discharge log ({e.strerror})") from e
    with f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    if not rows:
        raise ReadError(f"{path}: empty discharge log (no header line)")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in DISCHARGE_COLUMNS if c not in header]
    if missing:
        raise ReadError(f"{path}: line 1: the header lacks the column(s) {', '.join(missing)}")
    data = np.empty((len(rows) - 1, len(header)))
    for n, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ReadError(f"{path}: line {n + 2}: {len(row)} fields, the header has {len(header)}")
        try:
            data[n] = [float(c) for c in row]
        except ValueError as e:
            raise ReadError(f"{path}: line {n + 2}: {e}") from e
    return {name: data[:, k].copy() for k, name in enumerate(header)}


_SNAP = re.compile(r"snap_(\d{12})\.h5$")


def list_snapshots(run_dir: str) -> List[str]:
    """Snapshot files of a run directory in step order."""
    folder = os.path.join(run_dir, "snapshots")
    if not os.path.isdir(folder):
        return []
    names = sorted(n for n in os.listdir(folder) if _SNAP.search(n))
    return [os.path.join(folder, n) for n in names]


def read_snapshot(path: str, contacts: bool = True) -> dict:
    """One snapshot file (H5MD layout of io/snapshot_file.hpp).

    Returns ``time`` [s], ``step``, ``id`` (N,) int64, ``position`` [m], ``velocity`` [m/s],
    ``angular_velocity`` [1/s] (N, 3), ``radius`` [m], ``mass`` [kg] (N,), ``dim`` (2 or 3), and,
    when present and asked for, ``pair_contacts`` (``i``, ``j`` (M,) ids, ``force`` (M, 3) [N] on
    i from j, ``branch`` (M, 3) [m] = r_i - r_j) and ``wall_contacts`` (``id`` (K,), ``wall`` (K,)
    index, ``force`` (K, 3) [N] on the particle, ``point`` (K, 3) [m] on the wall). The dict is
    what ``hourglass.CoarseGrainer.add`` takes.

    Every dataset that carries a ``crc32c`` attribute (all of ours do) is verified against it, as
    the C++ reader does: a damaged file raises :class:`ReadError` ("checksum mismatch") instead of
    returning altered numbers. Files of other H5MD writers, without checksums, are read as they are.
    """
    import h5py  # imported here so JSON-only users need no HDF5

    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ReadError(f"{path}: cannot open snapshot ({e})") from e
    try:
        with f:
            read: set = set()
            out = _snapshot_contents(f, path, contacts, read)
            _verify_rest(f, path, read, contacts)
            return out
    except ReadError:
        raise
    except Exception as e:  # HDF5 reports damaged metadata in many ways: all of them are a bad file
        raise ReadError(f"{path}: cannot read snapshot ({type(e).__name__}: {e})") from e


def _verify_rest(f, path: str, read: set, contacts: bool) -> None:
    """Verifies the datasets not returned (the box, ...): a damaged file is refused as a whole."""
    import h5py

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and "/" + name not in read and (contacts or not name.startswith("contacts/")):
            _checked(obj, path)

    f.visititems(visit)


def _checked(ds, path: str, read: Optional[set] = None) -> np.ndarray:
    """A dataset's values, verified against its ``crc32c`` attribute when it has one."""
    if read is not None:
        read.add(ds.name)
    data = np.ascontiguousarray(ds[()])
    if "crc32c" in ds.attrs:
        want = int(np.asarray(ds.attrs["crc32c"]).reshape(-1)[0])
        got = crc32c(data)
        if got != want:
            raise ReadError(
                f"{path}: checksum mismatch in dataset '{ds.name}' (stored crc32c {want:08x}, computed {got:08x}): "
                "the file is corrupt"
            )
    return data


def _snapshot_contents(f, path: str, contacts: bool, read: set) -> dict:
    out: dict = {}

    def checked(ds):
        return _checked(ds, path, read)

    try:
        group = f["particles/all"]
        for name in ("position", "velocity", "angular_velocity"):
            if name in group:
                out[name] = np.asarray(checked(group[name]["value"])[0], dtype=float).reshape(-1, 3)
        for name in ("id", "radius", "mass"):
            out[name] = np.asarray(checked(group[name]["value"])[0]).reshape(-1)
        out["id"] = out["id"].astype(np.int64)
        out["time"] = float(checked(group["position"]["time"]).reshape(-1)[0])
        out["step"] = int(checked(group["position"]["step"]).reshape(-1)[0])
    except KeyError as e:
        raise ReadError(f"{path}: missing dataset {e}") from e
    n = out["id"].shape[0]
    for name in ("position", "velocity", "angular_velocity", "radius", "mass"):
        if name in out and out[name].shape[0] != n:
            raise ReadError(f"{path}: '{name}' has {out[name].shape[0]} rows for {n} particle ids")
    if "parameters" in f:
        attrs = f["parameters"].attrs
        out["dim"] = int(np.asarray(attrs["dim"]).reshape(-1)[0]) if "dim" in attrs else 3
        if out["dim"] not in (2, 3):
            raise ReadError(f"{path}: /parameters dim = {out['dim']}, not 2 or 3")
    if contacts and "contacts" in f:
        c = f["contacts"]
        if "pair" in c:
            p = c["pair"]
            out["pair_contacts"] = {
                "i": checked(p["i"]).astype(np.int64),
                "j": checked(p["j"]).astype(np.int64),
                "force": checked(p["force"]).astype(float).reshape(-1, 3),
                "branch": checked(p["branch"]).astype(float).reshape(-1, 3),
            }
        if "wall" in c:
            w = c["wall"]
            out["wall_contacts"] = {
                "id": checked(w["id"]).astype(np.int64),
                "wall": checked(w["wall"]).astype(np.int32),
                "force": checked(w["force"]).astype(float).reshape(-1, 3),
                "point": checked(w["point"]).astype(float).reshape(-1, 3),
            }
        for kind, arrays in (("pair_contacts", ("i", "j", "force", "branch")), ("wall_contacts", ("id", "wall", "force", "point"))):
            if kind in out:
                rows = {name: out[kind][name].shape[0] for name in arrays}
                if len(set(rows.values())) > 1:
                    raise ReadError(f"{path}: {kind} arrays differ in length ({rows})")
    return out


_CRC32C_TABLE: List[int] = []


def crc32c(data) -> int:
    """CRC-32C (Castagnoli) of a buffer's bytes (a C-contiguous numpy array or bytes): the
    ``crc32c`` attribute of every numeric dataset in our HDF5 files. Uses the compiled module when
    it is there; otherwise a table-driven loop in Python (correct, about a megabyte per second)."""
    try:
        from . import _core
    except ImportError:  # pragma: no cover - depends on the build
        return _crc32c_python(data)
    return int(_core.crc32c(data))


def _crc32c_python(data) -> int:
    if not _CRC32C_TABLE:
        for n in range(256):
            c = n
            for _ in range(8):
                c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
            _CRC32C_TABLE.append(c)
    c = 0xFFFFFFFF
    for byte in memoryview(data).cast("B"):
        c = _CRC32C_TABLE[(c ^ byte) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def read_cg_fields(path: str) -> dict:
    """A field file of ``hourglass cg`` (cg/output.hpp layout).

    Returns ``attributes`` (every CG parameter), ``axes`` ({name: coordinates [m]} of the regular
    axes, e.g. ``r``, ``z``, or ``points`` (n, 3); also ``paraview_x/y/z``), and ``fields``:
    {name: {"mean", "stderr", "unit", "components"}} with arrays in the package's one layout,
    the grid's axis order with components last, as ``hourglass.CoarseGrainer`` returns them:
    cartesian (nx, ny, nz[, c]), axisymmetric (nr, nz[, c]), planar (nx, nz[, c]) or
    (nx, ny[, c]), points (n[, c]). (The file itself stores (n2, n1, n0[, c]) with singleton axes,
    for ParaView: axisymmetric (nz, 1, nr).)
    """
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ReadError(f"{path}: cannot open field file ({e})") from e
    with f:
        if "fields" not in f or "grid" not in f:
            raise ReadError(f"{path}: not a coarse-graining field file (no /fields or /grid group)")
        out = {"attributes": {k: _attr(v) for k, v in f.attrs.items()}, "axes": {}, "fields": {}}
        kind = out["attributes"].get("grid_kind")
        if kind not in ("cartesian", "axisymmetric", "planar", "points"):
            raise ReadError(f"{path}: attribute 'grid_kind' is {kind!r}, not cartesian, axisymmetric, planar or points")
        plane = out["attributes"].get("plane", "xz")
        for name, ds in f["grid"].items():
            out["axes"][name] = np.asarray(ds)
        for name, ds in f["fields"].items():
            if name.endswith("_stderr"):
                continue
            entry = {"mean": _axis_order(np.asarray(ds), kind, plane), "unit": _attr(ds.attrs.get("unit", "")),
                     "components": _attr(ds.attrs.get("components", ""))}
            if name + "_stderr" in f["fields"]:
                entry["stderr"] = _axis_order(np.asarray(f["fields"][name + "_stderr"]), kind, plane)
            out["fields"][name] = entry
    return out


def _axis_order(stored: np.ndarray, kind: str, plane: str) -> np.ndarray:
    """A field as stored, (n2, n1, n0[, c]), in the grid's axis order without singleton axes."""
    if kind == "points":
        return stored
    a = np.moveaxis(stored, [0, 1, 2], [2, 1, 0])  # (n0, n1, n2[, c])
    if kind == "axisymmetric" or (kind == "planar" and plane == "xz"):
        a = a[:, 0, :]  # (r or x, z)
    elif kind == "planar":
        a = a[:, :, 0]  # (x, y)
    return np.ascontiguousarray(a)


def _attr(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.dtype.kind in "SO":
        return [v.decode() if isinstance(v, bytes) else str(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_archive(path: str) -> Dict[str, object]:
    """An hourglass archive (io/archive.hpp), e.g. ``DIR/checkpoint.h5``: {name: value} with
    arrays as numpy arrays, scalars as Python numbers and strings decoded. Every dataset's
    ``crc32c`` is verified, as by the C++ reader (a mismatch raises :class:`ReadError`)."""
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ReadError(f"{path}: cannot open archive ({e})") from e
    out: Dict[str, object] = {}
    try:
        with f:
            _archive_contents(f, path, out)
    except ReadError:
        raise
    except Exception as e:  # damaged metadata surfaces in many ways
        raise ReadError(f"{path}: cannot read archive ({type(e).__name__}: {e})") from e
    return out


def _archive_contents(f, path: str, out: Dict[str, object]) -> None:
    import h5py

    if _attr(f.attrs.get("format", b"")) != "hourglass archive":
        raise ReadError(f"{path}: not an hourglass archive (no 'format' attribute 'hourglass archive')")

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            value = obj[()]
            if "crc32c" in obj.attrs:
                if isinstance(value, bytes):
                    # Fixed-length strings: h5py drops trailing NULs, the recorded length keeps them.
                    n = int(np.asarray(obj.attrs.get("length", len(value))).reshape(-1)[0])
                    raw = value[:n] + b"\0" * max(0, n - len(value))
                else:
                    raw = np.ascontiguousarray(value)
                want = int(np.asarray(obj.attrs["crc32c"]).reshape(-1)[0])
                if crc32c(raw) != want:
                    raise ReadError(f"{path}: checksum mismatch in dataset '/{name}': the file is corrupt")
            if isinstance(value, bytes):
                out[name] = value.decode("utf-8", "replace")
            elif np.ndim(value) == 0:
                out[name] = value.item()
            else:
                out[name] = np.asarray(value)

    f.visititems(visit)


def _open_text(path: str):
    """A text file for reading, gunzipped on the fly when its first bytes are gzip's (as the C++
    readers do), whatever its name."""
    try:
        with open(path, "rb") as f:
            magic = f.read(2)
    except OSError as e:
        raise ReadError(f"{path}: cannot read ({e.strerror})") from e
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="utf-8", newline="")
    return open(path, encoding="utf-8", newline="")


def read_tracking_csv(path: str) -> Dict[str, np.ndarray]:
    """2D particle-tracking data (frame, time, id, x, y[, vx, vy]) as (n,) arrays by column name
    (plain or gzip-compressed CSV)."""
    with _open_text(path) as f:
        try:
            rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
        except (OSError, EOFError) as e:  # corrupt or truncated gzip data
            raise ReadError(f"{path}: gzip-compressed data is corrupt or truncated ({e})") from e
    if not rows:
        raise ReadError(f"{path}: empty tracking file")
    header = [h.strip() for h in rows[0]]
    for col in ("frame", "id", "x", "y"):
        if col not in header:
            raise ReadError(f"{path}: line 1: the header lacks the column '{col}'")
    cols: Dict[str, list] = {h: [] for h in header}
    for n, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ReadError(f"{path}: line {n + 2}: {len(row)} fields, the header has {len(header)}")
        for h, v in zip(header, row):
            try:
                cols[h].append(float(v))
            except ValueError as e:
                raise ReadError(f"{path}: line {n + 2}: column '{h}': {e}") from e
    out = {h: np.asarray(v) for h, v in cols.items()}
    for h in ("frame", "id"):
        out[h] = out[h].astype(np.int64)
    return out


def read_analysis(path: str) -> dict:
    """An ``analysis.json`` written by ``hourglass analyze`` (a file or the sweep directory).

    Lists of numbers inside become numpy arrays; ``maps`` entries become 2D arrays (n_r, n_z),
    the package's one layout (as ``hourglass.CoarseGrainer`` on an axisymmetric grid).
    """
    if os.path.isdir(path):
        path = os.path.join(path, "analysis.json")
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise ReadError(f"{path}: cannot read analysis ({e.strerror})") from e
    except json.JSONDecodeError as e:
        raise ReadError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from e
    if doc.get("format") != "hourglass-analysis":
        raise ReadError(f"{path}: not an hourglass analysis file (format = {doc.get('format')!r})")
    return _arrays(doc)


def _arrays(node):
    if isinstance(node, dict):
        return {k: _arrays(v) for k, v in node.items()}
    if isinstance(node, list):
        if node and all(isinstance(v, (int, float)) or v is None for v in node):
            return np.asarray([np.nan if v is None else v for v in node], dtype=float)
        if node and all(isinstance(v, list) for v in node):
            try:
                return np.asarray(
                    [[np.nan if x is None else x for x in row] for row in node], dtype=float
                )
            except (TypeError, ValueError):
                pass
        return [_arrays(v) for v in node]
    return node


def find_analyses(directory: str) -> List[str]:
    """``analysis.json`` files in a directory and its immediate subdirectories, sorted."""
    found: List[str] = []
    own = os.path.join(directory, "analysis.json")
    if os.path.isfile(own):
        found.append(own)
    if os.path.isdir(directory):
        for name in sorted(os.listdir(directory)):
            candidate = os.path.join(directory, name, "analysis.json")
            if os.path.isfile(candidate):
                found.append(candidate)
    return found


def run_by_radius(analysis: dict, radius_rp: float) -> Optional[dict]:
    """The run of a sweep whose outlet radius (in particle radii) is closest to ``radius_rp``."""
    runs = analysis.get("runs", [])
    if not runs:
        return None
    rp = analysis["particle_radius"]
    return min(runs, key=lambda r: abs(r["outlet_radius"] / rp - radius_rp))
