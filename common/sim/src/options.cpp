#include "gaitsweep/sim/options.hpp"

#include <stdexcept>

namespace gaitsweep::sim {
namespace {

struct IntegratorName {
  Integrator integrator;
  const char* name;
};
constexpr IntegratorName kIntegrators[] = {
    {Integrator::kRungeKuttaMerson, "rkm"},
    {Integrator::kRungeKutta3, "rk3"},
    {Integrator::kRungeKuttaFeldberg, "rkf"},
    {Integrator::kSemiExplicitEuler2, "semi_explicit_euler2"},
    {Integrator::kVerlet, "verlet"},
};

}  // namespace

Integrator parseIntegrator(const std::string& name) {
  for (const auto& i : kIntegrators)
    if (name == i.name) return i.integrator;
  throw std::invalid_argument("unknown integrator '" + name + "'; allowed: rkm, rk3, rkf, semi_explicit_euler2, verlet");
}

const char* integratorName(Integrator integrator) {
  for (const auto& i : kIntegrators)
    if (integrator == i.integrator) return i.name;
  return "?";
}

Anchor parseAnchor(const std::string& name) {
  if (name == "stance_foot") return Anchor::kStanceFoot;
  if (name == "plan") return Anchor::kPlan;
  throw std::invalid_argument("unknown anchor '" + name + "'; allowed: stance_foot, plan");
}

ContactModel parseContactModel(const std::string& name) {
  if (name == "anchored") return ContactModel::kAnchored;
  if (name == "stribeck") return ContactModel::kStribeck;
  throw std::invalid_argument("unknown contact model '" + name + "'; allowed: anchored, stribeck");
}

const char* contactModelName(ContactModel model) { return model == ContactModel::kAnchored ? "anchored" : "stribeck"; }

const char* anchorName(Anchor anchor) { return anchor == Anchor::kPlan ? "plan" : "stance_foot"; }

}  // namespace gaitsweep::sim
