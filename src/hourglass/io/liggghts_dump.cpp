#include "hourglass/io/liggghts_dump.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <unordered_map>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/text_lines.hpp"

namespace hourglass {

using io_detail::LineReader;

namespace {

// ---- the frame header shared by `dump custom` and `dump local` ----------------------------------

struct FrameHeader {
  std::int64_t step = 0;
  std::optional<double> time;
  std::int64_t count = 0;
  std::array<bool, 3> periodic{false, false, false};
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};
  bool has_box = false;
  std::vector<std::string> columns;
  std::size_t first_line = 0;    // the "ITEM: TIMESTEP" line
  std::size_t columns_line = 0;  // the "ITEM: ATOMS ..." / "ITEM: ENTRIES ..." line
};

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

std::int64_t read_integer_line(LineReader& in, std::string& line, const char* what) {
  if (!in.next(line)) in.fail(fmt::format("file ends where the {} was expected", what));
  std::int64_t v = 0;
  if (!io_detail::parse_integer(io_detail::trim(line), v))
    in.fail(fmt::format("expected the {} (an integer), found '{}'", what, line));
  return v;
}

// Reads "ITEM: ..." lines up to and including the data header `data_item` ("ATOMS" or
// "ENTRIES"). False when the file ends before a new frame begins.
bool read_header(LineReader& in, std::string_view count_item, std::string_view data_item, FrameHeader& h) {
  std::string line;
  h = FrameHeader{};
  bool have_step = false, have_count = false;
  while (true) {
    if (!in.next(line)) {
      if (!have_step && !have_count && h.first_line == 0) return false;
      in.fail("file ends inside a frame header");
    }
    const std::string_view s = io_detail::trim(line);
    if (s.empty() && h.first_line == 0) continue;  // blank lines between frames
    if (!starts_with(s, "ITEM:"))
      in.fail(fmt::format("expected an 'ITEM:' line, found '{}'", line.substr(0, 80)));
    if (h.first_line == 0) h.first_line = in.line_number();
    const std::string_view item = io_detail::trim(s.substr(5));
    if (item == "TIMESTEP") {
      h.step = read_integer_line(in, line, "time step number");
      have_step = true;
    } else if (item == "TIME") {
      if (!in.next(line)) in.fail("file ends where the time was expected");
      double t = 0;
      if (!io_detail::parse_double(io_detail::trim(line), t)) in.fail(fmt::format("expected a time, found '{}'", line));
      h.time = t;
    } else if (item == "UNITS") {
      if (!in.next(line)) in.fail("file ends where the unit style was expected");
      if (io_detail::trim(line) != "si")
        in.fail(fmt::format("unit style '{}' is not supported: hourglass reads SI ('units si') dumps", line));
    } else if (item == count_item) {
      h.count = read_integer_line(in, line, "number of rows");
      if (h.count < 0) in.fail("negative number of rows");
      have_count = true;
    } else if (starts_with(item, "BOX BOUNDS")) {
      std::vector<std::string_view> flags;
      io_detail::split_whitespace(item.substr(10), flags);
      if (flags.size() != 3)
        in.fail("only orthogonal boxes are supported (BOX BOUNDS with three boundary flags)");
      // The flags view `line`, which the bound lines below replace: take all three first.
      for (int a = 0; a < 3; ++a) h.periodic[a] = flags[a] == "pp";
      for (int a = 0; a < 3; ++a) {
        std::vector<std::string_view> tok;
        if (!in.next(line)) in.fail("file ends inside BOX BOUNDS");
        io_detail::split_whitespace(line, tok);
        if (tok.size() != 2 || !io_detail::parse_double(tok[0], h.lo[a]) || !io_detail::parse_double(tok[1], h.hi[a]))
          in.fail(fmt::format("expected two numbers (lower and upper bound), found '{}'", line));
        // An empty or overflowing box would turn scaled coordinates and periodic images into NaN.
        if (!(h.hi[a] > h.lo[a]) || !std::isfinite(h.hi[a] - h.lo[a]))
          in.fail(fmt::format("the box must have a finite, non-zero size: bounds '{}'", line));
      }
      h.has_box = true;
    } else if (starts_with(item, data_item)) {
      std::vector<std::string_view> tok;
      io_detail::split_whitespace(item.substr(data_item.size()), tok);
      for (auto t : tok) h.columns.emplace_back(t);
      h.columns_line = in.line_number();
      if (!have_step) in.fail("frame without 'ITEM: TIMESTEP'");
      if (!have_count) in.fail(fmt::format("frame without 'ITEM: {}'", count_item));
      return true;
    } else {
      in.fail(fmt::format("unexpected item '{}'", std::string(item).substr(0, 60)));
    }
  }
}

// ---- contact columns ------------------------------------------------------------------------

enum class Role { None, IdI, IdJ, Periodic, Fx, Fy, Fz, WallPointX, WallPointY, WallPointZ, Mesh, Particle };

// What each value of a pair/gran/local or wall/gran/local compute is, in LIGGGHTS' order.
std::vector<Role> compute_layout(const std::vector<std::string>& keywords, bool wall, int history, const std::string& file) {
  const std::vector<std::string> order = {"pos",    "vel",   "id",          "force", "force_normal", "force_tangential",
                                          "torque", "history", "contactArea", "delta", "contactPoint"};
  for (const auto& k : keywords) {
    bool known = false;
    for (const auto& o : order) known = known || o == k;
    if (!known)
      throw IoError(fmt::format("{}: compute keyword '{}' is not supported (known: pos vel id force force_normal "
                                "force_tangential torque history contactArea delta contactPoint)",
                                file, k));
  }
  auto has = [&](const char* k) {
    for (const auto& x : keywords)
      if (x == k) return true;
    return false;
  };
  std::vector<Role> roles;
  auto add = [&](int n, Role r = Role::None) { roles.insert(roles.end(), static_cast<std::size_t>(n), r); };
  if (has("pos")) {
    if (wall) {
      roles.push_back(Role::WallPointX);
      roles.push_back(Role::WallPointY);
      roles.push_back(Role::WallPointZ);
      add(3);
    } else {
      add(6);
    }
  }
  if (has("vel")) add(6);
  if (has("id")) {
    if (wall) {
      roles.push_back(Role::Mesh);
      add(1);
      roles.push_back(Role::Particle);
    } else {
      roles.push_back(Role::IdI);
      roles.push_back(Role::IdJ);
      roles.push_back(Role::Periodic);
    }
  }
  if (has("force")) {
    roles.push_back(Role::Fx);
    roles.push_back(Role::Fy);
    roles.push_back(Role::Fz);
  }
  if (has("force_normal")) add(3);
  if (has("force_tangential")) add(3);
  if (has("torque")) add(3);
  if (has("history")) add(history);
  if (has("contactArea")) add(1);
  if (has("delta")) add(1);
  if (has("contactPoint")) add(3);
  return roles;
}

// "c_NAME[k]" -> k (1-based), else 0.
int compute_index(const std::string& label, std::string& name) {
  if (label.size() < 6 || label[0] != 'c' || label[1] != '_' || label.back() != ']') return 0;
  const auto open = label.find('[');
  if (open == std::string::npos) return 0;
  name = label.substr(2, open - 2);
  int k = 0;
  const auto [ptr, ec] = std::from_chars(label.data() + open + 1, label.data() + label.size() - 1, k);
  return (ec == std::errc() && ptr == label.data() + label.size() - 1) ? k : 0;
}

// Role of each column of a dump local file.
std::vector<Role> map_columns(const LineReader& in, const FrameHeader& h, const std::vector<Role>& layout,
                              const char* compute) {
  std::vector<Role> out(h.columns.size(), Role::None);
  std::string first_name;
  bool labelled = !h.columns.empty();
  for (std::size_t c = 0; c < h.columns.size(); ++c) {
    std::string name;
    const int k = compute_index(h.columns[c], name);
    if (k == 0 || (c > 0 && name != first_name)) {
      labelled = false;
      break;
    }
    if (c == 0) first_name = name;
    if (static_cast<std::size_t>(k) > layout.size())
      in.fail_at(h.columns_line,
                 fmt::format("column '{}' is beyond the {} values of compute {} with the configured keywords",
                             h.columns[c], layout.size(), compute));
    out[c] = layout[static_cast<std::size_t>(k - 1)];
  }
  if (!labelled) {
    if (h.columns.size() != layout.size())
      in.fail_at(h.columns_line,
                 fmt::format("columns are not labelled c_ID[k] and their number ({}) differs from the {} values of "
                             "compute {} with the configured keywords",
                             h.columns.size(), layout.size(), compute));
    out = layout;
  }
  return out;
}

int column_of(const LineReader& in, const FrameHeader& h, const std::vector<Role>& roles, Role r, const char* what) {
  for (std::size_t c = 0; c < roles.size(); ++c)
    if (roles[c] == r) return static_cast<int>(c);
  in.fail_at(h.columns_line, fmt::format("no column holds the {}", what));
}

// Rows a frame's arrays hold before `read` rows have been read, of `announced`. The arrays grow
// with the rows actually read, never at once to the count the header announces: a corrupt count
// then gives "file ends after ..." instead of a huge allocation (found by fuzz_liggghts_dump).
std::size_t rows_ahead(std::size_t read, std::size_t announced) {
  return std::min(announced, std::max<std::size_t>(2 * read, 4096));
}

// A pair (smaller id first) and the line that listed it: sorted afterwards to find repeats,
// which is several times faster than a hash set for a million contacts.
struct PairKey {
  std::int64_t a, b;
  std::size_t line;
};


// ---- primitive walls ------------------------------------------------------------------------

const std::vector<std::string> kPrimitiveStyles = {"xplane", "yplane", "zplane", "xcylinder", "ycylinder", "zcylinder"};

void check_primitive_walls(const LiggghtsDumpOptions& o) {
  for (std::size_t k = 0; k < o.primitive_walls.size(); ++k) {
    const PrimitiveWall& w = o.primitive_walls[k];
    const std::string what = fmt::format("primitive wall {} ('{}')", k, w.fix_id);
    if (w.fix_id.empty()) throw IoError(fmt::format("primitive wall {}: the fix ID is empty", k));
    if (std::find(kPrimitiveStyles.begin(), kPrimitiveStyles.end(), w.style) == kPrimitiveStyles.end())
      throw IoError(fmt::format("{}: style '{}' is not one of xplane yplane zplane xcylinder ycylinder zcylinder",
                                what, w.style));
    if (w.style.find("cylinder") != std::string::npos && !(w.radius > 0 && std::isfinite(w.radius)))
      throw IoError(fmt::format("{}: cylinder radius {} m (must be > 0)", what, w.radius));
    for (std::size_t j = 0; j < k; ++j)
      if (o.primitive_walls[j].fix_id == w.fix_id) throw IoError(fmt::format("{}: fix ID given twice", what));
  }
  if (!o.primitive_walls.empty() && o.pairs_path.empty())
    throw IoError(fmt::format("{}: primitive walls need the pair contact file too", o.atoms_path));
}

// The wall's point nearest to the centre x, and the centre's distance from it; false where the
// nearest point is not unique (a centre on a cylinder's axis).
bool nearest_point(const PrimitiveWall& w, const double* x, double* point, double& dist) {
  const auto a = static_cast<std::size_t>(w.style[0] - 'x');
  for (std::size_t k = 0; k < 3; ++k) point[k] = x[k];
  if (w.style.find("plane") != std::string::npos) {
    point[a] = w.position;
    dist = std::fabs(x[a] - w.position);
    return true;
  }
  const std::size_t b = a == 0 ? 1 : 0, c = a == 2 ? 1 : 2;  // the other two axes, in order
  const double d1 = x[b] - w.c1, d2 = x[c] - w.c2, rho = std::hypot(d1, d2);
  if (!(rho > 0)) return false;
  point[b] = w.c1 + w.radius * d1 / rho;
  point[c] = w.c2 + w.radius * d2 / rho;
  dist = std::fabs(rho - w.radius);
  return true;
}

}  // namespace

