#pragma once
// Shared fixtures for the tests: the default robot and seeded random states.

#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Core>

#include "gaitsweep/model/model.hpp"

#if __has_include("gaitsweep/gait/options.hpp")
#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/spline/bspline.hpp"
#define GAITSWEEP_TEST_HAS_GAIT 1
#endif

namespace gaitsweep::testing {

inline std::string sourcePath(const std::string& relative) {
  return std::string(GAITSWEEP_SOURCE_DIR) + "/" + relative;
}

/// A whole file as text ("" when it cannot be read).
inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline const model::Model& defaultRobot() {
  static const model::Model m = model::loadModel(sourcePath("models/biped6.urdf"));
  return m;
}

/// A random joint state: q inside the limits, q̇ and q̈ of walking magnitude.
struct RandomState {
  Eigen::Matrix<double, 6, 1> q, v, a;
};

inline RandomState randomState(const model::Model& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0), sym(-1.0, 1.0);
  RandomState s;
  for (int j = 0; j < 6; ++j) {
    const model::JointLimits& l = m.limits[j];
    s.q[j] = l.lower + (l.upper - l.lower) * unit(rng);
    s.v[j] = 4.0 * sym(rng);
    s.a[j] = 30.0 * sym(rng);
  }
  return s;
}

#ifdef GAITSWEEP_TEST_HAS_GAIT
/// The default robot with the default spline, its cyclic subspace and default options.
struct GaitFixture {
  const model::Model& m = defaultRobot();
  spline::SplineTrajectory traj{spline::BSpline(5, 32), 6};
  spline::CyclicSubspace cyclic{traj, {3, 4, 5, 0, 1, 2}, 3};
  gait::ProblemOptions options;
  gait::StartOptions start;
};
#endif

}  // namespace gaitsweep::testing
