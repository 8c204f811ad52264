#include "hourglass/io/vtk_file.hpp"

#include <bit>
#include <deque>
#include <fstream>
#include <limits>
#include <ostream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/hdf5_detail.hpp"
#include "hourglass/io/xml_escape.hpp"

namespace hourglass {

static_assert(std::endian::native == std::endian::little, "the VTK files are written as LittleEndian");

VtkArray VtkArray::doubles(std::string name, int components, std::vector<double> values) {
  VtkArray a;
  a.name = std::move(name);
  a.components = components;
  a.type = Type::float64;
  a.f64 = std::move(values);
  return a;
}

VtkArray VtkArray::int64s(std::string name, std::vector<std::int64_t> values) {
  VtkArray a;
  a.name = std::move(name);
  a.type = Type::int64;
  a.i64 = std::move(values);
  return a;
}

VtkArray VtkArray::int32s(std::string name, std::vector<std::int32_t> values) {
  VtkArray a;
  a.name = std::move(name);
  a.type = Type::int32;
  a.i32 = std::move(values);
  return a;
}

std::size_t VtkArray::values() const {
  switch (type) {
    case Type::float64: return f64.size();
    case Type::int64: return i64.size();
    case Type::int32: return i32.size();
  }
  return 0;
}

void VtkCells::add(std::initializer_list<std::int64_t> points) {
  connectivity.insert(connectivity.end(), points.begin(), points.end());
  offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
}

namespace {

const char* type_name(VtkArray::Type t) {
  switch (t) {
    case VtkArray::Type::float64: return "Float64";
    case VtkArray::Type::int64: return "Int64";
    case VtkArray::Type::int32: return "Int32";
  }
  return "";
}

using io_detail::xml_escape;

// The appended-data section: blocks of (UInt64 byte count, bytes), each array's offset counted
// from the first byte after the '_' marker. Blocks point at the caller's arrays (no copy); the
// narrowed cell arrays are owned here.
class Appended {
 public:
  // Returns the offset of the new block.
  std::uint64_t add(const void* data, std::size_t bytes) {
    const std::uint64_t at = size_;
    blocks_.push_back({data, bytes});
    size_ += sizeof(std::uint64_t) + bytes;
    return at;
  }
  const std::vector<std::int32_t>& own(std::vector<std::int32_t> v) { return owned_.emplace_back(std::move(v)); }
  void write(std::ostream& out) const {
    for (const auto& [p, bytes] : blocks_) {
      const std::uint64_t n = bytes;
      out.write(reinterpret_cast<const char*>(&n), sizeof n);
      out.write(static_cast<const char*>(p), static_cast<std::streamsize>(bytes));
    }
  }

