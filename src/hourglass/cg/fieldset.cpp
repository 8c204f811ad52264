#include "hourglass/cg/fieldset.hpp"

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cg {

std::size_t Field::component(const std::string& comp) const {
  for (std::size_t k = 0; k < components.size(); ++k)
    if (components[k] == comp) return k;
  throw Error(fmt::format("field '{}' has no component '{}'", name, comp));
}

bool FieldSet::has(const std::string& name) const {
  for (const auto& f : fields)
    if (f.name == name) return true;
  return false;
}

const Field& FieldSet::field(const std::string& name) const {
  for (const auto& f : fields)
    if (f.name == name) return f;
  throw Error(fmt::format("no field '{}' in this coarse-graining", name));
}

Field& FieldSet::field(const std::string& name) {
  for (auto& f : fields)
    if (f.name == name) return f;
  throw Error(fmt::format("no field '{}' in this coarse-graining", name));
}

}  // namespace hourglass::cg
