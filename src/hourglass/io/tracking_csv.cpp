#include "hourglass/io/tracking_csv.hpp"

#include <cctype>
#include <cmath>
#include <optional>
#include <unordered_map>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/text_lines.hpp"

namespace hourglass {

using io_detail::LineReader;

namespace {

struct Frame {
  std::int64_t number = 0;
  double time = 0.0;
  std::size_t first_line = 0;
  std::vector<std::int64_t> id;
  std::vector<double> x, y, vx, vy;
  std::vector<std::size_t> line;
  std::unordered_map<std::int64_t, std::size_t> index;
};

struct Row {
  std::int64_t frame = 0, id = 0;
  double time = 0, x = 0, y = 0, vx = 0, vy = 0;
  std::size_t line = 0;
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

struct TrackingCsvReader::Impl {
  TrackingCsvOptions options;
  LineReader in;
  std::vector<std::string> header;
  int c_frame = -1, c_time = -1, c_id = -1, c_x = -1, c_y = -1, c_vx = -1, c_vy = -1;
  bool has_velocity = false;
  std::optional<Row> pending;  // first row of the next frame, already read
  bool at_end = false;
  std::optional<Frame> prev, cur, nxt;
  std::vector<std::string> warnings;
  std::size_t isolated = 0, one_sided = 0;
  bool summarised = false;
  std::vector<std::string_view> fields;
  std::string text;

  explicit Impl(const TrackingCsvOptions& o) : options(o), in(o.path) {
    auto positive = [&](double v, const char* name, const char* unit) {
      if (!(v > 0) || !std::isfinite(v))
        throw IoError(fmt::format("{}: reader option {} must be > 0 {} (got {})", o.path, name, unit, v));
    };
    positive(o.particle_radius, "particle_radius", "m");
    positive(o.particle_mass, "particle_mass", "kg");
    positive(o.length_scale, "length_scale", "m per file unit");
    positive(o.time_scale, "time_scale", "s per file unit");
    read_header();
    cur = read_frame();
    if (cur) nxt = read_frame();
  }

  bool content_line() {
    while (in.next(text)) {
      const auto t = io_detail::trim(text);
      if (t.empty() || t.front() == '#') continue;
      return true;
    }
    return false;
  }

  // Spreadsheets write a byte-order mark before the header and may quote fields.
  void split_fields() {
    if (in.line_number() == 1 && text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
    io_detail::split_commas(text, fields);
    for (auto& f : fields)
      if (f.size() >= 2 && f.front() == '"' && f.back() == '"') f = f.substr(1, f.size() - 2);
  }

  void read_header() {
    if (!content_line()) in.fail("empty file: expected a header line naming the columns frame, time, id, x, y");
    split_fields();
    std::vector<std::string> ignored;
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string name = lower(fields[c]);
      for (std::size_t d = 0; d < header.size(); ++d)
        if (header[d] == name) in.fail(fmt::format("column '{}' appears twice in the header", name));
      header.push_back(name);
      int* slot = name == "frame" ? &c_frame
                  : name == "time" ? &c_time
                  : name == "id"   ? &c_id
                  : name == "x"    ? &c_x
                  : name == "y"    ? &c_y
                  : name == "vx"   ? &c_vx
                  : name == "vy"   ? &c_vy
                                   : nullptr;
      if (slot != nullptr)
        *slot = static_cast<int>(c);
      else
        ignored.push_back(name.empty() ? "(unnamed)" : name);
    }
    for (auto [c, name] : {std::pair{c_frame, "frame"}, {c_time, "time"}, {c_id, "id"}, {c_x, "x"}, {c_y, "y"}})
      if (c < 0)
        in.fail(fmt::format("header has no column '{}' (required: frame, time, id, x, y; optional: vx, vy)", name));
    if ((c_vx < 0) != (c_vy < 0)) in.fail("header has only one of vx, vy: give both or neither");
    has_velocity = c_vx >= 0;
    if (!ignored.empty()) {
      std::string list;
      for (const auto& s : ignored) list += (list.empty() ? "" : ", ") + s;
      warnings.push_back(fmt::format("{}: columns ignored: {}", in.path(), list));
    }
  }

