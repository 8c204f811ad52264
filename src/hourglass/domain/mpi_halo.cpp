#include "hourglass/domain/mpi_halo.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "hourglass/domain/bytes.hpp"

namespace hourglass::domain {

namespace {

constexpr int kFields = dem::ParticleStore::kFieldCount;
constexpr int kMotionFields = 9;  // what a ghost's update carries: x y z vx vy vz wx wy wz
constexpr int kTagGrains = 31, kTagMotion = 32;

void put_grain(ByteWriter& w, const dem::ParticleStore& p, std::size_t i) {
  w.put(p.id[i]);
  for (int f = 0; f < kFields; ++f) w.put(p.field(f, i));
}

void get_grain(ByteReader& r, dem::ParticleStore& p) {
  p.id.push_back(r.get<std::int64_t>());
  p.motion.emplace_back();
  p.spin.emplace_back();
  p.load.emplace_back();
  const std::size_t i = p.size() - 1;
  for (int f = 0; f < kFields; ++f) p.field(f, i) = r.get<double>();
}

void put_history(ByteWriter& w, const dem::GrainHistory& h) {
  w.put_vector(h.partner);
  w.put_vector(h.pair_spring);
  w.put_vector(h.wall);
  w.put_vector(h.wall_slot);
  w.put_vector(h.wall_spring);
}

dem::GrainHistory get_history(ByteReader& r, std::int64_t id) {
  dem::GrainHistory h;
  h.id = id;
  h.partner = r.get_vector<std::int64_t>();
  h.pair_spring = r.get_vector<double>();
  h.wall = r.get_vector<std::int32_t>();
  h.wall_slot = r.get_vector<std::int32_t>();
  h.wall_spring = r.get_vector<double>();
  return h;
}

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI call failed: ") + what);
}

}  // namespace

MpiHalo::MpiHalo(MPI_Comm comm, double skin) : comm_(comm), skin_(skin) {
  check(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(comm_, &ranks_), "MPI_Comm_size");
  slabs_ = choose_slabs({}, ranks_, 0.0);
}

