// Our stance-rooted inverse dynamics against Simbody's, on a model Simbody builds from the
// same URDF as a floating-base tree (base Planar + Pins), independently of our loader.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/sim/simbody_biped.hpp"
#include "simbody_residual.hpp"
#include "test_helpers.hpp"

namespace gaitsweep {
namespace {

using model::ContactT;
using model::Data;

enum class Case { kSingle, kLeastSquares, kLoadShare };

class SimbodyAgreement : public ::testing::TestWithParam<Case> {};

TEST_P(SimbodyAgreement, InverseDynamicsMatchesOn200RandomStates) {
  const model::Model& m = testing::defaultRobot();
  const sim::SimbodyBiped sim(m.urdf_text, m.gravity);
  Data d(m);
  std::mt19937_64 rng(20261213 + static_cast<int>(GetParam()));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst_rel = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    ContactT<double> contact = ContactT<double>::single();
    if (GetParam() == Case::kLeastSquares) contact = ContactT<double>::leastSquares();
    if (GetParam() == Case::kLoadShare) contact = ContactT<double>::loadShare(unit(rng), unit(rng));
    model::inverseDynamics(m, d, x.q, x.v, x.a, contact);
    const testing::Residual r = testing::simbodyResidual(sim, m, d, x.q, x.v, x.a);

    // Scale: the largest generalized force in play.
    double scale = m.total_mass * m.gravity;
    for (int j = 0; j < 6; ++j) scale = std::max(scale, std::abs(d.tau[j]));
    ASSERT_LE(SimTK::max(SimTK::abs(r.with_tau)), 1e-8 * scale) << "trial " << trial;
    worst_rel = std::max(worst_rel, SimTK::max(SimTK::abs(r.with_tau)) / scale);
  }
  RecordProperty("worst_relative_residual", std::to_string(worst_rel));
}

INSTANTIATE_TEST_SUITE_P(Phases, SimbodyAgreement,
                         ::testing::Values(Case::kSingle, Case::kLeastSquares, Case::kLoadShare),
                         [](const auto& info) {
                           switch (info.param) {
                             case Case::kSingle: return std::string("SingleSupport");
                             case Case::kLeastSquares: return std::string("DoubleLeastSquares");
                             default: return std::string("DoubleLoadShare");
                           }
                         });

TEST(SimbodyAgreement, JointTorquesEqualSimbodysPerJoint) {
  const model::Model& m = testing::defaultRobot();
  const sim::SimbodyBiped sim(m.urdf_text, m.gravity);
  Data d(m);
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    model::inverseDynamics(m, d, x.q, x.v, x.a, ContactT<double>::loadShare(0.3, 0.6));
    const testing::Residual r = testing::simbodyResidual(sim, m, d, x.q, x.v, x.a);
    SimTK::State state = sim.system().getDefaultState();
    for (int j = 0; j < 6; ++j) {
      const SimTK::MobilizedBody& pin = sim.joint(m.joint_names[j]);
      const double tau_sim = sim.pinSign(m.joint_names[j]) * r.without_tau[pin.getFirstUIndex(state)];
      EXPECT_NEAR(tau_sim, d.tau[j], 1e-8 * std::max(1.0, std::abs(d.tau[j])))
          << m.joint_names[j] << " trial " << trial;
    }
    // Base rows: our contact wrenches balance the floating base exactly.
    const int ub = sim.base().getFirstUIndex(state);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(r.without_tau[ub + i], 0.0, 1e-8 * m.total_mass * m.gravity);
  }
}

}  // namespace
}  // namespace gaitsweep
