#pragma once
// The particle data model exchanged between the simulator (dem/), the snapshot files (io/) and the
// coarse-graining engine (cg/). One Snapshot is one instant: every particle's state and every
// contact with its force and branch vector, which is all the contact stress of SPEC §3 needs.
//
// Vectors are stored interleaved (x0 y0 z0 x1 y1 z1 ...), matching the (N, 3) datasets of H5MD.
// In 2D data (tracking experiments, slabs seen from the front) dim == 2 and z components are 0.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hourglass/core/vec3.hpp"

namespace hourglass {

// Particle-particle contacts: each pair appears once.
struct PairContacts {
  std::vector<std::int64_t> i, j;  // particle ids (not indices)
  std::vector<double> force;       // 3 per contact [N]: force on i from j
  std::vector<double> branch;      // 3 per contact [m]: r_i - r_j (minimum image where periodic)
  std::size_t size() const { return i.size(); }
};

// Particle-wall contacts.
struct WallContacts {
  std::vector<std::int64_t> id;    // particle id
  std::vector<std::int32_t> wall;  // wall index (see the run's wall table in the file metadata)
  std::vector<double> force;       // 3 per contact [N]: force on the particle from the wall
  std::vector<double> point;       // 3 per contact [m]: contact point on the wall
  std::size_t size() const { return id.size(); }
};

struct Snapshot {
  int dim = 3;
  double time = 0.0;       // [s]
  std::int64_t step = 0;   // integration step
  std::vector<std::int64_t> id;
  std::vector<double> position;          // 3N [m]
  std::vector<double> velocity;          // 3N [m/s]
  std::vector<double> angular_velocity;  // 3N [rad/s]; may be empty (tracking data)
  std::vector<double> radius;            // N [m]
  std::vector<double> mass;              // N [kg]
  std::vector<std::int32_t> species;     // N, each grain's species; empty: one species (H5MD `species`)
  PairContacts pair_contacts;
  WallContacts wall_contacts;
  bool has_contacts = false;  // false for data without forces (tracking, dumps without local)

  std::size_t size() const { return id.size(); }
  Vec3 pos(std::size_t n) const { return {position[3 * n], position[3 * n + 1], position[3 * n + 2]}; }
  Vec3 vel(std::size_t n) const { return {velocity[3 * n], velocity[3 * n + 1], velocity[3 * n + 2]}; }
};

}  // namespace hourglass
