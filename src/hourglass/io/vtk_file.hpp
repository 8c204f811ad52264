#pragma once
// VTK XML files that ParaView (and VTK) open with their default readers: PolyData (.vtp) with
// points, vertex / line / polygon cells and named point and cell arrays, written in the "appended
// raw" encoding (binary little-endian, UInt64 block headers), and the .pvd collection that makes a
// time series of them. Both are written atomically (temporary sibling, then rename). The format:
// https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html (XML, version 1.0).
#include <cstdint>
#include <string>
#include <vector>

namespace hourglass {

// One named array of n tuples of `components` values, stored as float64, int64 or int32.
struct VtkArray {
  enum class Type { float64, int64, int32 };
  std::string name;
  int components = 1;
  Type type = Type::float64;
  std::vector<double> f64;
  std::vector<std::int64_t> i64;
  std::vector<std::int32_t> i32;

  static VtkArray doubles(std::string name, int components, std::vector<double> values);
  static VtkArray int64s(std::string name, std::vector<std::int64_t> values);
  static VtkArray int32s(std::string name, std::vector<std::int32_t> values);
  std::size_t values() const;
};

// Cells of one kind in VTK's layout: the point indices of every cell back to back, and the end of
// each cell in that list (cell k is connectivity[offsets[k-1] .. offsets[k]) ).
struct VtkCells {
  std::vector<std::int64_t> connectivity;
  std::vector<std::int64_t> offsets;
  std::size_t size() const { return offsets.size(); }
  void add(std::initializer_list<std::int64_t> points);
};

struct VtkPolyData {
  std::vector<double> points;  // 3 per point [m]
  VtkCells verts, lines, polys;
  std::vector<VtkArray> point_data;  // one tuple per point
  std::vector<VtkArray> cell_data;   // one tuple per cell, in the order verts, lines, polys
  double time = 0.0;                 // written as the field "TimeValue" when has_time
  bool has_time = false;
  std::size_t n_points() const { return points.size() / 3; }
  std::size_t n_cells() const { return verts.size() + lines.size() + polys.size(); }
};

// Writes `data` to `path` (.vtp). Throws IoError naming the path when the arrays do not match the
// point or cell counts or the file cannot be written.
void write_vtp(const std::string& path, const VtkPolyData& data);

// One entry of a .pvd collection: a dataset file (relative to the .pvd) at a time.
struct PvdEntry {
  double time = 0.0;  // [s]
  std::string file;
};

// Writes a .pvd collection (ParaView's time series of XML datasets) to `path`.
void write_pvd(const std::string& path, const std::vector<PvdEntry>& entries);

}  // namespace hourglass