dem::EngineState MpiHalo::take_share(const dem::EngineState& whole) {
  const dem::ParticleStore& all = whole.particles;
  const std::size_t n = all.size();
  // A list of these grains: its rows go along, springs and all, also when the forces are not
  // known (a state taken up as initial.state): the first rebuild then carries the springs.
  const bool list = whole.offsets.size() == n + 1 && whole.ref_z.size() == n && all.n_ghost == 0;
  const bool ready = list && whole.ready;
  const std::vector<double>& z = list ? whole.ref_z : all.column(2);
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) rmax = std::max(rmax, all.radius(i));
  reach_ = 2.0 * rmax + skin_;
  std::vector<double> sorted = z;
  std::sort(sorted.begin(), sorted.end());
  slabs_ = choose_slabs(sorted, ranks_, reach_);
  const double below = slabs_.cuts[static_cast<std::size_t>(rank_)], above = slabs_.cuts[static_cast<std::size_t>(rank_) + 1];
  // Local order: owned grains, the lower neighbour's copies, the upper's; each in the whole's order.
  constexpr std::uint32_t kAbsent = ~std::uint32_t{0};
  std::vector<std::uint32_t> local(n, kAbsent), order;
  for (std::size_t i = 0; i < n; ++i)
    if (slabs_.owner(z[i]) == rank_) order.push_back(static_cast<std::uint32_t>(i));
  const std::size_t owned = order.size();
  for (int side = 0; side < 2; ++side) {
    send_id_[side].clear();
    send_index_[side].clear();
    const int other = rank_ + (side == 0 ? -1 : 1);
    const std::size_t before = order.size();
    if (list && other >= 0 && other < ranks_) {
      for (std::size_t i = 0; i < n; ++i) {
        const int o = slabs_.owner(z[i]);
        if (o == other && (side == 0 ? z[i] >= below - reach_ : z[i] < above + reach_)) order.push_back(static_cast<std::uint32_t>(i));
      }
      // What the neighbour gets from this rank, in the same order: the owned grains within reach of its slab.
      for (std::size_t k = 0; k < owned; ++k) {
        const double v = z[order[k]];
        if (side == 0 ? v < below + reach_ : v >= above - reach_) {
          send_index_[side].push_back(static_cast<std::uint32_t>(k));
          send_id_[side].push_back(all.id[order[k]]);
        }
      }
    }
    recv_count_[side] = order.size() - before;
  }
  for (std::size_t k = 0; k < order.size(); ++k) local[order[k]] = static_cast<std::uint32_t>(k);
  dem::EngineState s;
  s.time = whole.time; s.step = whole.step; s.time_origin = whole.time_origin; s.step_origin = whole.step_origin;
  s.rebuilds = whole.rebuilds;
  s.ready = ready;
  s.rebuild_pending = ready ? whole.rebuild_pending : true;
  dem::ParticleStore& p = s.particles;
  for (std::uint32_t i : order) {
    p.id.push_back(all.id[i]);
    p.motion.push_back(all.motion[i]);
    p.spin.push_back(all.spin[i]);
    p.load.push_back(all.load[i]);
  }
  p.n_owned = owned;
  p.n_ghost = order.size() - owned;
  if (!list) return s;
  for (std::uint32_t i : order) {
    s.ref_x.push_back(whole.ref_x[i]);
    s.ref_y.push_back(whole.ref_y[i]);
    s.ref_z.push_back(whole.ref_z[i]);
  }
  // The rows of the owned grains: each entry with an owned grain, in the row of the lower local
  // index (owned grains come first), the spring turned where that is the other grain.
  constexpr int W = dem::kHistoryWidth;
  struct Entry { std::uint32_t row, partner; std::size_t from; double sign; };
  std::vector<Entry> entries;
  for (std::size_t a = 0; a < n; ++a)
    for (std::uint32_t k = whole.offsets[a]; k < whole.offsets[a + 1]; ++k) {
      const std::uint32_t la = local[a], lb = local[whole.partners[k]];
      const bool a_owned = la < owned, b_owned = lb < owned;
      if (!a_owned && !b_owned) continue;
      if (la == kAbsent || lb == kAbsent) {
        // A ready list's pairs are within reach at its reference positions, so this cannot be;
        // a list of another deck's skin (initial.state) may have such pairs, never touching.
        if (ready) throw std::logic_error("MpiHalo::take_share: a listed pair's partner is neither owned nor a copy here");
        continue;
      }
      entries.push_back(la < lb ? Entry{la, lb, k, 1.0} : Entry{lb, la, k, -1.0});
    }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& l, const Entry& r) { return l.row != r.row ? l.row < r.row : l.partner < r.partner; });
  s.offsets.assign(order.size() + 1, 0);
  for (const Entry& e : entries) ++s.offsets[e.row + 1];
  for (std::size_t i = 0; i < order.size(); ++i) s.offsets[i + 1] += s.offsets[i];
  for (const Entry& e : entries) {
    s.partners.push_back(e.partner);
    for (int q = 0; q < W; ++q) s.pair_shear.push_back(e.sign * whole.pair_shear[W * e.from + q]);
  }
  // Wall candidates of the owned grains, in local grain order (stable: a grain's slots stay in order).
  std::vector<std::pair<std::uint32_t, std::size_t>> walls;
  for (std::size_t c = 0; c < whole.wall_particle.size(); ++c) {
    const std::uint32_t l = local[whole.wall_particle[c]];
    if (l < owned) walls.emplace_back(l, c);
  }
  std::stable_sort(walls.begin(), walls.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  for (const auto& [l, c] : walls) {
    s.wall_particle.push_back(l);
    s.wall_index.push_back(whole.wall_index[c]);
    for (int q = 0; q < W; ++q) s.wall_shear.push_back(whole.wall_shear[W * c + q]);
  }
  return s;
}

double MpiHalo::max_all(double local) {
  double out = local;
  check(MPI_Allreduce(&local, &out, 1, MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce");
  return out;
}

bool MpiHalo::any_all(bool local) {
  int v = local ? 1 : 0, out = 0;
  check(MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, comm_), "MPI_Allreduce");
  return out != 0;
}

std::vector<std::uint32_t> MpiHalo::plan_migration(const dem::ParticleStore& p) {
  const std::size_t n = p.n_owned;
  // Every rank sorts every height: the same cuts everywhere.
  std::vector<double> z(n);
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    z[i] = p.z(i);
    rmax = std::max(rmax, p.radius(i));
  }
  rmax = max_all(rmax);
  reach_ = 2.0 * rmax + skin_;
  const int mine = static_cast<int>(n);
  std::vector<int> counts(static_cast<std::size_t>(ranks_)), displs(static_cast<std::size_t>(ranks_) + 1, 0);
  check(MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_), "MPI_Allgather");
  for (int r = 0; r < ranks_; ++r) displs[static_cast<std::size_t>(r) + 1] = displs[static_cast<std::size_t>(r)] + counts[static_cast<std::size_t>(r)];
  std::vector<double> all(static_cast<std::size_t>(displs.back()));
  check(MPI_Allgatherv(z.data(), mine, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, comm_),
        "MPI_Allgatherv");
  std::sort(all.begin(), all.end());
  slabs_ = choose_slabs(all, ranks_, reach_);
  std::vector<std::uint32_t> leaving;
  destination_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const int d = slabs_.owner(z[i]);
    if (d == rank_) continue;
    leaving.push_back(static_cast<std::uint32_t>(i));
    destination_.push_back(d);
  }
  leaving_ = leaving;
  return leaving;
}

