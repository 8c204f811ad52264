#pragma once
// Synthetic snapshots and brute-force references for the coarse-graining tests.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "hourglass/cg/accumulator.hpp"
#include "hourglass/core/rng.hpp"
#include "hourglass/core/snapshot.hpp"

namespace cgtest {

using hourglass::Rng;
using hourglass::Snapshot;

inline double gaussian(Rng& rng) {
  // Box-Muller; one value per call is enough here.
  const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

inline void add_particle(Snapshot& s, std::int64_t id, double x, double y, double z, double vx, double vy, double vz,
                         double radius, double mass) {
  s.id.push_back(id);
  s.position.insert(s.position.end(), {x, y, z});
  s.velocity.insert(s.velocity.end(), {vx, vy, vz});
  s.angular_velocity.insert(s.angular_velocity.end(), {0.0, 0.0, 0.0});
  s.radius.push_back(radius);
  s.mass.push_back(mass);
}

// Particles uniform in a box, random velocities, random pair contacts between near neighbours
// (forces with normal and tangential parts) and random wall contacts: a stress test for the
// geometry of the engine, not a physical packing.
inline Snapshot random_snapshot(std::uint64_t seed, int n, const hourglass::Vec3& lo, const hourglass::Vec3& hi,
                                double radius, double max_branch, int n_walls) {
  Rng rng(seed);
  Snapshot s;
  for (int i = 0; i < n; ++i)
    add_particle(s, 100 + 7 * i, rng.uniform(lo.x, hi.x), rng.uniform(lo.y, hi.y), rng.uniform(lo.z, hi.z),
                 gaussian(rng), gaussian(rng), gaussian(rng), radius * rng.uniform(0.8, 1.2), rng.uniform(0.5, 1.5));
  s.has_contacts = true;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const auto a = s.pos(static_cast<std::size_t>(i)), b = s.pos(static_cast<std::size_t>(j));
      const auto br = a - b;
      if (hourglass::norm(br) > max_branch) continue;
      s.pair_contacts.i.push_back(s.id[static_cast<std::size_t>(i)]);
      s.pair_contacts.j.push_back(s.id[static_cast<std::size_t>(j)]);
      s.pair_contacts.branch.insert(s.pair_contacts.branch.end(), {br.x, br.y, br.z});
      s.pair_contacts.force.insert(s.pair_contacts.force.end(), {gaussian(rng), gaussian(rng), gaussian(rng)});
    }
  for (int k = 0; k < n_walls; ++k) {
    const auto i = static_cast<std::size_t>(rng.uniform() * n);
    const auto a = s.pos(i);
    s.wall_contacts.id.push_back(s.id[i]);
    s.wall_contacts.wall.push_back(k % 3);
    s.wall_contacts.point.insert(s.wall_contacts.point.end(),
                                 {a.x + radius * gaussian(rng), a.y + radius * gaussian(rng), a.z - radius});
    s.wall_contacts.force.insert(s.wall_contacts.force.end(), {gaussian(rng), gaussian(rng), 1.0 + gaussian(rng)});
  }
  return s;
}

}  // namespace cgtest
