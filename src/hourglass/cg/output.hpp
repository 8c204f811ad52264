#pragma once
// Writing (and reading back) coarse-grained fields.
//
// HDF5 layout (written atomically: temporary file, then rename):
//   /                       attributes: every CG parameter (kernel, width [m], cutoff, grid kind,
//                           axis, plane, block size, snapshots, blocks, time window, pressure and
//                           kinetic-stress conventions) and FieldSet::metadata
//   /grid/<axis>            1D coordinates of each regular axis [m] ("x","y","z" / "r","z" / ...)
//   /grid/points            (n, 3) Cartesian field points (points grids)
//   /fields/<name>          field means; regular grids: (n2, n1, n0[, ncomp]) with n0 (axis 0)
//                           fastest and singleton axes kept so every grid is a 3D rectilinear
//                           block (axisymmetric: (nz, 1, nr); planar xz: (nz, 1, nx)); points:
//                           (n[, ncomp]). Attributes: unit, description, components.
//   /fields/<name>_stderr   the standard errors, same shape and attributes
//   /paraview/<name>        2D grids: vectors and tensors padded to 3 and 9 components
//   /paraview/vertices      points grids: int64 0 .. n-1, the sidecar's vertex cells
// The XDMF sidecar (<file>.xdmf) describes the same file as a 3DCoRectMesh (points: Polyvertex)
// with scalars, vectors (3 components; planar vectors padded with a zero) and tensors, so
// ParaView opens it with its default reader (Xdmf3) or the legacy one; for axisymmetric grids
// ParaView's x is r, its z is z.
#include <string>

#include "hourglass/cg/fieldset.hpp"

namespace hourglass::cg {

// Writes `path` (HDF5) and `path` + ".xdmf". Throws IoError naming the path on failure.
void write_fields(const FieldSet& fields, const std::string& path);

// Reads a file written by write_fields (settings, counts, metadata and every field).
FieldSet read_fields(const std::string& path);

// CSV of a 1D profile: the grid must have exactly one axis with more than one point, or be a
// points grid. Columns: the coordinates, then for every field component "<field>_<comp>" and
// "<field>_<comp>_stderr". A comment header (#) records the CG parameters and units.
void write_profile_csv(const FieldSet& fields, const std::string& path);

}  // namespace hourglass::cg
