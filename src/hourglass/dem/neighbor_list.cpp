#include "hourglass/dem/neighbor_list.hpp"

#include <cmath>

#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/mesh_wall.hpp"

namespace hourglass::dem {

void NeighborList::build(ParticleStore& p, const std::vector<Wall>& walls, const std::vector<TriangleMesh>& meshes,
                         const CellGridSettings& grid, double rmax) {
  const std::size_t n = p.size();
  const std::size_t owned = std::min(p.n_owned, n);  // [owned, n): ghosts, which keep their order
  const double skin = grid.skin;
  const double cell = std::max(2.0 * rmax + skin, 1e-12);
  int dims[3];
  for (int k = 0; k < 3; ++k) {
    const double span = grid.domain_hi[k] - grid.domain_lo[k];
    dims[k] = std::clamp(static_cast<int>(std::floor(span / cell)), 1, 1 << 10);
  }
  // Cells are at least `cell` wide; a huge domain gets wider cells, so that the grid stays under
  // ~64M cells (256 MB of cell starts).
  const double kMaxCells = 64.0 * 1024 * 1024;
  const double cells = static_cast<double>(dims[0]) * dims[1] * dims[2];
  if (cells > kMaxCells) {
    const double shrink = std::cbrt(kMaxCells / cells);
    for (int k = 0; k < 3; ++k) dims[k] = std::max(1, static_cast<int>(dims[k] * shrink));
  }
  double width[3];
  for (int k = 0; k < 3; ++k) width[k] = (grid.domain_hi[k] - grid.domain_lo[k]) / dims[k];
  const std::size_t ncell = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  auto cell_coord = [&](double v, int k) {
    const int c = static_cast<int>(std::floor((v - grid.domain_lo[k]) / width[k]));
    return std::clamp(c, 0, dims[k] - 1);
  };
  // The cells are ordered slab by slab along the axis on which the grains spread over the most
  // cells (then the next). A pair reaches at most one slab ahead in index order, so the thinnest
  // slabs make the shortest reach: the sweep's drift-ahead window, and the head and tail a thread
  // shares with its neighbour's range (on a flat bed of 5 cell layers, slabs across z made each
  // of two ranges ~40 % head or tail; across x, ~10 %).
  int c_lo[3] = {dims[0], dims[1], dims[2]}, c_hi[3] = {-1, -1, -1};
  for (std::size_t i = 0; i < owned; ++i) {
    const double v[3] = {p.x(i), p.y(i), p.z(i)};
    for (int k = 0; k < 3; ++k) {
      const int c = cell_coord(v[k], k);
      c_lo[k] = std::min(c_lo[k], c);
      c_hi[k] = std::max(c_hi[k], c);
    }
  }
  int axis[3] = {2, 1, 0};  // slowest-varying first; ties keep z, y, x
  std::stable_sort(axis, axis + 3, [&](int a, int b) { return c_hi[a] - c_lo[a] > c_hi[b] - c_lo[b]; });
  auto cell_key = [&](int cx, int cy, int cz) {
    const int c[3] = {cx, cy, cz};
    return (static_cast<std::size_t>(c[axis[0]]) * dims[axis[1]] + c[axis[1]]) * dims[axis[2]] + c[axis[2]];
  };
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    cell_of_[i] = static_cast<std::uint32_t>(cell_key(cell_coord(p.x(i), 0), cell_coord(p.y(i), 1), cell_coord(p.z(i), 2)));
  // Counting sort of the owned grains by cell: grains of a cell become contiguous, neighbours
  // close in memory. The ghosts stay where they are, after them.
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < owned; ++i) ++cell_start_[cell_of_[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(n);
  {
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < owned; ++i) order_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    for (std::size_t i = owned; i < n; ++i) order_[i] = static_cast<std::uint32_t>(i);
  }
  p.permute(order_, permute_scratch_);
  // Cell of each (reordered) owned grain.
  for (std::size_t c = 0; c < ncell; ++c)
    for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) cell_of_[k] = static_cast<std::uint32_t>(c);
  // The ghosts in their own cells: ghost_order_[ghost_start_[c] ..] are the ghosts of cell c.
  const bool ghosts = owned < n;
  if (ghosts) {
    ghost_start_.assign(ncell + 1, 0);
    for (std::size_t i = owned; i < n; ++i) ++ghost_start_[cell_of_[i] + 1];
    for (std::size_t c = 0; c < ncell; ++c) ghost_start_[c + 1] += ghost_start_[c];
    ghost_order_.resize(n - owned);
    fill_.assign(ghost_start_.begin(), ghost_start_.end() - 1);
    for (std::size_t i = owned; i < n; ++i) ghost_order_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  // The list in chunks of rows, each a task: on several threads the others, waiting at the end
  // of the `single` that runs this, take them. Joined in row order, so that the list is the same
  // whoever built which chunk.
  const RowChunks chunks(n);
  chunk_partners_.resize(chunks.count);
  offsets.assign(n + 1, 0);
  auto build_rows = [&](std::size_t c, std::size_t a, std::size_t e) {
    std::vector<std::uint32_t>& out = chunk_partners_[c];
    out.clear();
    for (std::size_t i = a; i < e; ++i) {
      const std::size_t row_start = out.size();
      if (i >= owned) {  // a ghost's row: no ghost-ghost pairs (its owned partners list it)
        offsets[i + 1] = 0;
        continue;
      }
      const std::uint32_t cl = cell_of_[i];
      int ci[3];
      ci[axis[2]] = static_cast<int>(cl % dims[axis[2]]);
      ci[axis[1]] = static_cast<int>((cl / dims[axis[2]]) % dims[axis[1]]);
      ci[axis[0]] = static_cast<int>(cl / (static_cast<std::size_t>(dims[axis[2]]) * dims[axis[1]]));
      const double xi = p.x(i), yi = p.y(i), zi = p.z(i), ri = p.radius(i);
      for (int dz = -1; dz <= 1; ++dz) {
        const int zz = ci[2] + dz;
        if (zz < 0 || zz >= dims[2]) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = ci[1] + dy;
          if (yy < 0 || yy >= dims[1]) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = ci[0] + dx;
            if (xx < 0 || xx >= dims[0]) continue;
            const std::size_t cc = cell_key(xx, yy, zz);
            for (std::uint32_t j = std::max<std::uint32_t>(cell_start_[cc], static_cast<std::uint32_t>(i + 1));
                 j < cell_start_[cc + 1]; ++j) {
              const double ex = xi - p.x(j), ey = yi - p.y(j), ez = zi - p.z(j);
              const double cut = ri + p.radius(j) + skin;
              if (ex * ex + ey * ey + ez * ez < cut * cut) out.push_back(j);
            }
            if (!ghosts) continue;
            for (std::uint32_t g = ghost_start_[cc]; g < ghost_start_[cc + 1]; ++g) {  // ghosts: all above i
              const std::uint32_t j = ghost_order_[g];
              const double ex = xi - p.x(j), ey = yi - p.y(j), ez = zi - p.z(j);
              const double cut = ri + p.radius(j) + skin;
              if (ex * ex + ey * ey + ez * ez < cut * cut) out.push_back(j);
            }
          }
        }
      }
      // Keep partners ascending so memory access walks forward.
      std::sort(out.begin() + static_cast<std::ptrdiff_t>(row_start), out.end());
      offsets[i + 1] = static_cast<std::uint32_t>(out.size() - row_start);  // the row's length, for now
    }
  };
  // Wall candidates, ordered by particle index (owned grains only: a ghost's wall contacts are its
  // owner's): the same chunks, in the same tasks' wave.
  chunk_walls_.resize(chunks.count);
  auto wall_rows = [&](std::size_t c, std::size_t a, std::size_t e) {
    std::vector<std::pair<std::uint32_t, std::int32_t>>& out = chunk_walls_[c];
    out.clear();
    for (std::size_t i = a; i < std::min(e, owned); ++i) {
      for (std::size_t w = 0; w < walls.size(); ++w) {
        if (walls[w].kind == WallKind::mesh) {
          const double at[3] = {p.x(i), p.y(i), p.z(i)};
          if (mesh_within(meshes[static_cast<std::size_t>(walls[w].mesh)], at, p.radius(i) + skin))
            for (int k = 0; k < kMeshSlots; ++k) out.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::int32_t>(w));
          continue;
        }
        double qx, qy, qz;
        if (!walls[w].closest_point(p.x(i), p.y(i), p.z(i), qx, qy, qz)) continue;
        const double ex = p.x(i) - qx, ey = p.y(i) - qy, ez = p.z(i) - qz;
        const double cut = p.radius(i) + skin;
        if (ex * ex + ey * ey + ez * ez < cut * cut) out.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::int32_t>(w));
      }
    }
  };
  chunks.each([&](std::size_t c, std::size_t a, std::size_t e) {
    build_rows(c, a, e);
    wall_rows(c, a, e);
  });
  for (std::size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
  partners.resize(offsets[n]);
  for (std::size_t c = 0; c < chunks.count; ++c)
    std::copy(chunk_partners_[c].begin(), chunk_partners_[c].end(), partners.begin() + offsets[chunks.begin(c)]);
  set_owners();
  pair_shear.assign(kHistoryWidth * partners.size(), 0.0);
  wall_particle.clear();
  wall_index.clear();
  for (const auto& out : chunk_walls_)
    for (const auto& [i, w] : out) {
      wall_particle.push_back(i);
      wall_index.push_back(w);
    }
  wall_shear.assign(kHistoryWidth * wall_particle.size(), 0.0);
}

