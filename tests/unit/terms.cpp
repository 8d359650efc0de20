#include "terms.hpp"

#include <map>

#include "coop/core/error.hpp"

namespace coop::model {
namespace {
std::map<std::string, TermFactory>& registry() {
  static std::map<std::string, TermFactory> terms;
  return terms;
}
}  // namespace

bool TermRegistry::add(const std::string& name, TermFactory factory) {
  if (!registry().emplace(name, std::move(factory)).second) throw Error("TermRegistry: term '" + name + "' registered twice");
  return true;
}

std::vector<std::string> TermRegistry::names() {
  std::vector<std::string> out;
  for (const auto& entry : registry()) out.push_back(entry.first);
  return out;
}

std::unique_ptr<DifferentiableTerm> TermRegistry::make(const std::string& name) {
  const auto it = registry().find(name);
  if (it == registry().end()) throw Error("TermRegistry: no term named '" + name + "'");
  return it->second();
}

}  // namespace coop::model
