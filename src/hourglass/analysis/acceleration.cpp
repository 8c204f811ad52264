#include "hourglass/analysis/acceleration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include <fmt/format.h>

#include "hourglass/analysis/least_squares.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::analysis {

AxialAccelerationAccumulator::AxialAccelerationAccumulator(AxialBinning binning) : binning_(binning) {
  if (!(binning_.bin_width > 0.0)) throw Error("acceleration bins: bin width must be positive");
  if (binning_.n_bins == 0) throw Error("acceleration bins: need at least one bin");
  if (binning_.dim != 2 && binning_.dim != 3) throw Error("acceleration bins: dim must be 2 or 3");
  sums_.sum.assign(binning_.n_bins, 0.0);
  sums_.sum_sq.assign(binning_.n_bins, 0.0);
  sums_.count.assign(binning_.n_bins, 0);
  sums_.speed.assign(binning_.n_bins, 0.0);
  sums_.speed_sq.assign(binning_.n_bins, 0.0);
}

void AxialAccelerationAccumulator::restore(const Sums& s) {
  const std::size_t nb = binning_.n_bins;
  if (s.sum.size() < nb || s.sum_sq.size() < nb || s.count.size() < nb || s.speed.size() < nb || s.speed_sq.size() < nb)
    throw Error("acceleration sums: " + std::to_string(s.count.size()) + " bins stored, " + std::to_string(nb) + " needed");
  sums_.sum.assign(s.sum.begin(), s.sum.begin() + static_cast<std::ptrdiff_t>(nb));
  sums_.sum_sq.assign(s.sum_sq.begin(), s.sum_sq.begin() + static_cast<std::ptrdiff_t>(nb));
  sums_.count.assign(s.count.begin(), s.count.begin() + static_cast<std::ptrdiff_t>(nb));
  sums_.speed.assign(s.speed.begin(), s.speed.begin() + static_cast<std::ptrdiff_t>(nb));
  sums_.speed_sq.assign(s.speed_sq.begin(), s.speed_sq.begin() + static_cast<std::ptrdiff_t>(nb));
  sums_.pairs = s.pairs;
  sums_.rejected = s.rejected;
}

std::size_t AxialAccelerationAccumulator::add_pair(std::span<const std::int64_t> id_a,
                                                   std::span<const double> pos_a, std::span<const double> vel_a,
                                                   std::span<const std::int64_t> id_b,
                                                   std::span<const double> pos_b, std::span<const double> vel_b,
                                                   double dt) {
  if (!(dt > 0.0)) throw Error("acceleration: the snapshot interval must be positive");
  if (pos_a.size() != 3 * id_a.size() || vel_a.size() != 3 * id_a.size() || pos_b.size() != 3 * id_b.size() ||
      vel_b.size() != 3 * id_b.size())
    throw Error("acceleration: positions and velocities need 3 values per grain");
  std::unordered_map<std::int64_t, std::size_t> index_b;
  index_b.reserve(id_b.size());
  for (std::size_t n = 0; n < id_b.size(); ++n) index_b.emplace(id_b[n], n);

  const double w = binning_.bin_width, half = 0.5 * w;
  std::size_t added = 0;
  for (std::size_t n = 0; n < id_a.size(); ++n) {
    const auto found = index_b.find(id_a[n]);
    if (found == index_b.end()) continue;
    const std::size_t m = found->second;
    const double xa = pos_a[3 * n], ya = pos_a[3 * n + 1], za = pos_a[3 * n + 2];
    const double xb = pos_b[3 * m], yb = pos_b[3 * m + 1], zb = pos_b[3 * m + 2];
    const double vza = vel_a[3 * n + 2], vzb = vel_b[3 * m + 2];
    // The trapezoid of the velocities predicts the displacement to O(a dt^2); a jump of more than a
    // bin means the grain left and came back in between.
    const double expected = 0.5 * (vza + vzb) * dt;
    if (std::abs((zb - za) - expected) > w) {
      ++sums_.rejected;
      continue;
    }
    const double x = 0.5 * (xa + xb), y = 0.5 * (ya + yb), z = 0.5 * (za + zb);
    if (std::abs(x - binning_.axis_x) >= half) continue;
    if (binning_.dim == 3 && std::abs(y - binning_.axis_y) >= half) continue;
    const double level = (z - binning_.z_bottom) / w;
    if (level < 0.0 || level >= static_cast<double>(binning_.n_bins)) continue;
    const auto bin = static_cast<std::size_t>(level);
    const double a = -(vzb - vza) / dt;
    sums_.sum[bin] += a;
    sums_.sum_sq[bin] += a * a;
    const double u = -0.5 * (vza + vzb);
    sums_.speed[bin] += u;
    sums_.speed_sq[bin] += u * u;
    ++sums_.count[bin];
    ++added;
  }
  ++sums_.pairs;
  return added;
}