  double number(int c, const char* name) {
    const auto f = fields[static_cast<std::size_t>(c)];
    if (f.empty()) in.fail(fmt::format("column '{}' is empty", name));
    double v = 0;
    if (!io_detail::parse_double(f, v)) in.fail(fmt::format("column '{}': '{}' is not a finite number", name, f));
    return v;
  }
  std::int64_t integer(int c, const char* name) {
    const auto f = fields[static_cast<std::size_t>(c)];
    if (f.empty()) in.fail(fmt::format("column '{}' is empty", name));
    std::int64_t v = 0;
    if (!io_detail::parse_integer(f, v)) in.fail(fmt::format("column '{}': '{}' is not an integer", name, f));
    return v;
  }

  std::optional<Row> read_row() {
    if (!content_line()) return std::nullopt;
    split_fields();
    if (fields.size() != header.size())
      in.fail(fmt::format("expected {} fields as in the header, found {}", header.size(), fields.size()));
    Row r;
    r.line = in.line_number();
    r.frame = integer(c_frame, "frame");
    r.id = integer(c_id, "id");
    // A finite value times a finite scale can still overflow.
    auto scaled = [&](int c, const char* name, double scale) {
      const double v = number(c, name) * scale;
      if (!std::isfinite(v)) in.fail(fmt::format("column '{}': the value in SI units overflows", name));
      return v;
    };
    r.time = scaled(c_time, "time", options.time_scale);
    r.x = scaled(c_x, "x", options.length_scale);
    r.y = scaled(c_y, "y", options.length_scale);
    if (has_velocity) {
      const double v_scale = options.length_scale / options.time_scale;
      r.vx = scaled(c_vx, "vx", v_scale);
      r.vy = scaled(c_vy, "vy", v_scale);
    }
    return r;
  }

  std::optional<Frame> read_frame() {
    if (!pending && !at_end) {
      pending = read_row();
      if (!pending) at_end = true;
    }
    if (!pending) return std::nullopt;
    Frame f;
    f.number = pending->frame;
    f.time = pending->time;
    f.first_line = pending->line;
    const std::optional<Frame>& before = nxt ? nxt : cur;  // the frame read last
    if (before) {
      if (f.number <= before->number)
        in.fail_at(f.first_line, fmt::format("frame {} after frame {} (line {}): rows must be grouped by frame with "
                                             "frames increasing",
                                             f.number, before->number, before->first_line));
      if (!(f.time > before->time))
        in.fail_at(f.first_line, fmt::format("time of frame {} is not after that of frame {} (line {})", f.number,
                                             before->number, before->first_line));
    }
    while (pending && pending->frame == f.number) {
      const Row& r = *pending;
      if (r.time != f.time)
        in.fail_at(r.line, fmt::format("time differs from that of the first row of frame {} (line {})", f.number,
                                       f.first_line));
      const auto [it, fresh] = f.index.emplace(r.id, f.id.size());
      if (!fresh)
        in.fail_at(r.line, fmt::format("id {} appears twice in frame {} (first at line {})", r.id, f.number,
                                       f.line[it->second]));
      f.id.push_back(r.id);
      f.x.push_back(r.x);
      f.y.push_back(r.y);
      f.vx.push_back(r.vx);
      f.vy.push_back(r.vy);
      f.line.push_back(r.line);
      pending = read_row();
      if (!pending) at_end = true;
    }
    return f;
  }

