#pragma once
/// \file
/// Walking anywhere: the reference trajectory of a sequence of steps, each step its own gait
/// (k_s, k_t), with the switches between gaits blended per the paper's eq. 10 and the torques
/// and contact wrenches recomputed by inverse dynamics on the blended motion.
///
/// ## The blend
/// Step 0 walks its own gait. Step n ≥ 1 whose gait G_n differs from the previous step's
/// G_{n−1} is a transition step over the phase α ∈ [0, 1]. Both gaits are evaluated at the
/// same phase, each in its own time,
///
///     y(α) = b(α) f(p_n, α k_t,n) + (1 − b(α)) f(p_{n−1}, α k_t,n−1),
///     b(α) = b_BC(α / r_p) for α < r_p, 1 after;   b_BC(u) = 10u³ − 15u⁴ + 6u⁵,
///
/// so the blend runs over the single support [0, r_p] of the transition step, and its double
/// support is G_n alone: the front foot lands where G_n puts it (k_s,n / 2), and the
/// double-support load share is G_n's. b_BC is the quintic with b(0) = 0, b(1) = 1 and zero
/// first and second derivatives at both ends (class C²).
///
/// Time alignment: the phase advances at the rate dα/dt = 1 / T(α), with the step time
/// T(α) = b(α) k_t,n + (1 − b(α)) k_t,n−1 blended by the same weight. At α = 0 each gait
/// therefore runs at its own speed with no acceleration of the phase (T′(0) = 0), so q, q̇, q̈
/// continue those of the previous step's end, which by cyclicity are G_{n−1}'s start with the
/// legs swapped; at α = r_p the phase runs at G_n's own rate (T = k_t,n, T′ = 0), so q, q̇, q̈
/// are G_n's. The transition step lasts D_n = ∫₀¹ T dα = k_t,n − r_p (k_t,n − k_t,n−1) / 2 and
/// lands at t = r_p (k_t,n−1 + k_t,n) / 2. Without blending (PlanOptions::blend false) step n
/// simply starts G_n: q jumps at the switch. A transition step whose StepGait carries an
/// optimized transition (transition_p) walks that instead, for k_t,n, landing at r_p k_t,n.
///
/// ## Frames
/// Every sample is in its step's frame, as gait::TrajectorySample has it: the stance sole
/// reference point at the origin, the joints in the step's plan order (q 0–2 the stance leg,
/// 3–5 the swing leg), t the time since the step's start. In step n the stance leg is the
/// model's leg (n mod 2) (0: the legs as the URDF orders them, 1: swapped by leg_swap) and the
/// stance foot stands at world x = x0_m, the sum of the previous steps' k_s / 2 (the footholds
/// the task asks for). Joint motion is continuous across a switch; the base pose in the world is
/// continuous up to the gait's own placement error (where its front foot ends the step, against
/// (k_s / 2, 0): ~1e-6 m for an optimum, a prediction's error otherwise), since each step's base
/// follows from its own stance foot.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::plan {

/// b_BC(u) and its first two derivatives; 0 for u ≤ 0, 1 for u ≥ 1.
struct BlendWeight {
  double b = 0.0, db = 0.0, ddb = 0.0;
};
BlendWeight blendBC(double u);

/// One step's gait: its task point, its spline parameters p and its distribution parameters w.
struct StepGait {
  gait::Task task;
  Eigen::VectorXd p, w;
  /// An optimized transition into this gait from the previous step's (gait::TransitionProblem,
  /// polish::Polisher::transition): when set, the step walks this trajectory as it is, in its
  /// own k_t, instead of the blend. It ends in this gait's end state, so the next step continues
  /// from p as after any step of this gait. Empty: none.
  Eigen::VectorXd transition_p{}, transition_w{};
};

/// The same task point and the same parameters: no switch between the two steps (the walk
/// neither blends nor optimizes it).
bool sameGait(const StepGait& a, const StepGait& b);

