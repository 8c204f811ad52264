#include "hourglass/dem/canonical_state.hpp"

#include <algorithm>
#include <array>
#include <numeric>
#include <stdexcept>
#include <tuple>

namespace hourglass::dem {

namespace {
constexpr int W = kHistoryWidth;
}  // namespace

StatePiece piece_of(const EngineState& s) {
  StatePiece out;
  out.time = s.time; out.time_origin = s.time_origin;
  out.step = s.step; out.step_origin = s.step_origin; out.rebuilds = s.rebuilds;
  out.ready = s.ready; out.rebuild_pending = s.rebuild_pending;
  const ParticleStore& p = s.particles;
  const std::size_t n = p.n_owned;
  ParticleStore& g = out.grains;
  g.id.assign(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(n));
  g.motion.assign(p.motion.begin(), p.motion.begin() + static_cast<std::ptrdiff_t>(n));
  g.spin.assign(p.spin.begin(), p.spin.begin() + static_cast<std::ptrdiff_t>(n));
  g.load.assign(p.load.begin(), p.load.begin() + static_cast<std::ptrdiff_t>(n));
  g.n_owned = n;
  const bool list = s.offsets.size() == p.size() + 1 && s.ref_x.size() >= n;
  if (!list) return out;
  out.ref_x.assign(s.ref_x.begin(), s.ref_x.begin() + static_cast<std::ptrdiff_t>(n));
  out.ref_y.assign(s.ref_y.begin(), s.ref_y.begin() + static_cast<std::ptrdiff_t>(n));
  out.ref_z.assign(s.ref_z.begin(), s.ref_z.begin() + static_cast<std::ptrdiff_t>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = s.offsets[i]; k < s.offsets[i + 1]; ++k) {
      out.pair_a.push_back(p.id[i]);
      out.pair_b.push_back(p.id[s.partners[k]]);
      for (int q = 0; q < W; ++q) out.pair_spring.push_back(s.pair_shear[W * static_cast<std::size_t>(k) + q]);
    }
  std::int32_t slot = 0;
  for (std::size_t c = 0; c < s.wall_particle.size(); ++c) {
    slot = c > 0 && s.wall_particle[c - 1] == s.wall_particle[c] && s.wall_index[c - 1] == s.wall_index[c] ? slot + 1 : 0;
    out.wall_id.push_back(p.id[s.wall_particle[c]]);
    out.wall_index.push_back(s.wall_index[c]);
    out.wall_slot.push_back(slot);
    for (int q = 0; q < W; ++q) out.wall_spring.push_back(s.wall_shear[W * c + q]);
  }
  return out;
}

EngineState merge_pieces(const std::vector<StatePiece>& pieces, std::size_t* duplicates, std::size_t* mismatched) {
  EngineState s;
  if (pieces.empty()) return s;
  const StatePiece& first = pieces.front();
  s.time = first.time; s.time_origin = first.time_origin;
  s.step = first.step; s.step_origin = first.step_origin; s.rebuilds = first.rebuilds;
  s.rebuild_pending = first.rebuild_pending;
  bool ready = true, lists = true;
  // Every grain with the piece and place it came from, in id order.
  std::vector<std::tuple<std::int64_t, std::uint32_t, std::uint32_t>> grains;
  for (std::size_t q = 0; q < pieces.size(); ++q) {
    ready = ready && pieces[q].ready;
    lists = lists && pieces[q].ref_x.size() == pieces[q].grains.size();
    for (std::size_t i = 0; i < pieces[q].grains.size(); ++i)
      grains.emplace_back(pieces[q].grains.id[i], static_cast<std::uint32_t>(q), static_cast<std::uint32_t>(i));
  }
  std::sort(grains.begin(), grains.end());
  const std::size_t n = grains.size();
  ParticleStore& p = s.particles;
  p.id.resize(n); p.motion.resize(n); p.spin.resize(n); p.load.resize(n);
  if (lists) { s.ref_x.resize(n); s.ref_y.resize(n); s.ref_z.resize(n); }
  for (std::size_t k = 0; k < n; ++k) {
    const auto& [id, q, i] = grains[k];
    if (k > 0 && std::get<0>(grains[k - 1]) == id) throw std::runtime_error("merge_pieces: a grain id is owned twice");
    const StatePiece& piece = pieces[q];
    p.id[k] = id;
    p.motion[k] = piece.grains.motion[i]; p.spin[k] = piece.grains.spin[i]; p.load[k] = piece.grains.load[i];
    if (lists) { s.ref_x[k] = piece.ref_x[i]; s.ref_y[k] = piece.ref_y[i]; s.ref_z[k] = piece.ref_z[i]; }
  }
  p.n_owned = n;
  p.n_ghost = 0;
  s.ready = ready && lists;
  if (!lists) return s;
  auto index_of = [&](std::int64_t id) {
    const auto it = std::lower_bound(grains.begin(), grains.end(), id,
                                     [](const auto& g, std::int64_t v) { return std::get<0>(g) < v; });
    if (it == grains.end() || std::get<0>(*it) != id) throw std::runtime_error("merge_pieces: a listed partner is owned by no piece");
    return static_cast<std::uint32_t>(it - grains.begin());
  };
  struct Pair { std::uint32_t lo, hi; std::array<double, W> s; };
  std::vector<Pair> pairs;
  for (const StatePiece& piece : pieces)
    for (std::size_t e = 0; e < piece.pair_a.size(); ++e) {
      const std::uint32_t a = index_of(piece.pair_a[e]), b = index_of(piece.pair_b[e]);
      const double sign = a < b ? 1.0 : -1.0;
      Pair pr{std::min(a, b), std::max(a, b), {}};
      for (int q = 0; q < W; ++q) pr.s[q] = sign * piece.pair_spring[W * e + q] + 0.0;  // -0 -> +0
      pairs.push_back(pr);
    }
  std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& l, const Pair& r) { return l.lo != r.lo ? l.lo < r.lo : l.hi < r.hi; });
  std::size_t dup = 0, bad = 0, out = 0;
  for (std::size_t e = 0; e < pairs.size(); ++e) {
    if (out > 0 && pairs[out - 1].lo == pairs[e].lo && pairs[out - 1].hi == pairs[e].hi) {
      ++dup;
      bad += pairs[out - 1].s != pairs[e].s ? 1 : 0;
      continue;
    }
    pairs[out++] = pairs[e];
  }
  pairs.resize(out);
  if (duplicates) *duplicates = dup;
  if (mismatched) *mismatched = bad;
  s.offsets.assign(n + 1, 0);
  for (const Pair& pr : pairs) ++s.offsets[pr.lo + 1];
  for (std::size_t i = 0; i < n; ++i) s.offsets[i + 1] += s.offsets[i];
  s.partners.resize(pairs.size());
  s.pair_shear.resize(W * pairs.size());
  for (std::size_t e = 0; e < pairs.size(); ++e) {
    s.partners[e] = pairs[e].hi;
    for (int q = 0; q < W; ++q) s.pair_shear[W * e + q] = pairs[e].s[q];
  }
  struct WallEntry { std::uint32_t i; std::int32_t wall, slot; std::array<double, W> s; };
  std::vector<WallEntry> walls;
  for (const StatePiece& piece : pieces)
    for (std::size_t c = 0; c < piece.wall_id.size(); ++c) {
      WallEntry w{index_of(piece.wall_id[c]), piece.wall_index[c], piece.wall_slot[c], {}};
      for (int q = 0; q < W; ++q) w.s[q] = piece.wall_spring[W * c + q] + 0.0;
      walls.push_back(w);
    }
  std::sort(walls.begin(), walls.end(), [](const WallEntry& l, const WallEntry& r) {
    return l.i != r.i ? l.i < r.i : l.wall != r.wall ? l.wall < r.wall : l.slot < r.slot;
  });
  for (const WallEntry& w : walls) {
    s.wall_particle.push_back(w.i);
    s.wall_index.push_back(w.wall);
    for (int q = 0; q < W; ++q) s.wall_shear.push_back(w.s[q]);
  }
  return s;
}

}  // namespace hourglass::dem
