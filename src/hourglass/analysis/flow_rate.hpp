#pragma once
// The steady mass flow rate from a run's discharge log (DIR/discharge.csv): the slope of the
// cumulative discharged mass over the steady window, with an error bar from block slopes.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace hourglass::analysis {

// The columns of discharge.csv (SI; discharged_* cumulative since the outlet opened).
struct DischargeLog {
  std::vector<double> time;               // [s]
  std::vector<std::int64_t> step;
  std::vector<double> discharged_mass;    // [kg]
  std::vector<double> discharged_count;
  std::vector<double> column_height;      // [m]
  std::vector<double> kinetic_energy;     // [J]
  std::vector<double> contacts;
  std::size_t size() const { return time.size(); }
};

// Reads discharge.csv by column name (order free). Throws IoError naming file and line on a
// missing column, a malformed number or a row of the wrong width.
DischargeLog read_discharge_log(const std::string& path);
DischargeLog parse_discharge_log(const std::string& text, const std::string& name);

struct FlowRate {
  double rate = 0.0;             // [kg/s] least-squares slope of mass against time in the window
  double error = 0.0;            // [kg/s] standard error from the scatter of the block rates
  double regression_error = 0.0; // [kg/s] textbook slope error; too small for correlated residuals
  std::vector<double> block_rates;
  double t_begin = 0.0, t_end = 0.0;
  std::size_t samples = 0;
};

// The window is [t_begin, t_end] (t_end <= t_begin means "to the end of the log"). `n_blocks`
// consecutive sub-windows each give a rate (mass difference over time difference, interpolated at
// the block edges); the error is their standard deviation over sqrt(n_blocks).
FlowRate steady_flow_rate(std::span<const double> time, std::span<const double> cumulative_mass, double t_begin,
                          double t_end, std::size_t n_blocks = 8);

}  // namespace hourglass::analysis
