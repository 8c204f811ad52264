#include "hourglass/dem/species.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/core/rng.hpp"
#include "hourglass/dem/materials.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::dem {

std::vector<double> number_fractions_from_mass(const std::vector<double>& mass_fractions,
                                               const std::vector<double>& densities) {
  std::vector<double> p(mass_fractions.size());
  double norm = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) norm += p[k] = mass_fractions[k] / densities[k];
  for (double& q : p) q /= norm;
  return p;
}

std::vector<std::uint16_t> assign_species(const std::vector<double>& number_fractions, std::uint64_t seed,
                                          std::size_t count) {
  std::vector<std::uint16_t> out(count, 0);
  const std::size_t S = number_fractions.size();
  if (S <= 1) return out;
  std::vector<std::size_t> n(S);
  std::vector<double> rest(S);
  std::size_t given = 0;
  for (std::size_t k = 0; k < S; ++k) {
    const double want = number_fractions[k] * static_cast<double>(count);
    n[k] = static_cast<std::size_t>(std::floor(want));
    rest[k] = want - static_cast<double>(n[k]);
    given += n[k];
  }
  std::vector<std::size_t> by_rest(S);
  std::iota(by_rest.begin(), by_rest.end(), std::size_t{0});
  std::stable_sort(by_rest.begin(), by_rest.end(), [&](std::size_t a, std::size_t b) { return rest[a] > rest[b]; });
  for (std::size_t u = 0; given < count; ++u, ++given) ++n[by_rest[u % S]];
  std::size_t at = 0;
  for (std::size_t k = 0; k < S; ++k)
    for (std::size_t c = 0; c < n[k]; ++c) out[at++] = static_cast<std::uint16_t>(k);
  Rng rng(seed ^ 0x7370656369657331ULL);  // "species1": a stream apart from the fill's and the radii's
  for (std::size_t k = count; k > 1; --k) {  // Fisher-Yates
    const std::size_t j = static_cast<std::size_t>(rng.next_u64() % k);
    std::swap(out[k - 1], out[j]);
  }
  return out;
}

std::vector<Species> read_species(const ConfigSection& particles, const ConfigSection& contact, const MaterialTable& t,
                                  double density) {
  std::vector<Species> out;
  std::vector<std::string> names;
  if (particles.has("species")) {
    if (contact.has("particle_material"))
      throw ConfigError(fmt::format("{}: give the grains' materials as particles.species or as contact.particle_material, "
                                    "not both", contact.where("particle_material")));
    names = particles.string_list("species", {});
    if (names.empty()) throw ConfigError(fmt::format("{} must name at least one [[material]]", particles.where("species")));
    if (names.size() > 16)
      throw ConfigError(fmt::format("{} names {} species; at most 16", particles.where("species"), names.size()));
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (t.find(names[k]) < 0)
        throw ConfigError(fmt::format("{}: no [[material]] is named \"{}\"", particles.where("species"), names[k]));
      for (std::size_t j = 0; j < k; ++j)
        if (names[j] == names[k])
          throw ConfigError(fmt::format("{}: the species \"{}\" is listed twice", particles.where("species"), names[k]));
    }
  } else {
    const bool one = t.materials.size() == 1;
    const std::string name = one ? contact.string("particle_material", t.materials[0].name)
                                 : contact.required_string("particle_material");
    if (t.find(name) < 0)
      throw ConfigError(fmt::format("{} = \"{}\": no [[material]] has that name", contact.where("particle_material"),
                                    name));
    names = {name};
  }
  for (const std::string& n : names) {
    Species sp;
    sp.material = n;
    sp.material_index = t.find(n);
    const Material& m = t.materials[static_cast<std::size_t>(sp.material_index)];
    if (m.density > 0.0 && density > 0.0 && m.density != density)
      throw ConfigError(fmt::format("the grains' material \"{}\" has density {:g} kg/m^3 but particles.density = {:g} "
                                    "kg/m^3: give one density (particles.density serves the materials that give none)",
                                    m.name, m.density, density));
    sp.density = m.density > 0.0 ? m.density : density;
    if (!(sp.density > 0.0))
      throw ConfigError(fmt::format("{}: required: the grains' material \"{}\" gives no density",
                                    particles.where("density"), m.name));
    out.push_back(sp);
  }
  const bool by_number = particles.has("species_number_fractions"), by_mass = particles.has("species_mass_fractions");
  if (names.size() > 1 && by_number == by_mass)
    throw ConfigError(fmt::format("{}: give exactly one of particles.species_number_fractions and "
                                  "particles.species_mass_fractions", particles.where("species")));
  if (by_number || by_mass) {
    const char* key = by_mass ? "species_mass_fractions" : "species_number_fractions";
    if (by_number && by_mass)
      throw ConfigError(fmt::format("{}: give one of particles.species_number_fractions and "
                                    "particles.species_mass_fractions", particles.where(key)));
    const std::vector<double> w = particles.number_list(key, {}, Range{0.0, 1.0, true, false}, "(dimensionless)");
    if (w.size() != names.size())
      throw ConfigError(fmt::format("{} has {} values for the {} particles.species", particles.where(key), w.size(),
                                    names.size()));
    double sum = 0.0;
    for (double x : w) sum += x;
    if (std::fabs(sum - 1.0) > 1e-6)
      throw ConfigError(fmt::format("{} sum to {:.9g}, not 1 (within 1e-6)", particles.where(key), sum));
    std::vector<double> rho;
    for (const Species& sp : out) rho.push_back(sp.density);
    // By number: the same normalisation with unit densities.
    const std::vector<double> p = number_fractions_from_mass(w, by_mass ? rho : std::vector<double>(w.size(), 1.0));
    for (std::size_t k = 0; k < p.size(); ++k) out[k].number_fraction = p[k];
  }
  return out;
}

}  // namespace hourglass::dem
