#include "hourglass/analysis/statistics.hpp"

#include <cmath>
#include <limits>

#include "hourglass/core/error.hpp"

namespace hourglass::analysis {

MeanError mean_with_error(std::span<const double> samples) {
  MeanError out;
  out.count = samples.size();
  if (samples.empty()) {
    out.mean = std::numeric_limits<double>::quiet_NaN();
    out.error = out.mean;
    return out;
  }
  double sum = 0.0;
  for (double s : samples) sum += s;
  out.mean = sum / static_cast<double>(samples.size());
  if (samples.size() < 2) {
    out.error = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  double squares = 0.0;
  for (double s : samples) squares += (s - out.mean) * (s - out.mean);
  const double n = static_cast<double>(samples.size());
  out.error = std::sqrt(squares / (n - 1.0) / n);
  return out;
}

std::vector<double> block_means(std::span<const double> series, std::size_t n_blocks) {
  if (n_blocks == 0 || n_blocks > series.size())
    throw Error("block_means: need between 1 and " + std::to_string(series.size()) +
                " blocks, got " + std::to_string(n_blocks));
  std::vector<double> means(n_blocks, 0.0);
  for (std::size_t b = 0; b < n_blocks; ++b) {
    const std::size_t begin = b * series.size() / n_blocks;
    const std::size_t end = (b + 1) * series.size() / n_blocks;
    double sum = 0.0;
    for (std::size_t k = begin; k < end; ++k) sum += series[k];
    means[b] = sum / static_cast<double>(end - begin);
  }
  return means;
}

MeanError block_average(std::span<const double> series, std::size_t n_blocks) {
  const auto means = block_means(series, n_blocks);
  return mean_with_error(means);
}

}  // namespace hourglass::analysis