std::vector<dem::GrainHistory> MpiHalo::migrate(dem::ParticleStore& p, const std::vector<dem::GrainHistory>& histories) {
  if (histories.size() != leaving_.size()) throw std::logic_error("MpiHalo::migrate: one history per leaving grain");
  const std::size_t R = static_cast<std::size_t>(ranks_);
  std::vector<ByteWriter> out(R);
  for (std::size_t m = 0; m < leaving_.size(); ++m) {
    ByteWriter& w = out[static_cast<std::size_t>(destination_[m])];
    ++traffic_.migrated;
    if (std::abs(destination_[m] - rank_) >= 2) ++traffic_.jumps;
    put_grain(w, p, leaving_[m]);
    put_history(w, histories[m]);
  }
  std::vector<int> send_counts(R), recv_counts(R), send_displs(R + 1, 0), recv_displs(R + 1, 0);
  for (std::size_t r = 0; r < R; ++r) send_counts[r] = static_cast<int>(out[r].bytes.size());
  check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_), "MPI_Alltoall");
  for (std::size_t r = 0; r < R; ++r) {
    send_displs[r + 1] = send_displs[r] + send_counts[r];
    recv_displs[r + 1] = recv_displs[r] + recv_counts[r];
  }
  std::vector<char> send(static_cast<std::size_t>(send_displs[R])), recv(static_cast<std::size_t>(recv_displs[R]));
  for (std::size_t r = 0; r < R; ++r) std::copy(out[r].bytes.begin(), out[r].bytes.end(), send.begin() + send_displs[r]);
  check(MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_BYTE, recv.data(), recv_counts.data(),
                      recv_displs.data(), MPI_BYTE, comm_),
        "MPI_Alltoallv");
  for (std::size_t r = 0; r < R; ++r) {
    if (send_counts[r] > 0) { traffic_.bytes += static_cast<std::uint64_t>(send_counts[r]); ++traffic_.messages; }
  }
  // The grains that stay (ghosts dropped), then the arrivals, in rank order.
  std::vector<char> keep(p.size(), 0);
  std::fill(keep.begin(), keep.begin() + static_cast<std::ptrdiff_t>(p.n_owned), 1);
  for (std::uint32_t i : leaving_) keep[i] = 0;
  p.compact(keep);
  std::vector<dem::GrainHistory> arrived;
  ByteReader in(recv.data(), recv.size());
  while (!in.done()) {
    get_grain(in, p);
    arrived.push_back(get_history(in, p.id.back()));
  }
  p.n_owned = p.size();
  p.n_ghost = 0;
  leaving_.clear();
  destination_.clear();

  // Copies for the neighbours: the owned grains within reach of their slabs.
  const std::size_t n = p.n_owned;
  const int neighbour[2] = {rank_ - 1, rank_ + 1};
  ByteWriter copies[2];
  for (int side = 0; side < 2; ++side) {
    send_id_[side].clear();
    send_index_[side].clear();
    if (neighbour[side] < 0 || neighbour[side] >= ranks_) continue;
    for (std::size_t i = 0; i < n; ++i) {
      const double z = p.z(i);
      const bool near = side == 0 ? z < slabs_.cuts[static_cast<std::size_t>(rank_)] + reach_
                                  : z >= slabs_.cuts[static_cast<std::size_t>(rank_) + 1] - reach_;
      if (!near) continue;
      send_id_[side].push_back(p.id[i]);
      put_grain(copies[side], p, i);
    }
  }
  std::vector<char> got[2];
  MPI_Request req[4];
  int nreq = 0;
  int size_out[2] = {0, 0}, size_in[2] = {0, 0};
  for (int side = 0; side < 2; ++side) {
    if (neighbour[side] < 0 || neighbour[side] >= ranks_) continue;
    size_out[side] = static_cast<int>(copies[side].bytes.size());
    check(MPI_Sendrecv(&size_out[side], 1, MPI_INT, neighbour[side], kTagGrains, &size_in[side], 1, MPI_INT,
                       neighbour[side], kTagGrains, comm_, MPI_STATUS_IGNORE),
          "MPI_Sendrecv");
  }
  for (int side = 0; side < 2; ++side) {
    if (neighbour[side] < 0 || neighbour[side] >= ranks_) continue;
    got[side].resize(static_cast<std::size_t>(size_in[side]));
    check(MPI_Irecv(got[side].data(), size_in[side], MPI_BYTE, neighbour[side], kTagGrains, comm_, &req[nreq++]), "MPI_Irecv");
  }
  for (int side = 0; side < 2; ++side) {
    if (neighbour[side] < 0 || neighbour[side] >= ranks_) continue;
    check(MPI_Isend(copies[side].bytes.data(), size_out[side], MPI_BYTE, neighbour[side], kTagGrains, comm_, &req[nreq++]),
          "MPI_Isend");
    traffic_.bytes += static_cast<std::uint64_t>(size_out[side]);
    traffic_.messages += 2;
  }
  check(MPI_Waitall(nreq, req, MPI_STATUSES_IGNORE), "MPI_Waitall");
  for (int side = 0; side < 2; ++side) {
    const std::size_t before = p.size();
    ByteReader r(got[side].data(), got[side].size());
    while (!r.done()) get_grain(r, p);
    recv_count_[side] = p.size() - before;
    p.n_ghost += recv_count_[side];
  }
  return arrived;
}