void NeighborList::set_reference(const ParticleStore& p) {
  const std::size_t n = p.size();
  ref_x.resize(n); ref_y.resize(n); ref_z.resize(n);
  for (std::size_t i = 0; i < n; ++i) { ref_x[i] = p.x(i); ref_y[i] = p.y(i); ref_z[i] = p.z(i); }
}

void NeighborList::set_owners() {
  owner.resize(partners.size());
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
    std::fill(owner.begin() + offsets[i], owner.begin() + offsets[i + 1], static_cast<std::uint32_t>(i));
}

namespace {
constexpr int W = kHistoryWidth;
bool has_history(const double* s) {
  for (int q = 0; q < W; ++q)
    if (s[q] != 0.0) return true;
  return false;
}
}  // namespace

std::int32_t NeighborList::slot_of(std::size_t c) const {
  std::int32_t slot = 0;
  while (c > 0 && wall_particle[c - 1] == wall_particle[c] && wall_index[c - 1] == wall_index[c]) {
    --c;
    ++slot;
  }
  return slot;
}

GrainHistory NeighborList::pack(const ParticleStore& p, std::uint32_t i) const {
  GrainHistory h;
  h.id = p.id[i];
  // A pair's spring points from its row's grain to the partner: as i sees it in i's row, negated
  // in the rows of i's lower partners.
  auto add_pair = [&](std::uint32_t other, const double* s, double sign) {
    if (!has_history(s)) return;
    h.partner.push_back(p.id[other]);
    for (int q = 0; q < W; ++q) h.pair_spring.push_back(sign * s[q]);
  };
  for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k)
    add_pair(partners[k], &pair_shear[W * static_cast<std::size_t>(k)], 1.0);
  for (std::size_t k = 0; k < offsets[i]; ++k)
    if (partners[k] == i) add_pair(owner[k], &pair_shear[W * k], -1.0);
  for (std::size_t c = 0; c < wall_particle.size(); ++c) {
    if (wall_particle[c] != i || !has_history(&wall_shear[W * c])) continue;
    h.wall.push_back(wall_index[c]);
    h.wall_slot.push_back(slot_of(c));
    for (int q = 0; q < W; ++q) h.wall_spring.push_back(wall_shear[W * c + q]);
  }
  return h;
}