  void emit(const Frame& f, Snapshot& s) {
    s.dim = 2;
    s.step = f.number;
    s.time = f.time;
    s.has_contacts = false;
    s.angular_velocity.clear();
    s.pair_contacts = {};
    s.wall_contacts = {};
    s.id.clear();
    s.position.clear();
    s.velocity.clear();
    s.radius.clear();
    s.mass.clear();
    const Frame* before = prev && prev->number == f.number - 1 ? &*prev : nullptr;
    const Frame* after = nxt && nxt->number == f.number + 1 ? &*nxt : nullptr;
    std::vector<std::int64_t> lone;
    std::size_t first_lone_line = 0;
    for (std::size_t k = 0; k < f.id.size(); ++k) {
      double vx = f.vx[k], vy = f.vy[k];
      if (!has_velocity) {
        const std::size_t none = static_cast<std::size_t>(-1);
        std::size_t kb = none, ka = none;
        if (before) {
          const auto it = before->index.find(f.id[k]);
          if (it != before->index.end()) kb = it->second;
        }
        if (after) {
          const auto it = after->index.find(f.id[k]);
          if (it != after->index.end()) ka = it->second;
        }
        if (kb != none && ka != none) {
          const double dt = after->time - before->time;
          vx = (after->x[ka] - before->x[kb]) / dt;
          vy = (after->y[ka] - before->y[kb]) / dt;
        } else if (ka != none) {
          const double dt = after->time - f.time;
          vx = (after->x[ka] - f.x[k]) / dt;
          vy = (after->y[ka] - f.y[k]) / dt;
          ++one_sided;
        } else if (kb != none) {
          const double dt = f.time - before->time;
          vx = (f.x[k] - before->x[kb]) / dt;
          vy = (f.y[k] - before->y[kb]) / dt;
          ++one_sided;
        } else {
          ++isolated;
          if (lone.empty()) first_lone_line = f.line[k];
          lone.push_back(f.id[k]);
          if (options.isolated == IsolatedDetections::fail)
            in.fail_at(f.line[k], fmt::format("id {} in frame {} has no detection in frames {} and {}: no velocity "
                                              "can be computed (isolated detections policy: fail)",
                                              f.id[k], f.number, f.number - 1, f.number + 1));
          if (options.isolated == IsolatedDetections::drop) continue;
          vx = vy = 0.0;
        }
      }
      if (!std::isfinite(vx) || !std::isfinite(vy))
        in.fail_at(f.line[k], fmt::format("id {} in frame {}: the velocity differenced along its track overflows",
                                          f.id[k], f.number));
      s.id.push_back(f.id[k]);
      s.position.insert(s.position.end(), {f.x[k], f.y[k], 0.0});
      s.velocity.insert(s.velocity.end(), {vx, vy, 0.0});
      s.radius.push_back(options.particle_radius);
      s.mass.push_back(options.particle_mass);
    }
    if (!lone.empty()) {
      std::string ids;
      for (std::size_t k = 0; k < lone.size() && k < 10; ++k) ids += fmt::format("{}{}", k ? " " : "", lone[k]);
      if (lone.size() > 10) ids += " ...";
      warnings.push_back(fmt::format("{}:{}: frame {}: {} detection(s) alone in their track segment (ids {}): {}",
                                     in.path(), first_lone_line, f.number, lone.size(), ids,
                                     options.isolated == IsolatedDetections::drop ? "dropped"
                                                                                 : "kept with velocity 0"));
    }
  }

  bool next(Snapshot& s) {
    if (!cur) {
      if (!summarised && one_sided > 0)
        warnings.push_back(fmt::format("{}: {} detection(s) got a one-sided velocity difference (track ends or gaps)",
                                       in.path(), one_sided));
      summarised = true;
      return false;
    }
    emit(*cur, s);
    prev = std::move(cur);
    cur = std::move(nxt);
    nxt.reset();
    if (cur) nxt = read_frame();
    return true;
  }
};

TrackingCsvReader::TrackingCsvReader(const TrackingCsvOptions& options) : impl_(std::make_unique<Impl>(options)) {}
TrackingCsvReader::~TrackingCsvReader() = default;
bool TrackingCsvReader::next(Snapshot& out) { return impl_->next(out); }
const std::vector<std::string>& TrackingCsvReader::warnings() const { return impl_->warnings; }
std::size_t TrackingCsvReader::isolated_count() const { return impl_->isolated; }
std::size_t TrackingCsvReader::one_sided_count() const { return impl_->one_sided; }

std::vector<Snapshot> read_tracking_csv(const TrackingCsvOptions& options, std::vector<std::string>* warnings) {
  TrackingCsvReader reader(options);
  std::vector<Snapshot> out;
  Snapshot s;
  while (reader.next(s)) out.push_back(s);
  if (warnings != nullptr) *warnings = reader.warnings();
  return out;
}

}  // namespace hourglass