AccelerationProfile AxialAccelerationAccumulator::profile() const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  AccelerationProfile p;
  const std::size_t nb = binning_.n_bins;
  p.z.resize(nb);
  p.mean.assign(nb, nan);
  p.error.assign(nb, nan);
  p.speed.assign(nb, nan);
  p.speed_error.assign(nb, nan);
  p.count = sums_.count;
  for (std::size_t b = 0; b < nb; ++b) {
    p.z[b] = binning_.z_bottom + (static_cast<double>(b) + 0.5) * binning_.bin_width;
    const auto n = static_cast<double>(sums_.count[b]);
    if (sums_.count[b] == 0) continue;
    p.mean[b] = sums_.sum[b] / n;
    p.speed[b] = sums_.speed[b] / n;
    if (sums_.count[b] < 2) continue;
    const double variance = std::max(0.0, (sums_.sum_sq[b] - n * p.mean[b] * p.mean[b]) / (n - 1.0));
    p.error[b] = std::sqrt(variance / n);
    const double speed_variance = std::max(0.0, (sums_.speed_sq[b] - n * p.speed[b] * p.speed[b]) / (n - 1.0));
    p.speed_error[b] = std::sqrt(speed_variance / n);
  }
  return p;
}

const SnapshotPairing::Kept* SnapshotPairing::partner(double time) const {
  const Kept* best = nullptr;
  for (const auto& k : kept_)
    if (std::abs(time - k.time - dt_) < 0.1 * dt_ &&
        (!best || std::abs(time - k.time - dt_) < std::abs(time - best->time - dt_)))
      best = &k;
  return best;
}

void SnapshotPairing::keep(Kept snapshot) {
  kept_.push_back(std::move(snapshot));
  while (!kept_.empty() && kept_.front().time < kept_.back().time - 1.5 * dt_) kept_.pop_front();
}

GammaResult integrate_gamma(std::span<const double> h, std::span<const double> f, std::span<const double> sigma,
                            const GammaOptions& options) {
  if (h.size() != f.size() || sigma.size() != f.size())
    throw Error("integrate_gamma: h, a/g and errors differ in length");
  // Bins come in height order; anything else is a mix-up of arrays (e.g. h reversed, a/g not),
  // which sorting would hide.
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (!std::isfinite(h[i])) throw Error(fmt::format("integrate_gamma: h[{}] = {:g} is not finite", i, h[i]));
    if (i > 0 && !(h[i] > h[i - 1]))
      throw Error(fmt::format("integrate_gamma: h must increase strictly (h[{}] = {:g} after h[{}] = {:g}); give the "
                              "bins in height order", i, h[i], i - 1, h[i - 1]));
  }
  std::vector<std::size_t> usable;
  for (std::size_t i = 0; i < h.size(); ++i)
    if (std::isfinite(h[i]) && std::isfinite(f[i]) && std::isfinite(sigma[i]) && sigma[i] >= 0.0 && h[i] >= 0.0)
      usable.push_back(i);
  if (usable.size() < 2) throw Error("integrate_gamma: fewer than two bins hold a measured acceleration");

  // Cut: the first bin from which `consecutive` bins in a row are below noise.
  const std::size_t need = std::max<std::size_t>(1, options.consecutive);
  std::size_t end = usable.size();  // one past the last bin integrated
  for (std::size_t k = 0; k + need <= usable.size(); ++k) {
    bool all_noise = true;
    for (std::size_t q = k; q < k + need; ++q) {
      const std::size_t i = usable[q];
      if (!(f[i] < options.n_sigma * sigma[i])) all_noise = false;
    }
    if (all_noise) {
      end = std::max<std::size_t>(k + 1, 2);  // include the first noise bin as the closing node
      break;
    }
  }

  GammaResult out;
  std::vector<double> weight(end, 0.0);
  // F constant from h = 0 to the first centre, then trapezoids between centres.
  weight[0] += h[usable[0]];
  for (std::size_t k = 0; k + 1 < end; ++k) {
    const double span = h[usable[k + 1]] - h[usable[k]];
    weight[k] += 0.5 * span;
    weight[k + 1] += 0.5 * span;
  }
  double variance = 0.0;
  for (std::size_t k = 0; k < end; ++k) {
    const std::size_t i = usable[k];
    out.gamma += weight[k] * f[i];
    variance += weight[k] * weight[k] * sigma[i] * sigma[i];
  }
  out.error = std::sqrt(variance);
  out.h_cut = h[usable[end - 1]];
  out.bins_used = end;
  for (std::size_t k = end; k < usable.size(); ++k) {
    const std::size_t i0 = usable[k - 1], i1 = usable[k];
    out.tail_beyond_cut += 0.5 * (h[i1] - h[i0]) * (f[i0] + f[i1]);
  }
  return out;
}

