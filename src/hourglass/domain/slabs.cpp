#include "hourglass/domain/slabs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace hourglass::domain {

int Slabs::owner(double z) const {
  // The last cut at or below z (cuts[0] = -inf); a NaN height goes to rank 0, whose watchdog names it.
  const auto it = std::upper_bound(cuts.begin() + 1, cuts.end() - 1, z);
  return std::isnan(z) ? 0 : static_cast<int>(it - cuts.begin()) - 1;
}

Slabs choose_slabs(const std::vector<double>& z, int ranks, double reach) {
  Slabs s;
  const double inf = std::numeric_limits<double>::infinity();
  s.cuts.assign(static_cast<std::size_t>(ranks) + 1, inf);
  s.cuts[0] = -inf;
  const std::size_t n = z.size();
  if (ranks <= 1 || n == 0) return s;  // no grains: rank 0's slab is everything
  const double lo = z.front(), hi = z.back();
  // Inner slabs 1 .. ranks - 2 need `reach` each between the lowest and highest grain.
  const double need = (ranks - 2) * reach;
  if (ranks > 2 && !(hi - lo > need)) {
    std::ostringstream msg;
    msg << ranks << " ranks cannot hold this domain: its grains span " << (hi - lo) << " m along z, and each of the "
        << ranks - 2 << " inner slabs must be at least the interaction range 2 r_max + skin = " << reach
        << " m thick (" << need << " m in all); use at most " << (reach > 0.0 ? static_cast<int>((hi - lo) / reach) + 1 : 2)
        << " ranks";
    throw DomainError(msg.str());
  }
  for (int r = 1; r < ranks; ++r) {
    const std::size_t k = std::min(n - 1, static_cast<std::size_t>(r) * n / static_cast<std::size_t>(ranks));
    double cut = z[k];
    if (r >= 2) cut = std::max(cut, s.cuts[static_cast<std::size_t>(r) - 1] + reach);  // slab r - 1 is inner
    s.cuts[static_cast<std::size_t>(r)] = cut;
  }
  // Cuts pushed up past the top grain: pull them back from the top so that every inner slab keeps
  // its reach (the top slab, open above, may then hold fewer grains).
  for (int r = ranks - 1; r >= 1; --r) {
    const double limit = (r == ranks - 1 ? hi + 0.5 * reach : s.cuts[static_cast<std::size_t>(r) + 1] - reach);
    s.cuts[static_cast<std::size_t>(r)] = std::min(s.cuts[static_cast<std::size_t>(r)], limit);
  }
  return s;
}

}  // namespace hourglass::domain