void MpiHalo::ghosts_placed(const dem::ParticleStore& p) {
  std::vector<std::pair<std::int64_t, std::uint32_t>> by_id(p.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i) by_id[i] = {p.id[i], static_cast<std::uint32_t>(i)};
  std::sort(by_id.begin(), by_id.end());
  for (int side = 0; side < 2; ++side) {
    send_index_[side].clear();
    for (std::int64_t id : send_id_[side]) {
      const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::pair<std::int64_t, std::uint32_t>{id, 0});
      if (it == by_id.end() || it->first != id) throw std::logic_error("MpiHalo: a grain sent as a copy is no longer owned");
      send_index_[side].push_back(it->second);
    }
  }
}

void MpiHalo::update_ghosts(dem::ParticleStore& p) {
  const int neighbour[2] = {rank_ - 1, rank_ + 1};
  MPI_Request req[4];
  int nreq = 0;
  for (int side = 0; side < 2; ++side) {
    if (neighbour[side] < 0 || neighbour[side] >= ranks_) continue;
    recv_buf_[side].resize(kMotionFields * recv_count_[side]);
    check(MPI_Irecv(recv_buf_[side].data(), static_cast<int>(recv_buf_[side].size()), MPI_DOUBLE, neighbour[side], kTagMotion,
                    comm_, &req[nreq++]),
          "MPI_Irecv");
  }
  for (int side = 0; side < 2; ++side) {
    if (neighbour[side] < 0 || neighbour[side] >= ranks_) continue;
    std::vector<double>& b = send_buf_[side];
    b.resize(kMotionFields * send_index_[side].size());
    double* o = b.data();
    for (std::uint32_t i : send_index_[side]) {
      const dem::GrainMotion& m = p.motion[i];
      const dem::GrainSpin& w = p.spin[i];
      *o++ = m.x; *o++ = m.y; *o++ = m.z; *o++ = m.vx; *o++ = m.vy; *o++ = m.vz; *o++ = w.wx; *o++ = w.wy; *o++ = w.wz;
    }
    check(MPI_Isend(b.data(), static_cast<int>(b.size()), MPI_DOUBLE, neighbour[side], kTagMotion, comm_, &req[nreq++]),
          "MPI_Isend");
    traffic_.bytes += sizeof(double) * b.size();
    ++traffic_.messages;
  }
  check(MPI_Waitall(nreq, req, MPI_STATUSES_IGNORE), "MPI_Waitall");
  std::size_t g = p.n_owned;
  for (int side = 0; side < 2; ++side) {
    const double* in = recv_buf_[side].data();
    for (std::size_t k = 0; k < recv_count_[side]; ++k, ++g) {
      dem::GrainMotion& m = p.motion[g];
      dem::GrainSpin& w = p.spin[g];
      m.x = *in++; m.y = *in++; m.z = *in++; m.vx = *in++; m.vy = *in++; m.vz = *in++;
      w.wx = *in++; w.wy = *in++; w.wz = *in++;
    }
  }
}

}  // namespace hourglass::domain