/// A step of the planned walk: where its samples are and where it stands.
struct WalkStep {
  gait::Task task;         //!< the step's gait (the one its double support walks)
  double start_s = 0.0;    //!< walk time of the step's start
  double duration_s = 0.0; //!< D_n (k_t for a step that is not a transition)
  double touchdown_s = 0.0;  //!< time since the step's start when the front foot lands
  double x0_m = 0.0;       //!< world x of the stance sole reference point
  int stance_leg = 0;      //!< n mod 2
  bool blended = false;    //!< a transition from the previous step's gait, blended (eq. 10)
  bool optimized = false;  //!< a transition from the previous step's gait, optimized (StepGait::transition_p)
  int first = 0;           //!< its first sample in WalkPlan::samples
  int count = 0;           //!< its number of samples (both ends included)
  /// The planned ZMP against the support (the stance sole in single support; from the rear
  /// heel to the front toe in double support): the largest distance beyond it, m, and the share
  /// of the step's samples where it is beyond. A blend of two balanced gaits need not be
  /// balanced; these say where a plan asks for what the feet cannot give.
  double zmp_excess_m = 0.0;
  double zmp_outside = 0.0;
};

/// The reference trajectory of a walk.
struct WalkPlan {
  double dt = 0.001;
  std::vector<WalkStep> steps;
  std::vector<gait::TrajectorySample> samples;  //!< per step, every dt from 0 to D_n (the end included)

  double duration() const { return steps.empty() ? 0.0 : steps.back().start_s + steps.back().duration_s; }
};

/// x of the total centre of pressure of a sample in its step's frame (each loaded foot's, weighted
/// by its normal force; 0 when no foot is loaded): the planned ZMP.
double plannedZmp(const gait::TrajectorySample& sample);

/// How far the planned ZMP of a sample lies beyond its support (0 inside), m: the stance sole
/// in single support, from the rear heel to the front toe in double support.
double zmpExcess(const model::Model& model, const gait::TrajectorySample& sample);

/// A sample of a walk in the world and in the model's joint order (the URDF's legs, not the
/// step's stance/swing order): what a robot's joint controllers track.
struct WorldSample {
  double t = 0.0;                   //!< walk time, s
  int step = 0;
  bool double_support = false;
  gait::Vec6 q, qd, qdd, tau;       //!< model order
  Eigen::Vector3d base;             //!< world (x, z, pitch)
  Eigen::Vector3d base_rate;
  double zmp = 0.0;                 //!< world x of the planned ZMP
};
/// Sample `index` of walk.samples (which belongs to step `step`) in the world.
WorldSample worldSample(const model::Model& model, const WalkPlan& walk, int step, int index);

struct PlanOptions {
  double dt = 0.001;   //!< sample period, s [0.001]
  bool blend = true;   //!< blend the switches (eq. 10) [true]
};

/// Blends a sequence of gaits into a walk. Build it once; after reserve() (or the first plan()
/// of the largest walk) plan() allocates nothing. One planner per thread (it keeps scratch).
class WalkPlanner {
 public:
  /// Throws std::invalid_argument unless dt > 0. Keeps references to all three.
  WalkPlanner(const model::Model& model, const spline::SplineTrajectory& trajectory, const gait::StepPhases& phases,
              PlanOptions options = {});

  const PlanOptions& options() const { return options_; }
  const gait::StepPhases& phases() const { return phases_; }

  /// Sizes `out` for up to `steps` steps of step time at most `max_kt_s`.
  void reserve(WalkPlan& out, int steps, double max_kt_s) const;

  /// Plans the walk of `gaits` into `out`. Throws std::invalid_argument naming the step when a
  /// gait's parameters do not fit the trajectory or the phases, or its task is not a positive,
  /// finite step time with a finite, non-negative stride.
  void plan(const StepGait* gaits, int count, WalkPlan& out);
  void plan(const std::vector<StepGait>& gaits, WalkPlan& out) {
    plan(gaits.data(), static_cast<int>(gaits.size()), out);
  }

 private:
  int samplesOf(double duration) const;
  void pureStep(const gait::Task& task, const Eigen::VectorXd& p, const Eigen::VectorXd& w, gait::TrajectorySample* out,
                int count);
  void transitionStep(const StepGait& from, const StepGait& to, gait::TrajectorySample* out, int count);

  const model::Model& model_;
  const spline::SplineTrajectory& trajectory_;
  const gait::StepPhases& phases_;
  PlanOptions options_;
  model::Data data_;
};

/// The phase α ∈ [0, 1] of a transition step from step time kt_from to kt_to at time t since
/// its start (clamped to the step), with the single-support ratio r_p.
double transitionPhase(double t, double kt_from, double kt_to, double single_support_ratio);
/// The duration D of that transition step.
double transitionDuration(double kt_from, double kt_to, double single_support_ratio);

}  // namespace gaitsweep::plan
