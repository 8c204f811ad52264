"""What ParaView's default reader makes of each file: run by test_paraview.py in its own process
(ParaView brings its own HDF5 library, which must not meet h5py's in one process).

Usage: python3 paraview_probe.py OUT.json FILE [FILE ...]   (or pvpython paraview_probe.py ...)
For every FILE, paraview.simple.OpenDataFile picks the reader a user gets by opening the file in
ParaView; for every time step the probe records the points, the cells of each kind with their
connectivity, and every point and cell array, and writes them all to OUT.json.
"""
import json
import sys

from paraview import servermanager
from paraview.simple import Delete, OpenDataFile, UpdatePipeline
from vtkmodules.util.numpy_support import vtk_to_numpy


def arrays(data):
    out = {}
    for i in range(data.GetNumberOfArrays()):
        a = data.GetArray(i)
        out[a.GetName()] = vtk_to_numpy(a).tolist()
    return out


def cells(cell_array):
    if cell_array is None or cell_array.GetNumberOfCells() == 0:
        return {"count": 0, "offsets": [], "connectivity": []}
    return {"count": cell_array.GetNumberOfCells(),
            "offsets": vtk_to_numpy(cell_array.GetOffsetsArray()).tolist(),
            "connectivity": vtk_to_numpy(cell_array.GetConnectivityArray()).tolist()}


def dataset(data):
    if data.IsA("vtkMultiBlockDataSet"):
        data = data.GetBlock(0)
    if data.IsA("vtkPointSet"):
        points = [] if data.GetPoints() is None else vtk_to_numpy(data.GetPoints().GetData()).tolist()
    else:  # images (regular CG grids): their points one by one
        points = [list(data.GetPoint(i)) for i in range(data.GetNumberOfPoints())]
    out = {"class": data.GetClassName(), "points": points,
           "n_points": data.GetNumberOfPoints(), "n_cells": data.GetNumberOfCells(),
           "point_data": arrays(data.GetPointData()), "cell_data": arrays(data.GetCellData())}
    if data.IsA("vtkPolyData"):
        out.update(verts=cells(data.GetVerts()), lines=cells(data.GetLines()), polys=cells(data.GetPolys()))
    return out


def probe(path):
    reader = OpenDataFile(path)
    if reader is None:
        return {"reader": None}
    times = list(reader.TimestepValues) if reader.TimestepValues else []
    steps = []
    for t in times or [None]:
        if t is None:
            UpdatePipeline(proxy=reader)
        else:
            UpdatePipeline(time=t, proxy=reader)
        steps.append(dataset(servermanager.Fetch(reader)))
    result = {"reader": reader.GetXMLName(), "times": times, "steps": steps}
    Delete(reader)
    return result


if __name__ == "__main__":
    results = {path: probe(path) for path in sys.argv[2:]}
    with open(sys.argv[1], "w") as f:
        json.dump(results, f)
