// The hot path allocates nothing: global operator new is counted in this test binary.

#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/spline/bspline.hpp"
#include "test_helpers.hpp"

using gaitsweep::testing::g_allocations;

namespace gaitsweep {
namespace {

TEST(NoAllocation, InverseDynamicsDoubleAndADAndSplineEvaluation) {
  const model::Model& m = testing::defaultRobot();
  model::Data d(m);
  model::DataAD dad(m);
  const spline::SplineTrajectory traj(spline::BSpline(5, 32), 6);
  const Eigen::VectorXd p = Eigen::VectorXd::LinSpaced(traj.numParams(), -0.5, 0.5);
  Eigen::Matrix<double, 4, 6> out;
  std::mt19937_64 rng(1);
  const testing::RandomState x = testing::randomState(m, rng);
  Eigen::Matrix<model::AD18, 6, 1> q, v, a;
  model::seedAD(x.q, x.v, x.a, q, v, a);
  const auto ls = model::ContactT<double>::leastSquares();
  const auto share = model::ContactT<model::AD18>::loadShare(model::AD18(0.5), model::AD18(0.5));

  const long before = g_allocations.load();
  for (int i = 0; i < 100; ++i) {
    model::inverseDynamics(m, d, x.q, x.v, x.a, ls);
    model::inverseDynamics(m, dad, q, v, a, share);
    traj.evaluate(p, 0.01 * i, 1.0, 3, out);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(d.tau.sum()));
}

}  // namespace
}  // namespace gaitsweep
