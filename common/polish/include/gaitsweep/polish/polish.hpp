#pragma once
/// \file
/// Predict and polish: from a model's prediction at a task point, a nearby gait that is
/// feasible on the dense grid and (locally) optimal, in a fraction of a full solve.
///
/// The polish is Ipopt started at the prediction with a small barrier (monotone strategy), so
/// that it stays near it, on the collocation of the nearest training sample (recorded in the
/// model file), followed by the adaptive collocation rounds of every solve (the dense bound
/// `[problem] dense_tol` of the model's own config). Where that first try fails (the small
/// barrier can stall at a prediction far from feasible), a second try starts Ipopt from the
/// prediction with its own defaults. On request a polish that still fails falls back to the
/// full multi-start solve of a sweep point (`[sweep] starts_per_point` seeded
/// starts, the best refined).
///
/// The header needs only Eigen and the predictor; Ipopt stays inside the library.

#include <memory>
#include <string>

#include <Eigen/Core>

#include "gaitsweep/learn/model_file.hpp"

namespace gaitsweep::polish {

/// How a prediction is polished. sqp: a dense SQP from the prediction (a few iterations that
/// each cost a fraction of an Ipopt iteration), and Ipopt as below where it stops short;
/// ipopt: Ipopt alone; auto: the method measured best for the model's cost, today sqp for both
/// (README, "The polish").
enum class PolishMethod { kAuto, kSqp, kIpopt };
const char* methodName(PolishMethod method);  //!< "auto", "sqp", "ipopt"
/// Throws std::invalid_argument naming the value and the choices.
PolishMethod parseMethod(const std::string& name);

struct PolishOptions {
  PolishMethod method = PolishMethod::kAuto;  //!< [auto]
  double mu_init = 1e-6;     //!< Ipopt barrier at the prediction (monotone strategy) [1e-6]
  double bound_push = 1e-2;  //!< how far Ipopt first moves the prediction off its bounds [1e-2]
  /// Iteration budget of each round of the first try [60] (the SQP's own is at most 12)
  int max_iterations = 60;
  /// Ipopt's optimality tolerance of the polish; 0: the model's [problem] tol [0]
  double tol = 0.0;
  /// The SQP's optimality test: its Lagrangian gradient, scaled as Ipopt's dual residual, at
  /// most this (its feasibility test is the model's [problem] constr_viol_tol); 0: the cost's
  /// own, 1e-2 for the velocity cost and 3e-3 for the torque cost [0]. Measured on 40 velocity
  /// points: 30 SQP polishes finish at 1e-2, 28 at 1e-4, and their costs are the same (within
  /// 3e-4 of Ipopt's polish at p90 either way). A test tighter than the cost's own is aimed
  /// at: where the SQP stops short of it, it ends at the last iterate that met the cost's own.
  double sqp_stationarity = 0.0;
  /// And the SQP's last step changed the cost by at most this fraction of it; 0: the cost's
  /// own, no such test for the velocity cost and 1e-4 for the torque cost [0]. Measured on 200
  /// torque points: without it, 33 SQP polishes end more than 0.5 % above the full solve where
  /// Ipopt's polish does not (their steps still crawling along the double-support load share);
  /// with it (and 3e-3), 15.
  double sqp_cost_change = 0.0;
  /// An SQP polish whose cost ended more than this fraction above the cost at the prediction
  /// (on the same collocation) is also polished by Ipopt from the prediction, and the cheaper
  /// of the two kept (PolishResult::sqp_stop "cost_rise"); ∞: never [0.1]. Measured on 200
  /// torque points: the median polish ends 0.1 % above the prediction's cost, and the three
  /// that ended more than 10 % above it were 47–68 % above the full solve.
  double sqp_cost_rise = 0.1;
  /// The SQP's first QP starts from the constraints the nearest training sample's solution
  /// holds at a bound (recorded in the model file; files without them start from the rows the
  /// prediction nearly holds) [true]
  bool sample_active_set = true;
  bool second_try = true;    //!< a failed first try is followed by Ipopt's own start from the prediction
  bool fallback = false;     //!< a polish that still fails falls back to the full multi-start solve
  /// Ipopt iteration budget of each round of a transition (transition()) [200]: a round that
  /// needs more ends it, keeping the last round that converged (measured on predicted gaits:
  /// rounds take about 20, but 169 of 1,535 transitions had one that ran 500–1,000 iterations,
  /// and some of those ended at a dearer, more violating point).
  int transition_iterations = 200;
};

struct PolishResult {
  Eigen::VectorXd x;  //!< [z; w] polished (Ipopt's last iterate when nothing converged)
  Eigen::VectorXd p;  //!< spline parameters of x
  bool success = false;                 //!< converged and within the dense bound
  std::string status;                   //!< solver status name ("success", "dense_infeasible", ...)
  int polish_iterations = 0;            //!< iterations over all rounds: the SQP's, Ipopt's (and the fallback's)
  double polish_seconds = 0.0;          //!< wall time of the whole polish (and the fallback)
  int refinements = 0;                  //!< adaptive collocation rounds used
  double cost = 0.0;                    //!< the NLP's cost of x
  double max_violation = 0.0;           //!< at its collocation times
  double max_violation_dense = 0.0;     //!< on the dense grid
  std::string worst_constraint;         //!< where the dense maximum sits
  double worst_constraint_t = 0.0;      //!< and when, s into the step (−1: not tied to a time)
  int tries = 1;                        //!< 1, or 2 when the second try ran
  bool fell_back = false;               //!< the result is the fallback's full solve
  std::string method = "ipopt";         //!< what produced x: "sqp" or "ipopt" (with fell_back: the full solve)
  /// Where the SQP ran and Ipopt took over, why it stopped; "cost_rise": it finished, but far
  /// above the prediction's cost (PolishOptions::sqp_cost_rise), so Ipopt ran too
  std::string sqp_stop;
};

/// Polishes a model's predictions with the model's own problem (robot, config, cost), which it
/// builds once. It keeps a reference to the predictor, which must outlive it. Thread-safe:
/// polish() and solve() are const and may run on several threads at once.
class Polisher {
 public:
  /// Throws std::invalid_argument when the model's config or URDF text does not parse.
  explicit Polisher(const learn::Predictor& predictor, PolishOptions options = {});
  ~Polisher();
  Polisher(Polisher&&) noexcept;
  Polisher& operator=(Polisher&&) noexcept;