struct LiggghtsDumpReader::Impl {
  LiggghtsDumpOptions options;
  LineReader atoms;
  std::optional<LineReader> pairs, walls;
  std::vector<Role> pair_layout, wall_layout;
  std::unordered_map<std::int64_t, std::size_t> index_of;  // atom id -> row of this frame
  std::vector<PairKey> seen_pairs;
  std::vector<std::string_view> tokens;
  std::string line;
  // Primitive walls: each wall's per-atom force of this frame (3 per atom), stale forces dropped
  // so far, and the wall-force columns of walls nobody described (warned once each).
  std::vector<std::vector<double>> wall_force;
  std::size_t stale_forces = 0;
  std::vector<std::string> unknown_wall_columns;

  explicit Impl(const LiggghtsDumpOptions& o) : options(o), atoms(o.atoms_path) {
    check_primitive_walls(o);
    if (!o.pairs_path.empty()) {
      pairs.emplace(o.pairs_path);
      pair_layout = compute_layout(o.pair_keywords, false, o.history_values, o.pairs_path);
    }
    if (!o.walls_path.empty()) {
      if (o.pairs_path.empty())
        throw IoError(fmt::format("{}: a wall contact file needs the pair contact file too", o.walls_path));
      walls.emplace(o.walls_path);
      wall_layout = compute_layout(o.wall_keywords, true, o.history_values, o.walls_path);
    }
  }