void NeighborList::unpack(const ParticleStore& p, std::uint32_t i, const GrainHistory& h) {
  auto pair_spring = [&](std::uint32_t other) -> const double* {
    for (std::size_t m = 0; m < h.partner.size(); ++m)
      if (h.partner[m] == p.id[other]) return &h.pair_spring[W * m];
    return nullptr;
  };
  auto set = [&](double* s, const double* from, double sign) {
    for (int q = 0; q < W; ++q) s[q] = from ? sign * from[q] : 0.0;
  };
  for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k)
    set(&pair_shear[W * static_cast<std::size_t>(k)], pair_spring(partners[k]), 1.0);
  for (std::size_t k = 0; k < offsets[i]; ++k)
    if (partners[k] == i) set(&pair_shear[W * k], pair_spring(owner[k]), -1.0);
  for (std::size_t c = 0; c < wall_particle.size(); ++c) {
    if (wall_particle[c] != i) continue;
    const double* from = nullptr;
    const std::int32_t slot = slot_of(c);
    for (std::size_t m = 0; m < h.wall.size(); ++m)
      if (h.wall[m] == wall_index[c] && h.wall_slot[m] == slot) from = &h.wall_spring[W * m];
    set(&wall_shear[W * c], from, 1.0);
  }
}

std::vector<GrainHistory> NeighborList::pack_many(const ParticleStore& p, const std::vector<std::uint32_t>& which) const {
  std::vector<GrainHistory> out(which.size());
  std::vector<std::int32_t> slot(p.size(), -1);
  for (std::size_t m = 0; m < which.size(); ++m) {
    slot[which[m]] = static_cast<std::int32_t>(m);
    out[m].id = p.id[which[m]];
  }
  auto add_pair = [&](GrainHistory& h, std::uint32_t other, const double* s, double sign) {
    h.partner.push_back(p.id[other]);
    for (int q = 0; q < W; ++q) h.pair_spring.push_back(sign * s[q]);
  };
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const double* s = &pair_shear[W * static_cast<std::size_t>(k)];
      if (!has_history(s)) continue;
      const std::uint32_t j = partners[k];
      if (slot[i] >= 0) add_pair(out[static_cast<std::size_t>(slot[i])], j, s, 1.0);
      if (slot[j] >= 0) add_pair(out[static_cast<std::size_t>(slot[j])], static_cast<std::uint32_t>(i), s, -1.0);
    }
  std::int32_t wall_slot = 0;
  for (std::size_t c = 0; c < wall_particle.size(); ++c) {
    wall_slot = c > 0 && wall_particle[c - 1] == wall_particle[c] && wall_index[c - 1] == wall_index[c] ? wall_slot + 1 : 0;
    const std::int32_t m = slot[wall_particle[c]];
    if (m < 0 || !has_history(&wall_shear[W * c])) continue;
    GrainHistory& h = out[static_cast<std::size_t>(m)];
    h.wall.push_back(wall_index[c]);
    h.wall_slot.push_back(wall_slot);
    for (int q = 0; q < W; ++q) h.wall_spring.push_back(wall_shear[W * c + q]);
  }
  return out;
}

