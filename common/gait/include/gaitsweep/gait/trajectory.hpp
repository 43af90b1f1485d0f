#pragma once
/// \file
/// Dense sampling of a spline trajectory with inverse dynamics: the rows of the trajectory
/// CSV and the summary figures (peak torque and velocity ratios, contact and ZMP margins,
/// foot placement, cyclicity) that tell whether a step is physically plausible.

#include <functional>
#include <iosfwd>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::gait {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// One instant of a step.
struct TrajectorySample {
  double t = 0.0;                 //!< s
  model::Phase phase = model::Phase::kSingleSupport;
  double load_share = 0.0;        //!< front (swing) foot force share λ in double support
  double moment_share = 0.0;      //!< front (swing) foot moment share ρ in double support
  Vec6 q, qd, qdd, tau;           //!< rad, rad/s, rad/s², N·m (q order)
  model::WrenchT<double> wrench_stance, wrench_swing;  //!< about each sole reference point
  double zmp_stance = 0.0, zmp_swing = 0.0;            //!< m (meaningful where loaded)
  Eigen::Vector3d base;           //!< base (x, z, pitch), m, m, rad
  Eigen::Vector3d base_rate;      //!< its rate (ẋ, ż, pitch rate), m/s, m/s, rad/s
  Eigen::Vector3d swing;          //!< swing sole reference point (x, z) and foot pitch
  Eigen::Vector2d swing_heel, swing_toe;  //!< swing sole corners (x, z), m
};

/// The contact (phase and split) at normalized time s ∈ (r_p, 1] of double support.
using ContactSchedule = std::function<model::ContactT<double>(double s)>;

/// The phases of a step and its double-support split, as the gait problem defines them:
/// single support for s ≤ r_p, double support after. With the load-share split the front
/// foot's share λ = ρ follows a clamped cubic B-spline over u = (s − r_p) / (1 − r_p) that
/// runs from 0 at touchdown to 1 at the end; its interior control points are the gait's
/// distribution parameters w. With least squares there are none.
class StepPhases {
 public:
  /// Throws std::invalid_argument unless 0 < single_support_ratio < 1.
  StepPhases(double single_support_ratio, bool least_squares, int load_share_points);

  double singleSupportRatio() const { return ratio_; }
  bool leastSquares() const { return least_squares_; }
  int numW() const { return least_squares_ ? 0 : share_basis_.size() - 2; }
  const spline::BSpline& shareBasis() const { return share_basis_; }

  /// λ at double-support progress u ∈ [0, 1] for distribution parameters w (numW() entries).
  double loadShare(const Eigen::Ref<const Eigen::VectorXd>& w, double u) const;
  /// The contact at normalized time s of the step.
  model::ContactT<double> contactAt(const Eigen::Ref<const Eigen::VectorXd>& w, double s) const;

 private:
  double ratio_;
  bool least_squares_;
  spline::BSpline share_basis_;
};

/// One sample from the joints' q, q̇, q̈ (q order) at time t of the step with the given
/// contact: the torques, wrenches, centres of pressure, base and swing-foot state by inverse
/// dynamics. `data` is scratch. No allocation.
void sampleAt(const model::Model& model, model::Data& data, double t, const Vec6& q, const Vec6& qd,
              const Vec6& qdd, const model::ContactT<double>& contact, TrajectorySample& out);

/// Samples every dt from 0 to k_t (inclusive). Single support for s ≤ r_p; in double
/// support the schedule's contact, by default the load share λ = ρ = smoothLoadShare(s).
std::vector<TrajectorySample> sampleTrajectory(const model::Model& model,
                                               const spline::SplineTrajectory& traj,
                                               const Eigen::VectorXd& p, const Task& task,
                                               double single_support_ratio, double dt,
                                               const ContactSchedule& schedule = {});

/// Writes the samples as CSV with a header row (columns named with their units).
void writeTrajectoryCsv(std::ostream& out, const model::Model& model,
                        const std::vector<TrajectorySample>& samples);

/// Worst-case figures over the samples. Ratios are |value| / limit (≤ 1 is within limits).
struct TrajectorySummary {
  double max_torque_ratio = 0.0;      //!< max_j |τ_j| / effort_j
  double max_velocity_ratio = 0.0;    //!< max_j |q̇_j| / velocity_j
  double max_position_excess = 0.0;   //!< rad beyond [lower, upper] (0 inside)
  double min_normal_force = 0.0;      //!< N, the loaded feet's F_z
  double min_zmp_margin = 0.0;        //!< m, centre of pressure to the nearer sole edge
  double max_friction_ratio = 0.0;    //!< |F_x| / F_z of the total ground force
  double min_swing_clearance = 0.0;   //!< m, lowest swing sole corner in single support
  double max_placement_error = 0.0;   //!< m, front foot from (k_s/2, 0) in double support
  double max_front_pitch = 0.0;       //!< rad, |front foot pitch| in double support
};

TrajectorySummary summarize(const model::Model& model, const Task& task,
                            const std::vector<TrajectorySample>& samples);

/// Relative cyclicity error over k < orders: max_{k,j} |q_j⁽ᵏ⁾(k_t) − q_{S(j)}⁽ᵏ⁾(0)| divided by
/// the magnitude Σᵢ |N_i⁽ᵏ⁾| |c_i| of the terms that make up that derivative (the scale of its
/// rounding error; the basis derivatives grow like (n − d)ᵏ). 0 for a cyclic p up to
/// rounding (~1e-15); an O(1) value for a trajectory that is not cyclic.
double cyclicError(const model::Model& model, const spline::SplineTrajectory& traj,
                   const Eigen::VectorXd& p, double kt, int orders);

}  // namespace gaitsweep::gait
