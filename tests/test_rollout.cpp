// The rollout engine: Simbody with compliant sole contact walks the library's gaits under the
// paper's controller, and its verdict separates walking from falling.

#include <cmath>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/sim/rollout.hpp"
#include "test_helpers.hpp"

namespace gaitsweep {
namespace {

/// Optimal gaits, solved once per test program.
const Eigen::VectorXd& optimalGait(double ks, double kt, gait::Cost cost) {
  static std::map<std::tuple<double, double, int>, Eigen::VectorXd> cache;
  const auto key = std::make_tuple(ks, kt, static_cast<int>(cost));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  static const testing::GaitFixture f;
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, gait::Task{ks, kt}, cost);
  const gait::SolveResult r = gait::solve(problem, f.start, 1);
  EXPECT_TRUE(r.converged()) << gait::statusName(r.status);
  return cache.emplace(key, r.x).first->second;
}

sim::PlannedGait plan(double ks, double kt, gait::Cost cost) {
  static const testing::GaitFixture f;
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, gait::Task{ks, kt}, cost);
  return sim::planGait(problem, optimalGait(ks, kt, cost));
}

std::string describe(const sim::RolloutResult& r) {
  std::ostringstream s;
  s << (r.walked ? "walked" : "failed") << " cause=" << sim::causeName(r.cause) << " fell_at=" << r.fell_at_s
    << " pitch=" << r.metrics.max_pitch_error << " x=" << r.metrics.max_base_x_error
    << " z=" << r.metrics.max_base_height_error << " slip=" << r.metrics.max_slip
    << " td=" << r.metrics.max_touchdown_error << " cop_rms=" << r.metrics.cop_rms
    << " cop_max=" << r.metrics.cop_max << " tau=" << r.metrics.max_torque_ratio
    << " sat=" << r.metrics.saturated_fraction << " rtf=" << r.metrics.realtime_factor;
  return s.str();
}

TEST(Rollout, AnOptimalGaitWalksTenSteps) {
  const sim::PlannedGait g = plan(0.4, 0.8, gait::Cost::kVelocity);
  sim::RolloutOptions o;
  const sim::RolloutResult r = sim::rollout(testing::defaultRobot(), g, o, {true});
  std::ofstream log("rollout_0.4_0.8.csv");
  sim::writeRolloutLog(log, testing::defaultRobot(), r.log);
  EXPECT_TRUE(r.walked) << describe(r);
  RecordProperty("metrics", describe(r));
  std::printf("%s\n", describe(r).c_str());
}

}  // namespace
}  // namespace gaitsweep