  double number(LineReader& in, std::size_t column, const std::string& name) {
    double v = 0;
    if (!io_detail::parse_double(tokens[column], v))
      in.fail(fmt::format("column '{}': '{}' is not a finite number", name, tokens[column]));
    return v;
  }
  std::int64_t integer(LineReader& in, std::size_t column, const std::string& name) {
    std::int64_t v = 0;
    if (!io_detail::parse_integer(tokens[column], v))
      in.fail(fmt::format("column '{}': '{}' is not an integer", name, tokens[column]));
    return v;
  }

  void read_row(LineReader& in, const FrameHeader& h, std::int64_t row, const char* what) {
    if (!in.next(line))
      in.fail(fmt::format("file ends after {} of the {} {} of step {} (frame at line {})", row, h.count, what, h.step,
                          h.first_line));
    io_detail::split_whitespace(line, tokens);
    if (tokens.size() != h.columns.size()) {
      if (!tokens.empty() && tokens[0] == "ITEM:")
        in.fail(fmt::format("frame of step {} announces {} {} but holds {}", h.step, h.count, what, row));
      in.fail(fmt::format("expected {} values ({} columns in the header at line {}), found {}", h.columns.size(),
                          h.columns.size(), h.columns_line, tokens.size()));
    }
  }

  void read_atoms(const FrameHeader& h, Snapshot& s) {
    auto find = [&](std::initializer_list<const char*> names) -> int {
      for (const char* n : names)
        for (std::size_t c = 0; c < h.columns.size(); ++c)
          if (h.columns[c] == n) return static_cast<int>(c);
      return -1;
    };
    auto need = [&](std::initializer_list<const char*> names) {
      const int c = find(names);
      if (c < 0)
        atoms.fail_at(h.columns_line, fmt::format("no column '{}' in the ATOMS header (required: id, x y z, vx vy vz, "
                                                  "radius or diameter, mass)",
                                                  *names.begin()));
      return c;
    };
    const int c_id = need({"id"});
    std::array<int, 3> c_x{}, c_v{}, c_w{};
    std::array<bool, 3> scaled{};
    const char* axes[3][4] = {{"x", "xu", "xs", "vx"}, {"y", "yu", "ys", "vy"}, {"z", "zu", "zs", "vz"}};
    for (int a = 0; a < 3; ++a) {
      c_x[a] = need({axes[a][0], axes[a][1], axes[a][2]});
      scaled[a] = h.columns[static_cast<std::size_t>(c_x[a])] == axes[a][2];
      c_v[a] = need({axes[a][3]});
    }
    if ((scaled[0] || scaled[1] || scaled[2]) && !h.has_box)
      atoms.fail_at(h.columns_line, "scaled coordinates need the BOX BOUNDS of the frame");
    const char* omega[3] = {"omegax", "omegay", "omegaz"};
    int n_omega = 0;
    for (int a = 0; a < 3; ++a) {
      c_w[a] = find({omega[a]});
      n_omega += c_w[a] >= 0 ? 1 : 0;
    }
    if (n_omega != 0 && n_omega != 3)
      atoms.fail_at(h.columns_line, "give all of omegax omegay omegaz or none of them");
    const int c_radius = find({"radius"});
    const int c_diameter = c_radius < 0 ? need({"radius", "diameter"}) : -1;
    const int c_mass = need({"mass"});
    const auto c_wall = primitive_columns(h);

    const auto n = static_cast<std::size_t>(h.count);
    auto make_room = [&](std::size_t rows) {
      s.id.resize(rows);
      s.position.resize(3 * rows);
      s.velocity.resize(3 * rows);
      s.angular_velocity.resize(n_omega == 3 ? 3 * rows : 0);
      s.radius.resize(rows);
      s.mass.resize(rows);
      for (auto& f : wall_force) f.resize(3 * rows);
    };
    make_room(0);
    index_of.clear();
    index_of.reserve(std::min<std::size_t>(n, 1 << 20));
    auto col = [&](int c) { return h.columns[static_cast<std::size_t>(c)]; };
    for (std::size_t k = 0; k < n; ++k) {
      if (k == s.id.size()) make_room(rows_ahead(k, n));
      read_row(atoms, h, static_cast<std::int64_t>(k), "atoms");
      const std::int64_t id = integer(atoms, static_cast<std::size_t>(c_id), "id");
      if (!index_of.emplace(id, k).second) atoms.fail(fmt::format("atom id {} appears twice in the frame of step {}", id, h.step));
      s.id[k] = id;
      for (int a = 0; a < 3; ++a) {
        double x = number(atoms, static_cast<std::size_t>(c_x[a]), col(c_x[a]));
        if (scaled[a]) x = h.lo[a] + x * (h.hi[a] - h.lo[a]);
        if (!std::isfinite(x)) atoms.fail(fmt::format("column '{}': the position overflows", col(c_x[a])));
        s.position[3 * k + a] = x;
        s.velocity[3 * k + a] = number(atoms, static_cast<std::size_t>(c_v[a]), col(c_v[a]));
        if (n_omega == 3) s.angular_velocity[3 * k + a] = number(atoms, static_cast<std::size_t>(c_w[a]), col(c_w[a]));
      }
      const double r = c_radius >= 0 ? number(atoms, static_cast<std::size_t>(c_radius), "radius")
                                     : 0.5 * number(atoms, static_cast<std::size_t>(c_diameter), "diameter");
      const double m = number(atoms, static_cast<std::size_t>(c_mass), "mass");
      if (!(r > 0)) atoms.fail(fmt::format("atom {} has radius {} (must be > 0)", id, r));
      if (!(m > 0)) atoms.fail(fmt::format("atom {} has mass {} (must be > 0)", id, m));
      s.radius[k] = r;
      s.mass[k] = m;
      for (std::size_t w = 0; w < c_wall.size(); ++w)
        for (int a = 0; a < 3; ++a)
          wall_force[w][3 * k + a] = number(atoms, static_cast<std::size_t>(c_wall[w][a]), col(c_wall[w][a]));
    }
  }