 private:
  std::vector<std::pair<const void*, std::size_t>> blocks_;
  std::deque<std::vector<std::int32_t>> owned_;  // stable addresses
  std::uint64_t size_ = 0;
};

std::string array_xml(VtkArray::Type type, const std::string& name, int components, const void* p, std::size_t bytes,
                      Appended& data) {
  const std::uint64_t offset = data.add(p, bytes);
  const std::string named = name.empty() ? std::string() : fmt::format(" Name=\"{}\"", xml_escape(name));
  return fmt::format("        <DataArray type=\"{}\"{} NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
                     type_name(type), named, components, offset);
}

std::string array_xml(const VtkArray& a, Appended& data) {
  switch (a.type) {
    case VtkArray::Type::float64:
      return array_xml(a.type, a.name, a.components, a.f64.data(), a.f64.size() * sizeof(double), data);
    case VtkArray::Type::int64:
      return array_xml(a.type, a.name, a.components, a.i64.data(), a.i64.size() * sizeof(std::int64_t), data);
    case VtkArray::Type::int32:
      return array_xml(a.type, a.name, a.components, a.i32.data(), a.i32.size() * sizeof(std::int32_t), data);
  }
  return {};
}

// Connectivity and offsets as Int32 when every value fits (half the bytes), else Int64; nothing for
// no cells.
std::string cells_xml(const char* tag, const VtkCells& cells, std::size_t n_points, Appended& data) {
  if (cells.size() == 0) return {};
  const auto max32 = static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max());
  const bool small = n_points <= max32 && cells.connectivity.size() <= max32;
  auto one = [&](const char* name, const std::vector<std::int64_t>& v) {
    if (!small) return array_xml(VtkArray::Type::int64, name, 1, v.data(), v.size() * sizeof(std::int64_t), data);
    const auto& narrow = data.own(std::vector<std::int32_t>(v.begin(), v.end()));
    return array_xml(VtkArray::Type::int32, name, 1, narrow.data(), narrow.size() * sizeof(std::int32_t), data);
  };
  std::string x = fmt::format("      <{}>\n", tag);
  x += one("connectivity", cells.connectivity);  // in this order: the blocks follow the calls
  x += one("offsets", cells.offsets);
  return x + fmt::format("      </{}>\n", tag);
}

void check_arrays(const std::string& path, const std::vector<VtkArray>& arrays, std::size_t tuples, const char* what) {
  for (const VtkArray& a : arrays) {
    if (a.components < 1 || a.values() != tuples * static_cast<std::size_t>(a.components))
      throw IoError(fmt::format("{}: cannot write {} array '{}': {} values for {} tuples of {} components", path, what,
                                a.name, a.values(), tuples, a.components));
  }
}

void check_cells(const std::string& path, const VtkCells& cells, std::size_t n_points, const char* what) {
  std::int64_t last = 0;
  for (const std::int64_t end : cells.offsets) {
    if (end < last || end > static_cast<std::int64_t>(cells.connectivity.size()))
      throw IoError(fmt::format("{}: cannot write {}: offsets are not increasing within the connectivity", path, what));
    last = end;
  }
  if (last != static_cast<std::int64_t>(cells.connectivity.size()))
    throw IoError(fmt::format("{}: cannot write {}: the last offset is not the connectivity's length", path, what));
  for (const std::int64_t p : cells.connectivity)
    if (p < 0 || static_cast<std::size_t>(p) >= n_points)
      throw IoError(fmt::format("{}: cannot write {}: point index {} outside [0, {})", path, what, p, n_points));
}

// Writes `header` (XML up to the appended section), the raw blocks, and the closing tags.
void write_atomically(const std::string& path, const std::string& header, const Appended* raw) {
  const std::string tmp = io_detail::temporary_sibling(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << header;
    if (raw != nullptr) {
      out << "  <AppendedData encoding=\"raw\">\n   _";
      raw->write(out);
      out << "\n  </AppendedData>\n</VTKFile>\n";
    }
    out.flush();
    if (!out) {
      io_detail::remove_quietly(tmp);
      throw IoError(fmt::format("{}: cannot write the file (disk full?)", path));
    }
  }
  io_detail::publish(tmp, path, false);
}

}  // namespace

void write_vtp(const std::string& path, const VtkPolyData& d) {
  if (d.points.size() % 3 != 0)
    throw IoError(fmt::format("{}: cannot write: {} point coordinates are not a multiple of 3", path, d.points.size()));
  const std::size_t np = d.n_points();
  check_arrays(path, d.point_data, np, "point");
  check_arrays(path, d.cell_data, d.n_cells(), "cell");
  check_cells(path, d.verts, np, "vertices");
  check_cells(path, d.lines, np, "lines");
  check_cells(path, d.polys, np, "polygons");

  Appended data;
  std::string x =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PolyData>\n";
  if (d.has_time)
    x += fmt::format(
        "    <FieldData>\n"
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{:.17g}</DataArray>\n"
        "    </FieldData>\n",
        d.time);
  x += fmt::format(
      "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"{}\">\n",
      np, d.verts.size(), d.lines.size(), d.polys.size());
  for (const auto& [tag, arrays] : {std::pair{"PointData", &d.point_data}, std::pair{"CellData", &d.cell_data}}) {
    x += fmt::format("      <{}>\n", tag);
    for (const VtkArray& a : *arrays) x += array_xml(a, data);
    x += fmt::format("      </{}>\n", tag);
  }
  x += "      <Points>\n" +
       array_xml(VtkArray::Type::float64, "Points", 3, d.points.data(), d.points.size() * sizeof(double), data) +
       "      </Points>\n";
  x += cells_xml("Verts", d.verts, np, data);
  x += cells_xml("Lines", d.lines, np, data);
  x += cells_xml("Polys", d.polys, np, data);
  x += "    </Piece>\n  </PolyData>\n";
  write_atomically(path, x, &data);
}

void write_pvd(const std::string& path, const std::vector<PvdEntry>& entries) {
  std::string x =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const PvdEntry& e : entries)
    x += fmt::format("    <DataSet timestep=\"{:.17g}\" part=\"0\" file=\"{}\"/>\n", e.time, xml_escape(e.file));
  x += "  </Collection>\n</VTKFile>\n";
  write_atomically(path, x, nullptr);
}

}  // namespace hourglass
