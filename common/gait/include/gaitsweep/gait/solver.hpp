#pragma once
/// \file
/// Solving the gait NLP with Ipopt: seeded starts (global search), refinement, and the
/// typed result. Also the evaluation of any trajectory with the NLP's own cost and
/// constraints (used later to score predicted trajectories).

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/gait/problem.hpp"

namespace gaitsweep::gait {

/// Every Ipopt ApplicationReturnStatus maps to one of these.
enum class SolveStatus {
  kSuccess,             //!< Solve_Succeeded, and feasible on the dense grid (max_violation_dense ≤ dense_tol)
  kDenseInfeasible,     //!< Ipopt converged, but no refinement of the collocation met dense_tol
  kAcceptable,          //!< Solved_To_Acceptable_Level
  kInfeasible,          //!< Infeasible_Problem_Detected
  kSmallStep,           //!< Search_Direction_Becomes_Too_Small
  kDiverging,           //!< Diverging_Iterates
  kStopped,             //!< User_Requested_Stop
  kFeasiblePoint,       //!< Feasible_Point_Found
  kMaxIterations,       //!< Maximum_Iterations_Exceeded
  kRestorationFailed,   //!< Restoration_Failed
  kStepError,           //!< Error_In_Step_Computation
  kMaxTime,             //!< Maximum_CpuTime_Exceeded
  kTooFewDegrees,       //!< Not_Enough_Degrees_Of_Freedom
  kInvalidProblem,      //!< Invalid_Problem_Definition
  kInvalidOption,       //!< Invalid_Option
  kInvalidNumber,       //!< Invalid_Number_Detected
  kException,           //!< Unrecoverable_Exception, NonIpopt_Exception_Thrown
  kOutOfMemory,         //!< Insufficient_Memory
  kInternalError,       //!< Internal_Error and anything unknown
};

/// "success", "acceptable", "infeasible", ... (stable names for JSON and the database).
const char* statusName(SolveStatus status);
/// Maps an Ipopt ApplicationReturnStatus value (an int, so that this header needs no Ipopt).
SolveStatus statusFromIpopt(int application_return_status);

/// Cost and normalized constraint violation of a trajectory x = [z; w].
struct Score {
  double cost = 0.0;
  double max_violation = 0.0;        //!< at the collocation times
  double max_violation_dense = 0.0;  //!< on the dense grid (options.dense_dt)
  Violation worst;                   //!< where the dense maximum sits
};

/// Scores any x with the problem's cost and constraints (at its knots and on a dense grid).
/// Builds the dense problem each call (about 40 ms); to score many x at one task, use Scorer.
Score score(const GaitProblem& problem, const Eigen::VectorXd& x);
/// score() with the dense-grid problem given (built with options().dense_dt for the same task);
/// `dense_knots` (where given) gets dense.knotViolations(x) from the same pass, what a
/// refinement round reads (refinedProblem()).
Score scoreWith(const GaitProblem& problem, const GaitProblem& dense, const Eigen::VectorXd& x,
                std::vector<double>* dense_knots = nullptr);

/// score() at one task for many x: the collocation problem and the dense-grid problem are
/// built once (building the dense one is 90 % of a one-off score). Scores are identical to
/// score()'s. score() is const and safe to call from several threads at once.
class Scorer {
 public:
  Scorer(const model::Model& model, const spline::SplineTrajectory& trajectory, const spline::CyclicSubspace& cyclic,
         const ProblemOptions& options, const Task& task, Cost cost);
  Score score(const Eigen::VectorXd& x) const;
  const GaitProblem& problem() const { return nlp_; }

