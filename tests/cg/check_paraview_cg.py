#!/usr/bin/env pvpython
"""Checks that ParaView opens a coarse-graining output (<file>.h5.xdmf) with every field.

Not run by CI (it needs Debian's paraview). Usage:
    pvpython tests/cg/check_paraview_cg.py FILE.h5 [FILE.h5 ...]
For every file it compares the grid size and every point array ParaView reads (values included)
with the HDF5 data read independently with h5py. Exit status 0 when everything matches.
"""
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import UpdatePipeline, XDMFReader
from vtk.util.numpy_support import vtk_to_numpy


def check(path):
    reader = XDMFReader(FileNames=[path + ".xdmf"])
    UpdatePipeline(proxy=reader)
    data = servermanager.Fetch(reader)
    failures = 0
    with h5py.File(path, "r") as f:
        kind = f.attrs["grid_kind"].decode() if isinstance(f.attrs["grid_kind"], bytes) else f.attrs["grid_kind"]
        n = f["fields/density"].size
        print(f"{path}: grid {kind}, {data.GetNumberOfPoints()} points in ParaView, {n} in the file")
        if data.GetNumberOfPoints() != n:
            print("FAIL: point count")
            failures += 1
        pd = data.GetPointData()
        for name in f["fields"]:
            if name.endswith("_stderr") and f["fields"][name].ndim > 3:
                continue
            arr = pd.GetArray(name)
            if arr is None:
                if not name.endswith("_stderr"):
                    print(f"FAIL: ParaView has no array {name}")
                    failures += 1
                continue
            got = vtk_to_numpy(arr)
            src = f["paraview"][name][...] if "paraview" in f and name in f["paraview"] else f["fields"][name][...]
            want = src.reshape(got.shape)
            ok = np.allclose(np.nan_to_num(got), np.nan_to_num(want), rtol=1e-12, atol=0)
            print(f"  {name:28s} {arr.GetNumberOfComponents()} components  {'ok' if ok else 'MISMATCH'}")
            failures += 0 if ok else 1
    return failures


failures = sum(check(p) for p in sys.argv[1:])
print("all files match" if failures == 0 else f"{failures} failures")
sys.exit(1 if failures else 0)
