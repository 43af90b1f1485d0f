// The kinematic nominal step: its inverse kinematics puts the feet where the task says,
// its spline fit is close and cyclic, and the scan evaluates it.

#include <cmath>

#include <gtest/gtest.h>

#include "gaitsweep/gait/nominal.hpp"
#include "gaitsweep/gait/nominal_scan.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/model/dynamics.hpp"
#include "test_helpers.hpp"

namespace gaitsweep::gait {
namespace {

struct Fixture : ::testing::Test {
  const model::Model& m = testing::defaultRobot();
  spline::SplineTrajectory traj{spline::BSpline(5, 32), 6};
  spline::CyclicSubspace cyclic{traj, {3, 4, 5, 0, 1, 2}, 3};
  StartOptions options;
  double rp = 0.8;
};

using NominalStep = Fixture;

TEST_F(NominalStep, InverseKinematicsPlacesTheFeet) {
  model::Data d(m);
  const Vec6 zero = Vec6::Zero();
  for (const Task task : {Task{0.0, 0.6}, Task{0.6, 0.8}, Task{1.2, 1.08}}) {
    for (double s = 0.0; s <= 1.0; s += 0.05) {
      const Vec6 q = nominalJointAngles(m, task, rp, options, s);
      model::forwardKinematics(m, d, q, zero, zero);
      EXPECT_NEAR(d.theta[model::body::kBase], 0.0, 1e-12);
      if (s == 0.0 || s >= rp) {
        EXPECT_NEAR(d.theta[model::body::kSwingFoot], 0.0, 1e-12);
      }
      EXPECT_NEAR(d.p[model::body::kBase].y(), nominalBaseHeight(m, task, rp, options), 1e-12);
      if (s == 0.0) {
        EXPECT_NEAR(d.swing_ref.x(), -0.5 * task.ks_m, 1e-12);
      }
      if (s >= rp) {
        EXPECT_NEAR(d.swing_ref.x(), 0.5 * task.ks_m, 1e-12);
        EXPECT_NEAR(d.swing_ref.y(), 0.0, 1e-12);
      } else {
        EXPECT_GE(d.swing_ref.y(), -1e-12);
      }
      for (int j = 0; j < 6; ++j) {
        EXPECT_GE(q[j], m.limits[j].lower) << "joint " << j << " s " << s;
        EXPECT_LE(q[j], m.limits[j].upper) << "joint " << j << " s " << s;
      }
    }
  }
}

TEST_F(NominalStep, IsCyclicAfterTheLegSwap) {
  const Task task{0.8, 0.9};
  const Vec6 start = nominalJointAngles(m, task, rp, options, 0.0);
  const Vec6 end = nominalJointAngles(m, task, rp, options, 1.0);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(end[j], start[m.leg_swap[j]], 1e-12);
}

TEST_F(NominalStep, SplineFitIsCloseAndExactlyCyclic) {
  const Task task{0.6, 0.8};
  const Eigen::VectorXd z = fitNominalStep(m, traj, cyclic, task, rp, options);
  ASSERT_EQ(z.size(), 174);
  const Eigen::VectorXd p = cyclic.toP(z);
  EXPECT_LT(cyclicError(m, traj, p, task.kt_s, 3), 1e-12);
  Eigen::Matrix<double, 4, 6> x;
  for (double s = 0.0; s <= 1.0; s += 0.01) {
    traj.evaluate(p, s * task.kt_s, task.kt_s, 0, x);
    const Vec6 q = nominalJointAngles(m, task, rp, options, s);
    EXPECT_LT((x.row(0).transpose() - q).cwiseAbs().maxCoeff(), 1e-3) << "s " << s;
  }
}

TEST_F(NominalStep, OutOfReachStrideIsRejected) {
  EXPECT_THROW(nominalJointAngles(m, Task{2.5, 0.8}, rp, options, 0.0), std::invalid_argument);
}

TEST_F(NominalStep, ScanEvaluatesEveryGridPoint) {
  const std::vector<ScanRow> rows =
      scanNominal(m, traj, cyclic, {0.0, 0.6}, {0.6, 1.0}, rp, options, 0.002);
  ASSERT_EQ(rows.size(), 4u);
  for (const ScanRow& r : rows) {
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_LT(r.cyclic_error, 1e-12);
    EXPECT_LT(r.fit_rms, 1e-3);
    // Standing weight within a factor: the nominal step is slow enough to press the ground.
    EXPECT_GT(r.summary.min_normal_force, 0.5 * m.total_mass * m.gravity);
    EXPECT_LT(r.summary.max_placement_error, 2e-3);
    EXPECT_GT(r.summary.max_torque_ratio, 0.0);
  }
  // Faster steps need larger velocities.
  EXPECT_GT(rows[2].summary.max_velocity_ratio, rows[3].summary.max_velocity_ratio);
}

}  // namespace
}  // namespace gaitsweep::gait