 private:
  GaitProblem nlp_, dense_;
};

struct SolveResult {
  SolveStatus status = SolveStatus::kInternalError;
  bool converged() const { return status == SolveStatus::kSuccess; }
  Score score;
  int iterations = 0;        //!< Ipopt iterations, summed over the refinement rounds
  double seconds = 0.0;      //!< wall time of the Ipopt calls
  int refinements = 0;       //!< rounds of adaptive collocation used
  int hessians = 0;          //!< Lagrangian Hessians Ipopt asked for, summed over the rounds
  int hessian_differences = 0;  //!< of them, those that took new differences (the rest reused them)
  std::vector<double> collocation;  //!< the added collocation times (normalized) it was finally solved with
  Eigen::VectorXd x;         //!< [z; w]
  Eigen::VectorXd z;         //!< cyclic-subspace coordinates
  Eigen::VectorXd w;         //!< double-support distribution parameters (may be empty)
  Eigen::VectorXd p;         //!< spline parameters P z + p0
};

/// The seeded start: the nominal step for the task plus a smooth perturbation drawn from
/// std::mt19937_64(seed): for each joint, Σ_k a_k sin(π k ξ) over the control points'
/// Greville abscissae ξ with a_k ~ N(0, (noise / k)²), k = 1..noise_modes (zero at both
/// ends, so the cyclic end conditions stay consistent). Same seed, same start.
Eigen::VectorXd drawStart(const GaitProblem& problem, const StartOptions& start,
                          std::uint64_t seed);

/// Ipopt from x0 with tolerance `tol` (options().tol for a solve, refine_tol to refine), then
/// adaptive collocation: while the converged solution violates the dense grid by more than
/// options().dense_tol, knots carrying the inequality rows are added where the dense grid
/// violates it (each violating run's ends and local maxima) and the problem is solved again
/// from the last primal-dual point, at most options().max_refinements times. `success` needs
/// the dense bound; a converged solve that cannot meet it (or whose next round does not
/// converge: the last converged round is kept) ends `dense_infeasible`.
SolveResult solveFrom(const GaitProblem& problem, const Eigen::VectorXd& x0, double tol);

/// How the first Ipopt run of solveFrom() treats x0. The defaults are the solver's, right for a
/// seeded start far from the optimum. From a near-optimal guess (a learned prediction), the
/// monotone barrier strategy from a small barrier keeps Ipopt near x0 (the adaptive strategy
/// ignores mu_init), and an iteration budget bounds the time.
struct FirstRun {
  bool monotone = false;     //!< Ipopt mu_strategy monotone from mu_init (else adaptive) [false]
  double mu_init = 0.1;      //!< Ipopt mu_init, with monotone [0.1]
  double bound_push = 1e-2;  //!< Ipopt bound_push and bound_frac (and their slack twins) [1e-2]
  int max_iter = 0;          //!< iteration budget of each run; 0 = options().max_iter
};
SolveResult solveFrom(const GaitProblem& problem, const Eigen::VectorXd& x0, double tol, const FirstRun& first);

/// The normalized times of the local maxima of the dense violation of x that exceed `tol`,
/// except where `problem` already has a knot (what one refinement round adds).
std::vector<double> violationPeaks(const GaitProblem& problem, const GaitProblem& dense, const Eigen::VectorXd& x,
                                   double tol);
/// The same from dense.knotViolations(x) already evaluated.
std::vector<double> violationPeaks(const GaitProblem& problem, const GaitProblem& dense,
                                   const std::vector<double>& dense_knots, double tol);

/// The next refinement round's problem: `last`'s collocation and the times violationPeaks()
/// adds for x (`dense`: the dense-grid problem of the same task); nullptr when it adds none.
std::unique_ptr<GaitProblem> refinedProblem(const GaitProblem& last, const GaitProblem& dense,
                                            const Eigen::VectorXd& x, double tol);
/// The same from dense.knotViolations(x) already evaluated (scoreWith()'s `dense_knots`).
std::unique_ptr<GaitProblem> refinedProblem(const GaitProblem& last, const GaitProblem& dense,
                                            const std::vector<double>& dense_knots, double tol);

/// The inequality constraints that x holds at a bound, in the scaled units the solver sees:
/// rows, then the variables' bounds (as numConstraints() + i), each within `tol` · (1 + |bound|)
/// of it; encoded +(c + 1) at its upper bound and −(c + 1) at its lower one. Equality rows are
/// left out (they are always held). At a solution: the working set a QP of its neighbourhood
/// starts from.
std::vector<int> activeConstraints(const GaitProblem& problem, const Eigen::VectorXd& x, double tol = 1e-6);
/// activeConstraints' codes as (constraint, side +1 upper / −1 lower), those beyond `problem`'s
/// rows and bounds left out: the working set a QP of that problem starts from.
std::vector<std::pair<int, int>> workingSetOf(const std::vector<int>& active, const GaitProblem& problem);

/// Per-row values of `from` (multipliers) carried to the same rows of `to` (GaitProblem::rowsIn);
/// the rows `to` adds get 0.
Eigen::VectorXd carryRows(const GaitProblem& from, const GaitProblem& to, const Eigen::VectorXd& values);

/// solveFrom(drawStart(seed), options().tol).
SolveResult solve(const GaitProblem& problem, const StartOptions& start, std::uint64_t seed);

/// Re-solves from a solution with options().refine_tol (paper Sec. V), on the collocation
/// the solution was found with (`collocation`: its added times; empty: problem's own).
SolveResult refine(const GaitProblem& problem, const Eigen::VectorXd& x, const std::vector<double>& collocation = {});

/// Runs Ipopt's own derivative checker (derivative_test, forward differences of relative
/// step `perturbation`, tolerance `tol`) at x without iterating; `second_order` also checks
/// the Hessian. Returns the number of entries Ipopt flags; its report goes to `report`.
int ipoptDerivativeCheck(const GaitProblem& problem, const Eigen::VectorXd& x, bool second_order,
                         double perturbation, double tol, std::string* report = nullptr);

}  // namespace gaitsweep::gait