  /// Predicts at k = (k_s, k_t) and polishes the prediction.
  PolishResult polish(const Eigen::Vector2d& k) const;
  /// Polishes a given x = [z; w] (outputs() entries) at k.
  PolishResult polish(const Eigen::Vector2d& k, const Eigen::VectorXd& x) const;

  /// The full solve of a sweep point at k, for comparison and as the fallback:
  /// `starts` seeded starts (0: the config's [sweep] starts_per_point), the cheapest converged
  /// one refined. Status "no_converged_start" when none converges.
  PolishResult solve(const Eigen::Vector2d& k, int starts = 0) const;

  /// The optimized transition step from the gait (k_from, p_from) into (k_to, p_to, w_to)
  /// (gait::TransitionProblem): solved from the eq. 10 blend on the control points, with the
  /// dense refinement rounds of every solve. `x` is [z; w] of the transition's own subspace
  /// (its interior control points); `p` is what a walk plays. A step that converged at its
  /// collocation but not within the dense bound ("dense_infeasible") is still returned: its
  /// ends are the two gaits', and their own violations there cannot be optimized away.
  PolishResult transition(const Eigen::Vector2d& k_from, const Eigen::VectorXd& p_from, const Eigen::Vector2d& k_to,
                          const Eigen::VectorXd& p_to, const Eigen::VectorXd& w_to) const;

  const PolishOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<const Impl> impl_;
};

}  // namespace gaitsweep::polish
