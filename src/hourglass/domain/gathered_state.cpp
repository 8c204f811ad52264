#include "hourglass/domain/gathered_state.hpp"

#include <vector>

#include "hourglass/domain/bytes.hpp"

namespace hourglass::domain {

namespace {

constexpr int kFields = dem::ParticleStore::kFieldCount;

void put_piece(ByteWriter& w, const dem::StatePiece& s) {
  w.put(s.time); w.put(s.time_origin); w.put(s.step); w.put(s.step_origin); w.put(s.rebuilds);
  w.put(static_cast<char>(s.ready)); w.put(static_cast<char>(s.rebuild_pending));
  w.put_vector(s.grains.id);
  for (int f = 0; f < kFields; ++f) w.put_vector(s.grains.column(f));
  w.put_vector(s.ref_x); w.put_vector(s.ref_y); w.put_vector(s.ref_z);
  w.put_vector(s.pair_a); w.put_vector(s.pair_b); w.put_vector(s.pair_spring);
  w.put_vector(s.wall_id); w.put_vector(s.wall_index); w.put_vector(s.wall_slot); w.put_vector(s.wall_spring);
}

dem::StatePiece get_piece(ByteReader& r) {
  dem::StatePiece s;
  s.time = r.get<double>(); s.time_origin = r.get<double>();
  s.step = r.get<std::int64_t>(); s.step_origin = r.get<std::int64_t>(); s.rebuilds = r.get<std::int64_t>();
  s.ready = r.get<char>() != 0; s.rebuild_pending = r.get<char>() != 0;
  s.grains.id = r.get_vector<std::int64_t>();
  for (int f = 0; f < kFields; ++f) s.grains.set_column(f, r.get_vector<double>());
  s.grains.n_owned = s.grains.id.size();
  s.ref_x = r.get_vector<double>(); s.ref_y = r.get_vector<double>(); s.ref_z = r.get_vector<double>();
  s.pair_a = r.get_vector<std::int64_t>(); s.pair_b = r.get_vector<std::int64_t>(); s.pair_spring = r.get_vector<double>();
  s.wall_id = r.get_vector<std::int64_t>(); s.wall_index = r.get_vector<std::int32_t>();
  s.wall_slot = r.get_vector<std::int32_t>(); s.wall_spring = r.get_vector<double>();
  return s;
}

}  // namespace

dem::EngineState gather_state(const dem::Engine& engine, MPI_Comm comm, int root, GatherCounts* counts) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  ByteWriter w;
  put_piece(w, dem::piece_of(engine.export_state()));
  const int mine = static_cast<int>(w.bytes.size());
  std::vector<int> sizes(static_cast<std::size_t>(ranks)), displs(static_cast<std::size_t>(ranks) + 1, 0);
  MPI_Gather(&mine, 1, MPI_INT, sizes.data(), 1, MPI_INT, root, comm);
  if (rank == root)
    for (int r = 0; r < ranks; ++r) displs[static_cast<std::size_t>(r) + 1] = displs[static_cast<std::size_t>(r)] + sizes[static_cast<std::size_t>(r)];
  std::vector<char> all(rank == root ? static_cast<std::size_t>(displs.back()) : 0);
  MPI_Gatherv(w.bytes.data(), mine, MPI_BYTE, all.data(), sizes.data(), displs.data(), MPI_BYTE, root, comm);
  if (rank != root) return {};
  std::vector<dem::StatePiece> pieces;
  for (int r = 0; r < ranks; ++r) {
    ByteReader in(all.data() + displs[static_cast<std::size_t>(r)], static_cast<std::size_t>(sizes[static_cast<std::size_t>(r)]));
    pieces.push_back(get_piece(in));
  }
  GatherCounts c;
  dem::EngineState s = dem::merge_pieces(pieces, &c.duplicates, &c.mismatched);
  if (counts) *counts = c;
  return s;
}

dem::EngineState broadcast_state(const dem::EngineState& whole, MPI_Comm comm, int root) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  ByteWriter w;
  if (rank == root) put_piece(w, dem::piece_of(whole));
  std::uint64_t size = w.bytes.size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, root, comm);
  w.bytes.resize(size);
  MPI_Bcast(w.bytes.data(), static_cast<int>(size), MPI_BYTE, root, comm);
  ByteReader in(w.bytes.data(), w.bytes.size());
  return dem::merge_pieces({get_piece(in)});
}

}  // namespace hourglass::domain
