#include "hourglass/analysis/flow_rate.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "hourglass/analysis/least_squares.hpp"
#include "hourglass/analysis/statistics.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::analysis {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

double parse_number(const std::string& cell, const std::string& where) {
  try {
    std::size_t used = 0;
    const double v = std::stod(cell, &used);
    if (used != cell.size()) throw std::invalid_argument("trailing");
    return v;
  } catch (const std::exception&) {
    throw IoError(where + ": '" + cell + "' is not a number");
  }
}

// Mass at time t by linear interpolation in a sorted series.
double interpolate(std::span<const double> t, std::span<const double> m, double at) {
  const auto it = std::lower_bound(t.begin(), t.end(), at);
  if (it == t.begin()) return m.front();
  if (it == t.end()) return m.back();
  const auto k = static_cast<std::size_t>(it - t.begin());
  const double f = (at - t[k - 1]) / (t[k] - t[k - 1]);
  return m[k - 1] + f * (m[k] - m[k - 1]);
}

}  // namespace

DischargeLog parse_discharge_log(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    header = split_csv(line);
    break;
  }
  if (header.empty()) throw IoError(name + ": empty discharge log (no header line)");
  const char* required[] = {"time", "step", "discharged_mass", "discharged_count", "column_height",
                            "kinetic_energy", "contacts"};
  std::map<std::string, std::size_t> column;
  for (std::size_t c = 0; c < header.size(); ++c) column[header[c]] = c;
  for (const char* key : required)
    if (!column.count(key))
      throw IoError(name + ": line " + std::to_string(line_no) + ": the header lacks the column '" + key + "'");
  DischargeLog log;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const auto cells = split_csv(line);
    const std::string where = name + ": line " + std::to_string(line_no);
    if (cells.size() != header.size())
      throw IoError(where + ": " + std::to_string(cells.size()) + " fields, the header has " +
                    std::to_string(header.size()));
    auto get = [&](const char* key) { return parse_number(cells[column[key]], where); };
    log.time.push_back(get("time"));
    log.step.push_back(static_cast<std::int64_t>(get("step")));
    log.discharged_mass.push_back(get("discharged_mass"));
    log.discharged_count.push_back(get("discharged_count"));
    log.column_height.push_back(get("column_height"));
    log.kinetic_energy.push_back(get("kinetic_energy"));
    log.contacts.push_back(get("contacts"));
    if (log.time.size() > 1 && !(log.time.back() > log.time[log.time.size() - 2]))
      throw IoError(where + ": time does not increase");
  }
  return log;
}

DischargeLog read_discharge_log(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw IoError(path + ": cannot open the discharge log");
  std::stringstream text;
  text << file.rdbuf();
  return parse_discharge_log(text.str(), path);
}

FlowRate steady_flow_rate(std::span<const double> time, std::span<const double> mass, double t_begin, double t_end,
                          std::size_t n_blocks) {
  if (time.size() != mass.size()) throw Error("flow rate: time and mass differ in length");
  if (time.size() < 3) throw Error("flow rate: the discharge log has fewer than 3 rows");
  for (std::size_t k = 1; k < time.size(); ++k)
    if (!(time[k] > time[k - 1])) throw Error("flow rate: time must increase strictly");
  if (t_end <= t_begin) t_end = time.back();
  t_begin = std::max(t_begin, time.front());
  t_end = std::min(t_end, time.back());
  std::vector<double> t, m;
  for (std::size_t k = 0; k < time.size(); ++k)
    if (time[k] >= t_begin && time[k] <= t_end) {
      t.push_back(time[k]);
      m.push_back(mass[k]);
    }
  if (t.size() < std::max<std::size_t>(3, n_blocks + 1))
    throw Error("flow rate: the steady window [" + std::to_string(t_begin) + ", " + std::to_string(t_end) +
                "] s holds " + std::to_string(t.size()) + " log rows; need at least " +
                std::to_string(std::max<std::size_t>(3, n_blocks + 1)));
  FlowRate out;
  out.t_begin = t_begin;
  out.t_end = t_end;
  out.samples = t.size();
  const auto line = straight_line_fit(t, m);
  out.rate = line.parameters[1];
  out.regression_error = line.errors[1];
  if (n_blocks >= 2) {
    const double span = (t.back() - t.front()) / static_cast<double>(n_blocks);
    for (std::size_t b = 0; b < n_blocks; ++b) {
      const double ta = t.front() + static_cast<double>(b) * span, tb = ta + span;
      out.block_rates.push_back((interpolate(t, m, tb) - interpolate(t, m, ta)) / span);
    }
    out.error = mean_with_error(out.block_rates).error;
  } else {
    out.error = out.regression_error;
  }
  return out;
}

}  // namespace hourglass::analysis