  // Columns f_force_ID[1..3] (or f_ID[1..3]) of each primitive wall; notes other wall-force columns.
  std::vector<std::array<int, 3>> primitive_columns(const FrameHeader& h) {
    auto find = [&](const std::string& name) -> int {
      for (std::size_t c = 0; c < h.columns.size(); ++c)
        if (h.columns[c] == name) return static_cast<int>(c);
      return -1;
    };
    std::vector<std::array<int, 3>> out;
    for (const PrimitiveWall& w : options.primitive_walls) {
      std::array<int, 3> c{};
      for (int a = 0; a < 3; ++a) {
        c[a] = find(fmt::format("f_force_{}[{}]", w.fix_id, a + 1));
        if (c[a] < 0) c[a] = find(fmt::format("f_{}[{}]", w.fix_id, a + 1));
        if (c[a] < 0)
          atoms.fail_at(h.columns_line,
                        fmt::format("no column f_force_{0}[{1}] in the ATOMS header for primitive wall '{0}': run the "
                                    "wall with 'store_force yes' and dump f_force_{0}[1] f_force_{0}[2] f_force_{0}[3]",
                                    w.fix_id, a + 1));
      }
      out.push_back(c);
    }
    for (const auto& name : h.columns) {
      if (name.rfind("f_force_", 0) != 0 || name.size() < 12 || name.substr(name.size() - 3) != "[1]") continue;
      const std::string id = name.substr(8, name.size() - 11);
      bool known = false;
      for (const PrimitiveWall& w : options.primitive_walls) known = known || w.fix_id == id;
      if (!known && std::find(unknown_wall_columns.begin(), unknown_wall_columns.end(), id) == unknown_wall_columns.end())
        unknown_wall_columns.push_back(id);
    }
    wall_force.assign(out.size(), {});  // grown with the rows read, as the atoms' arrays
    return out;
  }

