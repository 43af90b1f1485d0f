#include "gaitsweep/sim/options.hpp"

#include <stdexcept>

#include "gaitsweep/sim/simbody_biped.hpp"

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

std::unique_ptr<SimTK::Integrator> makeIntegrator(const SimTK::System& system, const RolloutOptions& options) {
  std::unique_ptr<SimTK::Integrator> integ;
  switch (options.integrator) {
    case Integrator::kRungeKuttaMerson: integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system); break;
    case Integrator::kRungeKutta3: integ = std::make_unique<SimTK::RungeKutta3Integrator>(system); break;
    case Integrator::kRungeKuttaFeldberg: integ = std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(system); break;
    case Integrator::kSemiExplicitEuler2: integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system); break;
    case Integrator::kVerlet: integ = std::make_unique<SimTK::VerletIntegrator>(system); break;
  }
  integ->setAccuracy(options.accuracy);
  const double hold = 1.0 / options.controller.control_rate_hz;
  integ->setMaximumStepSize(options.max_step_s > 0.0 ? options.max_step_s : hold);
  return integ;
}

}  // namespace gaitsweep::sim
