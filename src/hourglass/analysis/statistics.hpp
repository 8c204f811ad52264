#pragma once
// Means, standard errors and block averages: the error bars every analysis result carries.
#include <cstddef>
#include <span>
#include <vector>

namespace hourglass::analysis {

struct MeanError {
  double mean = 0.0;
  double error = 0.0;  // standard error of the mean (NaN with fewer than two samples)
  std::size_t count = 0;
};

// Mean and standard error of independent samples.
MeanError mean_with_error(std::span<const double> samples);

// Splits a time series into `n_blocks` consecutive blocks of (nearly) equal length and returns the
// mean of each block. Block means of a correlated series become independent once a block is much
// longer than the correlation time, so their scatter gives an honest error bar.
std::vector<double> block_means(std::span<const double> series, std::size_t n_blocks);

// mean_with_error over block_means: the error bar of the mean of a correlated series.
MeanError block_average(std::span<const double> series, std::size_t n_blocks);

}  // namespace hourglass::analysis
