#pragma once
// Snapshot files: one HDF5 file per instant in the H5MD layout, plus a contacts group, written
// atomically (temporary file, then rename), so a crash loses at most the snapshot being written.
//
// Layout of one file (N particles, M pair contacts, K wall contacts):
//   /h5md                       version, author, creator attributes (H5MD 1.1)
//   /particles/all/box          dimension, boundary; edges [m]
//   /particles/all/{position,velocity,angular_velocity}/{step,time,value}   value: (1, N, 3)
//   /particles/all/{id,radius,mass}/{step,time,value}                       value: (1, N)
//   /contacts/pair/{i,j}        (M) int64 particle ids
//   /contacts/pair/force        (M, 3) force on i from j [N]
//   /contacts/pair/branch       (M, 3) r_i - r_j [m]
//   /contacts/wall/{id,wall}    (K) int64 particle id, int32 wall index
//   /contacts/wall/force        (K, 3) force on the particle [N]
//   /contacts/wall/point        (K, 3) contact point [m]
//   /parameters                 attributes: config_text, wall_names (string[W]), dim (2 or 3),
//                               box_lo, box_hi (float64[3])
// Vectors always have 3 components and the H5MD box is 3-dimensional; 2D data (tracking) lie in
// z = 0 with /parameters dim = 2. Every numeric dataset carries a "crc32c" attribute (CRC-32C of
// its bytes) that the reader verifies. Same data -> byte-identical file. See docs/file_formats.md.
#include <string>
#include <vector>

#include "hourglass/core/snapshot.hpp"

namespace hourglass {

struct SnapshotMetadata {
  std::string config_text;              // the input deck that produced the run
  std::vector<std::string> wall_names;  // index -> human-readable wall description
  Vec3 box_lo, box_hi;                  // bounding box of the domain [m]
};

// Writes `snap` to `path` atomically: `path` holds the old file or the complete new one, never a
// part. Throws IoError naming the path on failure. `durable` also flushes the file and its
// directory entry to disk before returning (a power loss cannot then lose or tear it); without it
// the write is about twice as fast and still atomic against a crash of the program.
void write_snapshot_file(const std::string& path, const Snapshot& snap, const SnapshotMetadata& meta,
                         bool durable = true);

// Reads a snapshot file. Throws IoError naming the path and what is missing or malformed.
Snapshot read_snapshot_file(const std::string& path, SnapshotMetadata* meta = nullptr);
// The same into an existing Snapshot, reusing its arrays' capacity: the way to stream a series
// (for 262k particles and 1M contacts the fresh allocation costs more than the read itself).
// On an exception `into` holds partial data.
void read_snapshot_file(const std::string& path, Snapshot& into, SnapshotMetadata* meta = nullptr);

// The snapshot files of an output directory (snapshots/snap_<step>.h5), in time order.
std::vector<std::string> list_snapshot_files(const std::string& directory);

// What a snapshot file holds, read from its headers without loading the arrays.
struct SnapshotHeader {
  std::size_t n = 0;                 // particles
  int dim = 3;                       // the H5MD box dimension
  int components = 3;                // of the position dataset (3 for hourglass files)
  double time = 0.0;                 // [s]
  std::int64_t step = 0;
  bool has_angular_velocity = false;
};
SnapshotHeader read_snapshot_header(const std::string& path);

// (Re)writes `<directory>/snapshots.xdmf`: an XDMF temporal collection over the given snapshot
// files that ParaView opens as points with velocity, angular velocity, radius, mass and id, with
// its default reader (Xdmf3: points without cells) and with the legacy "XDMF Reader" (one vertex
// cell per point). The VTK series of io/vtk_snapshot.hpp also has cells, contacts and walls.
void write_xdmf_index(const std::string& directory, const std::vector<std::string>& snapshot_files);

}  // namespace hourglass
