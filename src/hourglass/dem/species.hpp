#pragma once
// The grain species of a run (particles.species: each a [[material]]): the deck's keys, their
// number fractions from number or mass fractions, and the species of every grain, by id.
#include <cstdint>
#include <string>
#include <vector>

namespace hourglass {
class ConfigSection;
}

namespace hourglass::dem {

struct MaterialTable;

struct Species {
  std::string material;     // the [[material]] name ("" for the linear law's one species)
  int material_index = -1;  // in the run's MaterialTable (-1: the linear law)
  double density = 0.0;     // [kg/m^3]
  double number_fraction = 1.0;
};

// Reads particles.species (each a [[material]] of t) with particles.species_number_fractions or
// species_mass_fractions, or without it one species, contact.particle_material. A species' density
// is its material's, else `density` (particles.density; 0: not given). Throws ConfigError naming
// the key, or the name no [[material]] has.
std::vector<Species> read_species(const ConfigSection& particles, const ConfigSection& contact, const MaterialTable& t,
                                  double density);

// Number fractions from fractions by mass of species of these densities (the same size
// distribution for all: a mass fraction w_k is a number fraction ~ w_k / rho_k), normalised.
std::vector<double> number_fractions_from_mass(const std::vector<double>& mass_fractions,
                                               const std::vector<double>& densities);

// The species of grains 0..count-1 (by id): round(count p_k) of species k (largest remainders
// take the grains left over), placed at random ids by a stream of the seed.
std::vector<std::uint16_t> assign_species(const std::vector<double>& number_fractions, std::uint64_t seed,
                                          std::size_t count);

}  // namespace hourglass::dem
