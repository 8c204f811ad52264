#pragma once
// The particle store: structure of arrays, one entry per sphere. Indices [0, n_owned) are the
// particles this process integrates; [n_owned, size()) is reserved for ghost copies (halo of a
// neighbouring domain), which take part in contacts but are not integrated. Ids are stable labels
// that survive reordering; indices change at every neighbour-list rebuild (spatial sort).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hourglass::dem {

struct ParticleStore {
  std::size_t n_owned = 0;
  std::size_t n_ghost = 0;

  std::vector<std::int64_t> id;
  std::vector<double> x, y, z;     // position [m]
  std::vector<double> vx, vy, vz;  // velocity [m/s]
  std::vector<double> wx, wy, wz;  // angular velocity [rad/s]
  std::vector<double> fx, fy, fz;  // contact force of the last force evaluation [N]
  std::vector<double> tx, ty, tz;  // contact torque of the last force evaluation [N m]
  std::vector<double> radius;      // [m]
  std::vector<double> mass;        // [kg]
  std::vector<double> inv_mass;    // [1/kg]
  std::vector<double> inv_inertia; // 1 / (2/5 m r^2) [1/(kg m^2)]

  std::size_t size() const { return id.size(); }

  // Appends an owned particle (valid only while there are no ghosts).
  void add(std::int64_t pid, double px, double py, double pz, double r, double m) {
    id.push_back(pid);
    x.push_back(px); y.push_back(py); z.push_back(pz);
    for (auto* a : {&vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz}) a->push_back(0.0);
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * r * r));
    n_owned = id.size();
  }

  std::vector<std::vector<double>*> double_arrays() {
    return {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz,
            &tx, &ty, &tz, &radius, &mass, &inv_mass, &inv_inertia};
  }

  // new[k] = old[order[k]] for every array; `scratch` is reused storage.
  void permute(const std::vector<std::uint32_t>& order, std::vector<double>& scratch,
               std::vector<std::int64_t>& id_scratch) {
    const std::size_t n = order.size();
    scratch.resize(n);
    for (auto* a : double_arrays()) {
      for (std::size_t k = 0; k < n; ++k) scratch[k] = (*a)[order[k]];
      a->swap(scratch);
      scratch.resize(n);
    }
    id_scratch.resize(n);
    for (std::size_t k = 0; k < n; ++k) id_scratch[k] = id[order[k]];
    id.swap(id_scratch);
  }

  // Keeps the particles with keep[k] != 0, in order.
  void compact(const std::vector<char>& keep) {
    std::size_t out = 0;
    const std::size_t n = size();
    auto arrays = double_arrays();
    for (std::size_t k = 0; k < n; ++k) {
      if (!keep[k]) continue;
      for (auto* a : arrays) (*a)[out] = (*a)[k];
      id[out] = id[k];
      ++out;
    }
    for (auto* a : arrays) a->resize(out);
    id.resize(out);
    n_owned = out;
    n_ghost = 0;
  }
};

}  // namespace hourglass::dem
