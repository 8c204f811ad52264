#pragma once
// The particle store: one entry per sphere, its fields grouped into three records by the pass that
// reads them together. Indices [0, n_owned) are the particles this process integrates;
// [n_owned, size()) are ghost copies (halo of a neighbouring domain), which take part in contacts
// with owned grains but are not integrated; whoever owns them sets their fields. Ids are stable
// labels that survive reordering; the indices of owned grains change at every neighbour-list
// rebuild (spatial sort), ghosts keep theirs.
//
// Why records and not one array per field: every pass of a step reads most fields of a grain, and
// the pair kernel reads 11 fields of each partner j at a scattered index. With one array per field
// that is 11 cache lines per partner and ~20 concurrent streams per pass, which run from memory
// once the arrays outgrow the last-level cache (~20k grains here). As records it is one and a half
// lines per partner, loaded whole and transposed in registers, and 3-4 streams per pass.
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace hourglass::dem {

// What the pair kernel and the touch test read of a grain: one cache line (full: the species is in
// GrainSpin).
struct alignas(64) GrainMotion {
  double x, y, z;     // position [m]
  double radius;      // [m]
  double vx, vy, vz;  // velocity [m/s]
  double mass;        // [kg]
};

// The pair kernel reads the spin of both grains of a contact, and with it their species (which
// pair of materials the contact is made of: EngineSettings::materials).
struct alignas(32) GrainSpin {
  double wx, wy, wz;            // angular velocity [rad/s]
  std::uint16_t species = 0;    // index of the grain's species (0 with one species)
  std::uint16_t spare[3] = {};  // zero
};

// What the kicks read besides motion and spin. The pair kernel adds a contact's torque as the quad
// (tx, ty, tz, 0), which leaves inv_inertia as it is.
struct alignas(64) GrainLoad {
  double fx, fy, fz;    // contact force of the last force evaluation [N]
  double inv_mass;      // [1/kg]
  double tx, ty, tz;    // contact torque of the last force evaluation [N m]
  double inv_inertia;   // 1 / (2/5 m r^2) [1/(kg m^2)]
};

static_assert(sizeof(GrainMotion) == 64 && sizeof(GrainSpin) == 32 && sizeof(GrainLoad) == 64,
              "the pair kernel loads the records as 8, 4 and 8 doubles");

struct ParticleStore {
  std::size_t n_owned = 0;
  std::size_t n_ghost = 0;

  std::vector<std::int64_t> id;
  std::vector<GrainMotion> motion;
  std::vector<GrainSpin> spin;
  std::vector<GrainLoad> load;

  std::size_t size() const { return id.size(); }

  // Field access by name, for code off the hot path.
  double& x(std::size_t i) { return motion[i].x; }
  double& y(std::size_t i) { return motion[i].y; }
  double& z(std::size_t i) { return motion[i].z; }
  double& vx(std::size_t i) { return motion[i].vx; }
  double& vy(std::size_t i) { return motion[i].vy; }
  double& vz(std::size_t i) { return motion[i].vz; }
  double& wx(std::size_t i) { return spin[i].wx; }
  double& wy(std::size_t i) { return spin[i].wy; }
  double& wz(std::size_t i) { return spin[i].wz; }
  double& fx(std::size_t i) { return load[i].fx; }
  double& fy(std::size_t i) { return load[i].fy; }
  double& fz(std::size_t i) { return load[i].fz; }
  double& tx(std::size_t i) { return load[i].tx; }
  double& ty(std::size_t i) { return load[i].ty; }
  double& tz(std::size_t i) { return load[i].tz; }
  double x(std::size_t i) const { return motion[i].x; }
  double y(std::size_t i) const { return motion[i].y; }
  double z(std::size_t i) const { return motion[i].z; }
  double vx(std::size_t i) const { return motion[i].vx; }
  double vy(std::size_t i) const { return motion[i].vy; }
  double vz(std::size_t i) const { return motion[i].vz; }
  double wx(std::size_t i) const { return spin[i].wx; }
  double wy(std::size_t i) const { return spin[i].wy; }
  double wz(std::size_t i) const { return spin[i].wz; }
  double fx(std::size_t i) const { return load[i].fx; }
  double fy(std::size_t i) const { return load[i].fy; }
  double fz(std::size_t i) const { return load[i].fz; }
  double tx(std::size_t i) const { return load[i].tx; }
  double ty(std::size_t i) const { return load[i].ty; }
  double tz(std::size_t i) const { return load[i].tz; }
  double radius(std::size_t i) const { return motion[i].radius; }
  double mass(std::size_t i) const { return motion[i].mass; }
  double inv_mass(std::size_t i) const { return load[i].inv_mass; }
  double inv_inertia(std::size_t i) const { return load[i].inv_inertia; }
  std::uint16_t species(std::size_t i) const { return spin[i].species; }
  std::uint16_t& species(std::size_t i) { return spin[i].species; }
  double max_radius() const {
    double r = 0.0;
    for (const GrainMotion& m : motion) r = m.radius > r ? m.radius : r;
    return r;
  }

  // Appends an owned particle at rest (valid only while there are no ghosts).
  void add(std::int64_t pid, double px, double py, double pz, double r, double m, std::uint16_t species = 0) {
    append(pid, px, py, pz, r, m, species);
    n_owned = id.size();
  }
  // Appends a ghost at rest, after the owned particles and the ghosts before it.
  void add_ghost(std::int64_t pid, double px, double py, double pz, double r, double m, std::uint16_t species = 0) {
    append(pid, px, py, pz, r, m, species);
    ++n_ghost;
  }

  // The stored fields one by one, in the order of kFieldNames (checkpoints keep one dataset per
  // field, so that files do not depend on the in-memory layout).
  static constexpr int kFieldCount = 19;
  static constexpr const char* kFieldNames[kFieldCount] = {
      "x",  "y",  "z",  "vx", "vy", "vz", "wx",     "wy",   "wz",       "fx",
      "fy", "fz", "tx", "ty", "tz", "radius", "mass", "inv_mass", "inv_inertia"};
  double& field(int f, std::size_t i) { return field_of(*this, f, i); }
  double field(int f, std::size_t i) const { return field_of(*this, f, i); }
  std::vector<double> column(int f) const {
    std::vector<double> out(size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = field(f, i);
    return out;
  }
  // Sizes the records to values.size() grains (new grains of species 0); the caller keeps `id` the
  // same size.
  void set_column(int f, const std::vector<double>& values) {
    resize_records(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) field(f, i) = values[i];
  }
  // The species of every grain (checkpoints keep it as a dataset of its own), and its inverse.
  std::vector<std::int32_t> species_column() const {
    std::vector<std::int32_t> out(size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = spin[i].species;
    return out;
  }
  void set_species_column(const std::vector<std::int32_t>& values) {
    resize_records(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) spin[i].species = static_cast<std::uint16_t>(values[i]);
  }

  // new[k] = old[order[k]] for every record; `scratch` is reused storage.
  void permute(const std::vector<std::uint32_t>& order, ParticleStore& scratch) {
    const std::size_t n = order.size();
    scratch.id.resize(n);
    scratch.motion.resize(n);
    scratch.spin.resize(n);
    scratch.load.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t o = order[k];
      scratch.id[k] = id[o];
      scratch.motion[k] = motion[o];
      scratch.spin[k] = spin[o];
      scratch.load[k] = load[o];
    }
    id.swap(scratch.id);
    motion.swap(scratch.motion);
    spin.swap(scratch.spin);
    load.swap(scratch.load);
  }

  // Keeps the particles with keep[k] != 0, in order (owned ones and ghosts alike).
  void compact(const std::vector<char>& keep) {
    std::size_t out = 0, owned = 0;
    const std::size_t n = size();
    for (std::size_t k = 0; k < n; ++k) {
      if (!keep[k]) continue;
      if (k < n_owned) ++owned;
      id[out] = id[k];
      motion[out] = motion[k];
      spin[out] = spin[k];
      load[out] = load[k];
      ++out;
    }
    id.resize(out);
    motion.resize(out);
    spin.resize(out);
    load.resize(out);
    n_owned = owned;
    n_ghost = out - owned;
  }

 private:
  void resize_records(std::size_t n) {
    if (motion.size() == n) return;
    motion.resize(n);
    spin.resize(n);
    load.resize(n);
  }
  void append(std::int64_t pid, double px, double py, double pz, double r, double m, std::uint16_t species) {
    id.push_back(pid);
    motion.push_back(GrainMotion{px, py, pz, r, 0.0, 0.0, 0.0, m});
    spin.push_back(GrainSpin{0.0, 0.0, 0.0, species, {}});
    load.push_back(GrainLoad{0.0, 0.0, 0.0, 1.0 / m, 0.0, 0.0, 0.0, 1.0 / (0.4 * m * r * r)});
  }
  // One switch for both constnesses: S is ParticleStore or const ParticleStore.
  template <class S>
  static std::conditional_t<std::is_const_v<S>, const double&, double&> field_of(S& p, int f, std::size_t i) {
    switch (f) {
      case 0: return p.motion[i].x;
      case 1: return p.motion[i].y;
      case 2: return p.motion[i].z;
      case 3: return p.motion[i].vx;
      case 4: return p.motion[i].vy;
      case 5: return p.motion[i].vz;
      case 6: return p.spin[i].wx;
      case 7: return p.spin[i].wy;
      case 8: return p.spin[i].wz;
      case 9: return p.load[i].fx;
      case 10: return p.load[i].fy;
      case 11: return p.load[i].fz;
      case 12: return p.load[i].tx;
      case 13: return p.load[i].ty;
      case 14: return p.load[i].tz;
      case 15: return p.motion[i].radius;
      case 16: return p.motion[i].mass;
      case 17: return p.load[i].inv_mass;
      default: return p.load[i].inv_inertia;
    }
  }
};

}  // namespace hourglass::dem
