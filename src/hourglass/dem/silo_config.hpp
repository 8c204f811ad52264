#pragma once
// The validated settings of one silo run (`hourglass run CONFIG`). Every key, its unit, range and
// default is documented in docs/config_run.md; parse_silo_config() is the only reader.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/materials.hpp"
#include "hourglass/dem/size_distribution.hpp"
#include "hourglass/dem/species.hpp"
#include "hourglass/dem/wall_list.hpp"

namespace hourglass {
class ConfigFile;
}

namespace hourglass::dem {

// The preset wall lists (dem/silo_geometry.hpp).
enum class Geometry { cylinder, slab, hopper };

struct SiloConfig {
  // [run]
  std::uint64_t seed = 1;
  double dt = 1e-6;              // [s]
  double gravity = 9.81;         // [m/s^2], along -z
  double discharge_time = 1.0;   // [s] simulated after the outlet opens
  bool on_gpu = false;           // run.device = "gpu": the steps on the device engine (gpu/)
  // [particles]
  std::int64_t count = 0;
  SizeDistribution sizes;        // the grains' radii (size_distribution.hpp)
  double radius = 0.0;           // r_p [m]: the radius (mono), the number-mean radius otherwise
  double density = 0.0;          // [kg/m^3]; with several species their number-weighted mean
  // The grain species (particles.species; one without it) and the walls' materials
  // ([[material]] indices, contact.wall_material first; Wall::material indexes this list, -1: the
  // linear law's one).
  std::vector<Species> species;
  std::vector<int> wall_materials;
  // [contact] (and [[material]], [[material_pair]])
  ContactChoice contact_model;       // contact.model, contact.rolling
  // What the chosen model is made of (Model::make), for grain pairs and grain-wall contacts: the
  // linear law's contact.kn ..., or the mixed materials.
  PairProperties particle, wall;
  double face_wall_mu = -1.0;        // slab: the plates' (glass) friction, contact.face_wall_mu; < 0: wall.mu
  MaterialTable materials;           // hertz_mindlin
  std::string particle_material, wall_material;
  double impact_velocity = 0.0;      // [m/s] Hertz: the contact time's impact speed (dt bound, start line);
                                     // linear: the speed kn was made for (contact.youngs_modulus), else 0
  // [silo]
  Geometry geometry = Geometry::cylinder;
  double silo_radius = 0.0;      // cylinder, hopper [m]
  double half_width = 0.0;       // slab: lateral walls at x = +-half_width [m]
  double gap = 0.0;              // slab: plates at y = +-gap/2 [m]
  double height = 0.0;           // domain top [m]
  double hopper_half_angle = 0.0;  // hopper: the cone's half-angle from the vertical [deg]
  std::vector<WallSpec> walls;   // [[wall]] entries, after the preset's walls
  // [outlet]
  double outlet = 0.0;           // orifice radius (cylinder, hopper) or slit half-width (slab) [m]
  // [fill]
  double fill_fraction = 0.3;    // solid fraction of the initial gas
  double settle_energy = 0.0;    // kinetic energy per grain that ends settling [J]
  double settle_min_time = 0.1;  // [s]
  double settle_max_time = 5.0;  // [s]
  // [reinsert]
  bool reinsert = true;
  double reinsert_margin = 0.0;  // [m] below the outlet plane
  double band_gap = 0.0;         // [m] above the column top
  double band_height = 0.0;      // [m]
  double reinsert_velocity = 0.0;  // [m/s], vertical (negative = downward)
  double reinsert_interval = 1e-3; // [s]
  // [neighbor]
  double skin = 0.0;             // [m]
  // [output]
  double log_interval = 0.01;        // [s]
  double snapshot_interval = 0.0;    // [s]; 0 = none
  double snapshot_start = 0.0;       // [s] after the outlet opens
  bool snapshot_contacts = true;
  bool snapshot_files = true;        // false: sample at the snapshot times for in-situ only
  double checkpoint_interval = 0.1;  // [s] simulated; 0 = only at the end
  bool vtk = false;                  // also write the snapshots as VTK XML (ParaView)
  // [initial]
  std::string initial_state;     // checkpoint of another run to start from
  // [watchdog] (dem/watchdog.hpp)
  bool watchdog = true;
  double watchdog_box_margin = 0.0;     // [m] beyond the walls' box
  double watchdog_max_overlap = 0.5;    // deepest overlap allowed, in grain diameters
  double watchdog_energy_factor = 2.0;  // kinetic energy bound, in units of the reference energy

  std::string config_text;       // the deck, for the outputs
  std::string config_name;
  // Every key with the value in effect (defaults included), without the keys that only say how
  // a run starts (initial.state): what a checkpoint's run identity compares (run_identity.hpp).
  std::map<std::string, std::string> effective;

  // Mass of a grain of radius r [kg] (of species k); of a grain of radius r_p (mono) or the mean
  // grain mass.
  double mass_of(double r) const;
  double mass_of(double r, std::size_t k) const;
  double particle_mass() const;
  double layer_area() const;     // horizontal cross-section of the silo [m^2]
};


// Reads and validates every key; throws ConfigError naming the key and the allowed range.
SiloConfig parse_silo_config(const ConfigFile& file);

// Head-on collision figures of the chosen model for two grains of radius r (m* = m(r)/2, R* = r/2;
// of species a and b: their mixed material and m* of their masses) and for an r_p grain on a plane
// wall (m* = m, R* = r_p), at the impact speed c.impact_velocity (Hertz).
CollisionFigures pair_collision(const SiloConfig& c, double radius);
CollisionFigures pair_collision(const SiloConfig& c, double radius, std::size_t a, std::size_t b);
CollisionFigures wall_collision(const SiloConfig& c);

// One line for the start of a run: the model, the pair and wall contact times and restitutions
// (for grains of radius r_p; with a size distribution also the pairs' range), and the time step
// against its bound (t_c / 10 of the lightest pair).
std::string contact_summary(const SiloConfig& c);

}  // namespace hourglass::dem
