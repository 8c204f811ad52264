#include "hourglass/dem/species.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "hourglass/core/rng.hpp"

namespace hourglass::dem {

std::vector<double> number_fractions_from_mass(const std::vector<double>& mass_fractions,
                                               const std::vector<double>& densities) {
  std::vector<double> p(mass_fractions.size());
  double norm = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) norm += p[k] = mass_fractions[k] / densities[k];
  for (double& q : p) q /= norm;
  return p;
}

std::vector<std::uint16_t> assign_species(const std::vector<double>& number_fractions, std::uint64_t seed,
                                          std::size_t count) {
  std::vector<std::uint16_t> out(count, 0);
  const std::size_t S = number_fractions.size();
  if (S <= 1) return out;
  std::vector<std::size_t> n(S);
  std::vector<double> rest(S);
  std::size_t given = 0;
  for (std::size_t k = 0; k < S; ++k) {
    const double want = number_fractions[k] * static_cast<double>(count);
    n[k] = static_cast<std::size_t>(std::floor(want));
    rest[k] = want - static_cast<double>(n[k]);
    given += n[k];
  }
  std::vector<std::size_t> by_rest(S);
  std::iota(by_rest.begin(), by_rest.end(), std::size_t{0});
  std::stable_sort(by_rest.begin(), by_rest.end(), [&](std::size_t a, std::size_t b) { return rest[a] > rest[b]; });
  for (std::size_t u = 0; given < count; ++u, ++given) ++n[by_rest[u % S]];
  std::size_t at = 0;
  for (std::size_t k = 0; k < S; ++k)
    for (std::size_t c = 0; c < n[k]; ++c) out[at++] = static_cast<std::uint16_t>(k);
  Rng rng(seed ^ 0x7370656369657331ULL);  // "species1": a stream apart from the fill's and the radii's
  for (std::size_t k = count; k > 1; --k) {  // Fisher-Yates
    const std::size_t j = static_cast<std::size_t>(rng.next_u64() % k);
    std::swap(out[k - 1], out[j]);
  }
  return out;
}

}  // namespace hourglass::dem