  // One wall contact per atom touching primitive wall k with a non-zero stored force.
  void add_primitive_contacts(Snapshot& s) {
    auto& w = s.wall_contacts;
    for (std::size_t k = 0; k < options.primitive_walls.size(); ++k) {
      const PrimitiveWall& wall = options.primitive_walls[k];
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double* f = &wall_force[k][3 * i];
        if (f[0] == 0.0 && f[1] == 0.0 && f[2] == 0.0) continue;
        double point[3], dist = 0.0;
        if (!nearest_point(wall, &s.position[3 * i], point, dist))
          throw IoError(fmt::format("{}: step {}: atom {} lies on the axis of primitive wall '{}': no contact point",
                                    atoms.path(), s.step, s.id[i], wall.fix_id));
        if (dist > s.radius[i] * (1 + 1e-9)) {
          ++stale_forces;
          continue;
        }
        w.id.push_back(s.id[i]);
        w.wall.push_back(kPrimitiveWallIndexBase + static_cast<std::int32_t>(k));
        w.force.insert(w.force.end(), f, f + 3);
        w.point.insert(w.point.end(), point, point + 3);
      }
    }
  }

  std::vector<std::string> warnings() const {
    std::vector<std::string> out;
    for (const auto& id : unknown_wall_columns)
      out.push_back(fmt::format("{}: columns f_force_{}[1..3] hold the per-atom forces of a wall/gran fix '{}' that "
                                "the primitive walls given do not describe: its wall stress is left out",
                                atoms.path(), id, id));
    if (stale_forces > 0)
      out.push_back(fmt::format("{}: {} stored primitive-wall forces of atoms that no longer touch the wall were "
                                "dropped (LIGGGHTS keeps an atom's last wall force)",
                                atoms.path(), stale_forces));
    return out;
  }

  // The local frame matching atoms frame `atoms_header`; its header.
  FrameHeader local_header(LineReader& in, const FrameHeader& atoms_header) {
    FrameHeader h;
    if (!read_header(in, "NUMBER OF ENTRIES", "ENTRIES", h))
      throw IoError(fmt::format("{}: file ends before the frame of step {} ({}:{})", in.path(), atoms_header.step,
                                atoms.path(), atoms_header.first_line));
    if (h.step != atoms_header.step)
      in.fail_at(h.first_line, fmt::format("frame of step {} where the atoms file has step {} ({}:{}): the dumps must "
                                           "be written at the same steps",
                                           h.step, atoms_header.step, atoms.path(), atoms_header.first_line));
    return h;
  }

  std::size_t atom_row(LineReader& in, std::int64_t id, std::int64_t step) {
    const auto it = index_of.find(id);
    if (it == index_of.end()) in.fail(fmt::format("particle id {} is not in the atoms frame of step {}", id, step));
    return it->second;
  }

  void read_pairs(const FrameHeader& ah, Snapshot& s) {
    LineReader& in = *pairs;
    const FrameHeader h = local_header(in, ah);
    const auto roles = map_columns(in, h, pair_layout, "pair/gran/local");
    const auto ci = static_cast<std::size_t>(column_of(in, h, roles, Role::IdI, "first particle id (keyword 'id')"));
    const auto cj = static_cast<std::size_t>(column_of(in, h, roles, Role::IdJ, "second particle id (keyword 'id')"));
    std::array<std::size_t, 3> cf{};
    const Role fr[3] = {Role::Fx, Role::Fy, Role::Fz};
    for (int a = 0; a < 3; ++a)
      cf[a] = static_cast<std::size_t>(column_of(in, h, roles, fr[a], "contact force (keyword 'force')"));
    auto& p = s.pair_contacts;
    const auto m = static_cast<std::size_t>(h.count);
    auto make_room = [&](std::size_t rows) {
      p.i.resize(rows);
      p.j.resize(rows);
      p.force.resize(3 * rows);
      p.branch.resize(3 * rows);
    };
    make_room(0);
    seen_pairs.clear();
    for (std::size_t k = 0; k < m; ++k) {
      if (k == p.i.size()) make_room(rows_ahead(k, m));
      read_row(in, h, static_cast<std::int64_t>(k), "entries");
      const std::int64_t i = integer(in, ci, h.columns[ci]);
      const std::int64_t j = integer(in, cj, h.columns[cj]);
      if (i == j) in.fail(fmt::format("contact of particle {} with itself", i));
      seen_pairs.push_back({std::min(i, j), std::max(i, j), in.line_number()});
      const std::size_t ri = atom_row(in, i, h.step), rj = atom_row(in, j, h.step);
      p.i[k] = i;
      p.j[k] = j;
      for (int a = 0; a < 3; ++a) {
        p.force[3 * k + a] = number(in, cf[a], h.columns[cf[a]]);
        double d = s.position[3 * ri + a] - s.position[3 * rj + a];
        if (ah.periodic[a]) {
          const double len = ah.hi[a] - ah.lo[a];
          d -= len * std::round(d / len);
        }
        if (!std::isfinite(d)) in.fail(fmt::format("the branch vector of pair ({}, {}) overflows", i, j));
        p.branch[3 * k + a] = d;
      }
    }
    std::sort(seen_pairs.begin(), seen_pairs.end(), [](const PairKey& x, const PairKey& y) {
      return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.line < y.line;
    });
    for (std::size_t k = 1; k < seen_pairs.size(); ++k)
      if (seen_pairs[k].a == seen_pairs[k - 1].a && seen_pairs[k].b == seen_pairs[k - 1].b)
        in.fail_at(seen_pairs[k].line, fmt::format("pair ({}, {}) appears twice in the frame of step {} (first at line {})",
                                                   seen_pairs[k].a, seen_pairs[k].b, h.step, seen_pairs[k - 1].line));
  }

  void read_walls(const FrameHeader& ah, Snapshot& s) {
    LineReader& in = *walls;
    const FrameHeader h = local_header(in, ah);
    const auto roles = map_columns(in, h, wall_layout, "wall/gran/local");
    const auto cm = static_cast<std::size_t>(column_of(in, h, roles, Role::Mesh, "mesh index (keyword 'id')"));
    const auto cp = static_cast<std::size_t>(column_of(in, h, roles, Role::Particle, "particle id (keyword 'id')"));
    std::array<std::size_t, 3> cf{}, cx{};
    const Role fr[3] = {Role::Fx, Role::Fy, Role::Fz};
    const Role xr[3] = {Role::WallPointX, Role::WallPointY, Role::WallPointZ};
    for (int a = 0; a < 3; ++a) {
      cf[a] = static_cast<std::size_t>(column_of(in, h, roles, fr[a], "contact force (keyword 'force')"));
      cx[a] = static_cast<std::size_t>(column_of(in, h, roles, xr[a], "point on the wall (keyword 'pos')"));
    }
    auto& w = s.wall_contacts;
    const auto m = static_cast<std::size_t>(h.count);
    auto make_room = [&](std::size_t rows) {
      w.id.resize(rows);
      w.wall.resize(rows);
      w.force.resize(3 * rows);
      w.point.resize(3 * rows);
    };
    make_room(0);
    for (std::size_t k = 0; k < m; ++k) {
      if (k == w.id.size()) make_room(rows_ahead(k, m));
      read_row(in, h, static_cast<std::int64_t>(k), "entries");
      const std::int64_t id = integer(in, cp, h.columns[cp]);
      (void)atom_row(in, id, h.step);
      const std::int64_t mesh = integer(in, cm, h.columns[cm]);
      if (mesh < 0 || mesh > 1000000) in.fail(fmt::format("mesh index {} out of range", mesh));
      w.id[k] = id;
      w.wall[k] = static_cast<std::int32_t>(mesh);
      for (int a = 0; a < 3; ++a) {
        w.force[3 * k + a] = number(in, cf[a], h.columns[cf[a]]);
        w.point[3 * k + a] = number(in, cx[a], h.columns[cx[a]]);
      }
    }
  }

  void expect_end(std::optional<LineReader>& in) {
    if (!in) return;
    FrameHeader h;
    if (read_header(*in, "NUMBER OF ENTRIES", "ENTRIES", h))
      in->fail_at(h.first_line, fmt::format("frame of step {} after the last frame of the atoms file {}", h.step,
                                            atoms.path()));
  }

  bool next(Snapshot& s) {
    FrameHeader h;
    if (!read_header(atoms, "NUMBER OF ATOMS", "ATOMS", h)) {
      expect_end(pairs);
      expect_end(walls);
      return false;
    }
    s.dim = 3;
    s.step = h.step;
    if (h.time) {
      s.time = *h.time;
    } else {
      if (!(options.timestep > 0))
        atoms.fail_at(h.first_line, "the dump has no 'ITEM: TIME': give the time step (timestep > 0 s) to date it");
      s.time = static_cast<double>(h.step) * options.timestep;
    }
    read_atoms(h, s);
    s.has_contacts = pairs.has_value();
    auto& p = s.pair_contacts;
    auto& w = s.wall_contacts;
    if (pairs)
      read_pairs(h, s);
    else
      p.i.clear(), p.j.clear(), p.force.clear(), p.branch.clear();
    if (walls)
      read_walls(h, s);
    else
      w.id.clear(), w.wall.clear(), w.force.clear(), w.point.clear();
    add_primitive_contacts(s);
    return true;
  }
};

LiggghtsDumpReader::LiggghtsDumpReader(const LiggghtsDumpOptions& options) : impl_(std::make_unique<Impl>(options)) {}
LiggghtsDumpReader::~LiggghtsDumpReader() = default;
bool LiggghtsDumpReader::next(Snapshot& out) { return impl_->next(out); }
std::vector<std::string> LiggghtsDumpReader::warnings() const { return impl_->warnings(); }

std::vector<Snapshot> read_liggghts_dump(const LiggghtsDumpOptions& options) {
  LiggghtsDumpReader reader(options);
  std::vector<Snapshot> out;
  Snapshot s;
  while (reader.next(s)) out.push_back(s);
  return out;
}

}  // namespace hourglass
