#!/usr/bin/env pvpython
"""Checks that ParaView opens an hourglass output directory's XDMF index as particles.

Not run by CI (it needs Debian's paraview). Usage:
    build/tests/test_io --gtest_also_run_disabled_tests --gtest_filter='*ParaviewSample*'
    pvpython tests/io/check_paraview.py /tmp/hourglass_paraview_sample /tmp/hourglass_paraview_sample_2d
For every time step it compares the points and point arrays ParaView reads with the HDF5 data
(read independently with h5py). Exit status 0 when everything matches.
"""
import glob
import os
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import UpdatePipeline, XDMFReader
from vtk.util.numpy_support import vtk_to_numpy


def check(directory, reader_name):
    index = os.path.join(directory, "snapshots.xdmf")
    files = sorted(glob.glob(os.path.join(directory, "snapshots", "snap_*.h5")))
    reader = XDMFReader(FileNames=[index])
    times = list(reader.TimestepValues) if reader.TimestepValues else []
    print(f"{reader_name} {index}: {len(times)} time steps {times}")
    print("point arrays:", list(reader.PointData.keys()))
    failures = 0
    if len(times) != len(files):
        print(f"FAIL: {len(files)} snapshot files but {len(times)} time steps")
        return 1
    for t, path in zip(times, files):
        UpdatePipeline(time=t, proxy=reader)
        data = servermanager.Fetch(reader)
        block = data.GetBlock(0) if data.IsA("vtkMultiBlockDataSet") else data
        with h5py.File(path, "r") as f:
            pos = f["particles/all/position/value"][0]
            expected_time = f["particles/all/position/time"][0]
            dim = int(f["particles/all/box"].attrs["dimension"])
            arrays = {name: f[f"particles/all/{name}/value"][0]
                      for name in ("velocity", "angular_velocity", "radius", "mass", "id")
                      if f"particles/all/{name}" in f}
        if dim == 2:  # ParaView's points are 3D: (x, y, 0)
            pos = np.hstack([pos, np.zeros((pos.shape[0], 1))])
        points = vtk_to_numpy(block.GetPoints().GetData())
        ok = points.shape == pos.shape and np.array_equal(points, pos) and abs(t - expected_time) < 1e-15
        line = f"t={t:g}: {block.GetNumberOfPoints()} points ({block.GetNumberOfCells()} cells), positions {'match' if ok else 'DIFFER'}"
        for name, want in arrays.items():
            got = block.GetPointData().GetArray(name)
            got = None if got is None else vtk_to_numpy(got)
            if got is not None and dim == 2 and name == "velocity" and got.ndim == 2 and got.shape[1] == 3:
                got = got[:, :2]  # the reader pads 2-component vectors with z = 0
            same = got is not None and np.array_equal(got, want)
            ok = ok and same
            line += f"; {name} {'ok' if same else 'MISMATCH'}"
        print(line)
        failures += 0 if ok else 1
    print(f"{reader_name}: " + ("PASS" if failures == 0 else f"FAIL: {failures} time steps differ"))
    return failures


if __name__ == "__main__":
    targets = sys.argv[1:] or ["/tmp/hourglass_paraview_sample"]
    # ParaView's "XDMF Reader" (XDMF 2). Its Xdmf3 readers (5.11) do not read the (1, N, 3) H5MD
    # value datasets through a hyperslab: they show no points or abort.
    sys.exit(1 if sum(check(t, "XDMFReader") for t in targets) else 0)
