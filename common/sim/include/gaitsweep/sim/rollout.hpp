#pragma once
/// \file
/// Rollouts: N consecutive steps of one cyclic gait, or a planned walk whose steps each have
/// their own gait (plan::WalkPlan), walked by Simbody under the paper's controller
/// (feed-forward + PD + balance, eqs. 8–9), with a verdict, per step and overall, and the
/// metrics that tell how well the simulated robot followed the plan.
///
/// One step's plan is sampled once (gait::sampleTrajectory, the problem's own contact split)
/// and reused for every step with the legs swapped: in step n the stance leg is leg n mod 2
/// and the stance foot stands at x = n k_s / 2 (the swing foot moves from −k_s/2 to +k_s/2
/// relative to it). The library knows no database and no service.

#include <array>
#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/plan/walk.hpp"
#include "gaitsweep/sim/options.hpp"

namespace gaitsweep::gait {
class GaitProblem;
}

namespace gaitsweep::sim {

/// One step's plan, sampled every `dt` over [0, k_t].
struct PlannedGait {
  gait::Task task;
  double single_support_ratio = 0.8;
  double dt = 0.001;
  std::vector<gait::TrajectorySample> samples;
};

/// Samples the gait x = [z; w] of `problem` (its task, phases and contact split) every dt.
PlannedGait planGait(const gait::GaitProblem& problem, const Eigen::VectorXd& x, double dt = 0.001);
/// The same from the spline parameters p and the distribution parameters w (as the database
/// stores a result). Throws std::invalid_argument when their sizes do not fit the problem.
PlannedGait planGait(const gait::GaitProblem& problem, const Eigen::VectorXd& p, const Eigen::VectorXd& w,
                     double dt = 0.001);

/// Why a rollout failed ("" when it walked).
enum class Cause { kNone, kPitch, kHeight, kContact, kSlip, kTouchdown };
const char* causeName(Cause cause);  //!< "pitch", "height", "contact", "slip", "touchdown", ""

struct RolloutMetrics {
  double max_base_x_error = 0.0;      //!< m, |x − x*| of the base
  double max_base_height_error = 0.0; //!< m, |z − z*| of the base
  double max_pitch_error = 0.0;       //!< rad
  double max_slip = 0.0;              //!< m, stance foot's horizontal travel within a step
  double max_touchdown_error = 0.0;   //!< m, front foot from its planned foothold, touchdown to step end
  double cop_rms = 0.0;               //!< m, centre of pressure vs planned ZMP (loaded ticks)
  double cop_max = 0.0;               //!< m
  double max_torque_ratio = 0.0;      //!< max |τ commanded| / effort (before the clamp)
  double saturated_fraction = 0.0;    //!< share of joint·ticks clamped at the effort
  double realtime_factor = 0.0;       //!< simulated / wall-clock seconds
};

/// One control tick of the per-millisecond log. Joint arrays are in the model's q order of
/// the first step (URDF joint names, model::Model::joint_names), planned vs simulated.
struct LogRow {
  double t = 0.0;
  int step = 0;
  double x0 = 0.0;  //!< m, world x of the step's stance foot
  std::array<double, 6> q_plan{}, q_sim{}, tau_plan{}, tau_sim{};
  Eigen::Vector3d base_plan = Eigen::Vector3d::Zero(), base_sim = Eigen::Vector3d::Zero();
  double zmp_plan = 0.0, cop_sim = 0.0;  //!< m, world x (NaN where unloaded)
  std::array<double, 2> fx{}, fz{};      //!< N, ground force on each foot (model leg order)
};

/// One step of a rollout: how it went, with the same thresholds as the whole rollout's verdict.
struct StepReport {
  gait::Task task;                 //!< the step's gait
  bool blended = false;            //!< a transition from the previous step's gait
  bool reached = false;            //!< the rollout got to this step
  bool walked = false;             //!< reached, did not fall, within every threshold, landed
  bool fell = false;               //!< the fall happened in this step
  Cause cause = Cause::kNone;      //!< the fall's cause, or the threshold this step broke
  double max_pitch_error = 0.0;    //!< rad
  double max_base_height_error = 0.0;  //!< m
  double max_slip = 0.0;           //!< m
  bool touchdown_seen = false;     //!< the planned touchdown was reached
  double touchdown_error = 0.0;    //!< m, max over the step's double support (when seen)
  double cop_rms = 0.0;            //!< m
  double max_torque_ratio = 0.0;
};

struct RolloutResult {
  bool walked = false;
  bool fell = false;
  double fell_at_s = 0.0;  //!< time of the fall (0 when it did not fall)
  int fell_at_step = -1;   //!< the step of the fall (−1 when it did not fall)
  Cause cause = Cause::kNone;
  int steps = 0;
  double simulated_s = 0.0;
  double seconds = 0.0;    //!< wall clock
  RolloutMetrics metrics;
  std::vector<StepReport> step_reports;  //!< one per step
  std::vector<LogRow> log; //!< with RolloutRequest::log
  /// The integrator's work, what the real-time factor is made of: accepted steps, attempted
  /// steps (the rest were rejected by the error control) and evaluations of the dynamics.
  long integrator_steps = 0, integrator_attempts = 0, dynamics_evaluations = 0;
};

struct RolloutRequest {
  bool log = false;  //!< keep the per-tick log
};

/// Walks `options.steps` steps of the gait. Throws std::invalid_argument for a plan that
/// does not fit the model (no samples, a time step that is not positive).
RolloutResult rollout(const model::Model& model, const PlannedGait& gait, const RolloutOptions& options,
                      const RolloutRequest& request = {});

/// Walks a planned walk (plan::WalkPlan: every step its own gait, the switches blended or not);
/// options.steps is not used. Throws std::invalid_argument for a walk with no step or a step
/// without samples.
RolloutResult rollout(const model::Model& model, const plan::WalkPlan& walk, const RolloutOptions& options,
                      const RolloutRequest& request = {});

/// The log as CSV with a header row (columns named with their units).
void writeRolloutLog(std::ostream& out, const model::Model& model, const std::vector<LogRow>& log);

}  // namespace gaitsweep::sim
