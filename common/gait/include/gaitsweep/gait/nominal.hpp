#pragma once
/// \file
/// The kinematic nominal step for a task point: inverse kinematics of a smooth base and
/// swing-foot profile, fitted by a cyclic spline. It seeds the optimizer's starts.
///
/// Profiles over normalized time s ∈ [0, 1], r = r_p:
///  - base upright (pitch 0), hip height h, hip x = (k_s/2)(s − r/2): constant speed and
///    exactly cyclic after the leg swap and the k_s/2 shift of the origin;
///  - swing sole point in single support: x = −k_s/2 + k_s m(σ), z = a · 64 σ³(1 − σ)³ with
///    σ = s / r and m the minimum-jerk profile 10σ³ − 15σ⁴ + 6σ⁵ (zero velocity and
///    acceleration at lift-off and touchdown); planted at (k_s/2, 0) in double support;
///  - both feet flat, except that mid-swing the swing ankle is blended (weight sin²(πσ))
///    towards a smooth saturation inside the central 90 % of its range, so that a long
///    stride pitches the swinging foot instead of leaving the ankle's range.
/// When h is not given it is chosen so that the longest hip–ankle distance of the step is
/// 93 % of the leg length.

#include <Eigen/Core>

#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::gait {

/// Hip height above the ground used for a task (the automatic rule or the option).
double nominalBaseHeight(const model::Model& model, const Task& task,
                         double single_support_ratio, const StartOptions& options);

/// Joint angles (q order) of the nominal step at normalized time s. Throws
/// std::invalid_argument if a foot is out of the leg's reach.
Eigen::Matrix<double, 6, 1> nominalJointAngles(const model::Model& model, const Task& task,
                                               double single_support_ratio,
                                               const StartOptions& options, double s);

/// Least-squares fit of the nominal step in the cyclic subspace: returns z.
Eigen::VectorXd fitNominalStep(const model::Model& model, const spline::SplineTrajectory& traj,
                               const spline::CyclicSubspace& cyclic, const Task& task,
                               double single_support_ratio, const StartOptions& options);

}  // namespace gaitsweep::gait