void NeighborList::unpack_many(const ParticleStore& p, const std::vector<GrainHistory>& histories) {
  if (histories.empty()) return;
  // Which history each owned grain has (by id: sorted (id, history) pairs).
  std::vector<std::pair<std::int64_t, std::uint32_t>> by_id;
  by_id.reserve(histories.size());
  for (std::size_t m = 0; m < histories.size(); ++m) by_id.emplace_back(histories[m].id, static_cast<std::uint32_t>(m));
  std::sort(by_id.begin(), by_id.end());
  std::vector<std::int32_t> slot(p.size(), -1);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::pair<std::int64_t, std::uint32_t>{p.id[i], 0});
    if (it != by_id.end() && it->first == p.id[i]) slot[i] = static_cast<std::int32_t>(it->second);
  }
  auto spring_of = [&](const GrainHistory& h, std::int64_t partner) -> const double* {
    for (std::size_t m = 0; m < h.partner.size(); ++m)
      if (h.partner[m] == partner) return &h.pair_spring[W * m];
    return nullptr;
  };
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const std::uint32_t j = partners[k];
      double* s = &pair_shear[W * static_cast<std::size_t>(k)];
      const double* from = nullptr;
      double sign = 1.0;
      if (slot[i] >= 0) from = spring_of(histories[static_cast<std::size_t>(slot[i])], p.id[j]);
      if (!from && slot[j] >= 0) {
        from = spring_of(histories[static_cast<std::size_t>(slot[j])], p.id[i]);
        sign = -1.0;
      }
      if (from)
        for (int q = 0; q < W; ++q) s[q] = sign * from[q];
    }
  std::int32_t wall_slot = 0;
  for (std::size_t c = 0; c < wall_particle.size(); ++c) {
    wall_slot = c > 0 && wall_particle[c - 1] == wall_particle[c] && wall_index[c - 1] == wall_index[c] ? wall_slot + 1 : 0;
    const std::int32_t m = slot[wall_particle[c]];
    if (m < 0) continue;
    const GrainHistory& h = histories[static_cast<std::size_t>(m)];
    for (std::size_t q = 0; q < h.wall.size(); ++q)
      if (h.wall[q] == wall_index[c] && h.wall_slot[q] == wall_slot)
        for (int v = 0; v < W; ++v) wall_shear[W * c + v] = h.wall_spring[W * q + v];
  }
}

void NeighborList::clear() {
  offsets.clear();
  partners.clear();
  pair_shear.clear();
  wall_particle.clear();
  wall_index.clear();
  wall_shear.clear();
}

}  // namespace hourglass::dem