SpeedIdentity gamma_from_axis_speeds(const AccelerationProfile& p, double g, double radius, double z_bottom) {
  if (!(g > 0.0) || !(radius > 0.0)) throw Error("gamma from axis speeds: g and R must be positive");
  std::vector<std::size_t> usable;
  for (std::size_t b = 0; b < p.z.size(); ++b)
    if (p.count[b] >= 2 && std::isfinite(p.speed[b]) && std::isfinite(p.speed_error[b])) usable.push_back(b);
  if (usable.size() < 3 || usable[0] != 0 || usable[1] != 1 || usable[2] != 2)
    throw Error("gamma from axis speeds: the three lowest bins need two samples each");
  SpeedIdentity out;
  // Lagrange weights of the quadratic through the first three centres, at the outlet plane.
  double u0 = 0.0, var0 = 0.0;
  for (int i = 0; i < 3; ++i) {
    double w = 1.0;
    for (int j = 0; j < 3; ++j)
      if (j != i) w *= (z_bottom - p.z[static_cast<std::size_t>(j)]) / (p.z[static_cast<std::size_t>(i)] - p.z[static_cast<std::size_t>(j)]);
    u0 += w * p.speed[static_cast<std::size_t>(i)];
    var0 += w * w * p.speed_error[static_cast<std::size_t>(i)] * p.speed_error[static_cast<std::size_t>(i)];
  }
  const std::size_t top = usable.back();
  out.u_outlet = u0;
  out.u_outlet_error = std::sqrt(var0);
  out.u_top = p.speed[top];
  out.u_top_error = p.speed_error[top];
  out.h_top = (p.z[top] - z_bottom) / radius;
  out.gamma = (u0 * u0 - out.u_top * out.u_top) / (2.0 * g * radius);
  out.error = std::hypot(u0 * out.u_outlet_error, out.u_top * out.u_top_error) / (g * radius);
  return out;
}

OutletVelocityPrediction predicted_outlet_velocity(double gamma, double gamma_error, double g, double radius) {
  if (!(gamma > 0.0) || !(g > 0.0) || !(radius > 0.0))
    throw Error("predicted outlet velocity: gamma, g and R must be positive");
  OutletVelocityPrediction p;
  p.v = std::sqrt(2.0 * gamma * g * radius);
  p.error = p.v * gamma_error / (2.0 * gamma);
  return p;
}

GammaFromVelocities gamma_from_outlet_velocities(std::span<const double> radius, std::span<const double> v,
                                                 std::span<const double> v_error, double g) {
  if (radius.size() != v.size() || (!v_error.empty() && v_error.size() != v.size()))
    throw Error("gamma from outlet velocities: R, v_c and errors differ in length");
  std::vector<double> design(radius.size()), y(radius.size()), sigma;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    design[i] = 2.0 * g * radius[i];
    y[i] = v[i] * v[i];
    if (!v_error.empty()) sigma.push_back(std::max(2.0 * std::abs(v[i]) * v_error[i], 1e-300));
  }
  auto fit = linear_least_squares(design, 1, y, sigma);
  GammaFromVelocities out;
  out.gamma = fit.parameters[0];
  out.reduced_chi2 = fit.reduced_chi2();
  out.error = fit.errors[0] * (sigma.empty() ? 1.0 : std::sqrt(std::max(1.0, out.reduced_chi2)));
  return out;
}

}  // namespace hourglass::analysis
