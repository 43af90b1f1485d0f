// The hot path allocates nothing: global operator new is counted in this test binary.

#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include "gaitsweep/gait/problem.hpp"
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

TEST(NoAllocation, GaitProblemEvaluateWithAndWithoutDerivatives) {
  const testing::GaitFixture f;
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, {0.6, 0.8}, gait::Cost::kTorque);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(problem.numVariables());
  for (int i = 0; i < x.size(); ++i) x[i] = 0.01 * std::sin(0.3 * i);
  gait::Evaluation values, derivatives;
  problem.evaluate(x, false, values);  // sizes the evaluations
  problem.evaluate(x, true, derivatives);
  const long before = g_allocations.load();
  for (int i = 0; i < 5; ++i) {
    problem.evaluate(x, false, values);
    problem.evaluate(x, true, derivatives);
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "GaitProblem::evaluate allocated";
  EXPECT_DOUBLE_EQ(values.cost, derivatives.cost);
  EXPECT_TRUE(derivatives.jacobian.allFinite());
}

}  // namespace
}  // namespace gaitsweep
