#pragma once
/// \file
/// A dense SQP for the gait NLP near a solution (the polish's first method).
///
/// From a near-optimal guess (a learned prediction) Newton's method on the KKT conditions
/// converges in a few steps once it knows which rows are active. Each iteration linearizes the
/// rows at x, weights one set of Hessian differences (taken at the start) with the current
/// multipliers, makes that Hessian positive definite (curvature along the working set's
/// gradients, which leaves its step unchanged, then a shift) and solves the QP of the step
/// (dual_qp.hpp) from the last working set. An iterate that only lacks feasibility keeps the
/// last Hessian, and its full step is taken with its second-order correction where that holds
/// the rows better. A step is taken in full when it adds no violation, else on the ℓ1 merit
/// function, with a second-order correction before it is shortened. The unknowns are few (178),
/// so everything is dense: an iteration whose working set holds costs an evaluation with
/// derivatives, a Hessian weighting, a Cholesky factor and one Schur-complement solve, about a
/// fifth of an Ipopt iteration on the same problem.
///
/// There is no globalization beyond the line search: where the guess is far from a minimum it
/// stops (the reasons below) and the polish hands the guess to Ipopt.

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/gait/problem.hpp"

namespace gaitsweep::polish {

struct SqpOptions {
  int max_iterations = 12;        //!< linearizations
  int max_qp_steps = 2000;        //!< constraints added and dropped per QP
  /// A stop before an iteration once the QPs have taken this many steps in all
  int max_total_qp_steps = 1500;
  double feasibility_tol = 1e-6;  //!< max violation of the scaled rows and bounds
  double stationarity_tol = 1e-6; //!< ∞-norm of the Lagrangian gradient, scaled as Ipopt's dual residual
  /// A looser test that an iterate may meet on the way (with the others): where the SQP then
  /// stops before stationarity_tol, it ends converged at the last iterate that met this one
  /// (SqpResult::loose) instead of stopping short; 0: none
  double accept_stationarity = 0.0;
  /// Converged also asks that the last step changed the cost by at most this fraction of it
  /// (off by default). Where a convexified Hessian makes the steps crawl along a flat valley
  /// (the torque cost's double-support load share, whose curvature lies orders of magnitude
  /// below the shift that makes the whole Hessian positive definite), the multipliers can meet
  /// a loose stationarity long before the cost stops falling.
  double converged_change = std::numeric_limits<double>::infinity();
  /// A stop once `nonconvex_stops` iterations in a row needed a shift of the Hessian beyond
  /// this fraction of its scale
  double max_relative_shift = 1e-2;
  int nonconvex_stops = 3;
  /// Times a step is solved again when its working set differs from the one the Hessian was
  /// made convex along
  int realign = 2;
  /// A stop once two feasible iterations in a row changed the cost by more than this fraction
  double far_change = 1e-3;
  /// An iteration that starts stationary (within stationarity_tol: only feasibility is
  /// missing) keeps the last Hessian (a warm start's: the last round's) instead of weighting
  /// the differences with its multipliers anew
  bool reuse_stationary_hessian = true;
  /// A full step from such an iterate that leaves the rows infeasible (by their curvature) is
  /// taken with its second-order correction where that holds them better at no higher merit
  bool correct_feasibility = true;
};

/// Multipliers: ∇f + Jᵀ λ + ν = 0 with λ ≥ 0 at upper bounds, ≤ 0 at lower ones (ν alike).
struct SqpPoint {
  Eigen::VectorXd x, lambda, nu;
};

/// Where a refinement round starts: the last round's point with its multipliers mapped to
/// this problem's rows, and its problem and Hessian differences (reused at the shared knots).
struct SqpWarm {
  SqpPoint point;
  const gait::GaitProblem* problem = nullptr;
  const gait::HessianParts* parts = nullptr;
  /// The last round's curvature along its working set (SqpResult::augment): where the search
  /// for this round's starts
  double augment = 0.0;
  /// The last round's Hessian (SqpResult::hessian; same unknowns), for a first iteration that
  /// starts stationary (SqpOptions::reuse_stationary_hessian); nullptr: none
  const Eigen::MatrixXd* hessian = nullptr;
};

/// One iteration: the state at its start and the step it took.
struct SqpIterate {
  double cost = 0.0;          //!< scaled, as Ipopt's objective
  double violation = 0.0;
  double stationarity = 0.0;
  int qp_steps = 0;
  double alpha = 0.0;         //!< step length taken (0: none)
  double shift = 0.0;         //!< the Hessian's shift δ for its first factorization, relative to its scale
  /// The curvature c that factorization added along the working set, relative to the
  /// Hessian's scale (0: none)
  double augment = 0.0;
  double step = 0.0;          //!< ∞-norm of the step taken (before its length)
  /// The cost's decrease that the QP's model (the unshifted Hessian) predicts for the full step
  double predicted = 0.0;
  double slope = 0.0;  //!< −∇fᵀd of the step: the decrease along it to first order
  /// The step kept the last Hessian (SqpOptions::reuse_stationary_hessian)
  bool kept_hessian = false;
  /// The step's working set: (constraint, side) counted as in DualQpResult::active
  std::vector<std::pair<int, int>> active;
};

struct SqpResult {
  SqpPoint point;
  gait::HessianParts parts;  //!< the Hessian differences it used
  Eigen::MatrixXd hessian;   //!< the last Hessian it weighted (empty: none)
  /// The curvature the last factorization added along its working set, relative to the
  /// Hessian's scale (0: none)
  double augment = 0.0;
  bool converged = false;
  /// Converged by SqpOptions::accept_stationarity: at the last iterate that met it, the SQP
  /// having stopped (reason) before the tighter test
  bool loose = false;
  int iterations = 0;
  int qp_steps = 0;          //!< QP steps (working-set solves, constraints added or dropped)
  int corrections = 0;       //!< steps taken with their second-order correction
  int hessians = 0;          //!< Hessians weighted (the other steps kept the last one)
  double violation = 0.0;    //!< of the scaled rows and bounds at point.x
  double stationarity = 0.0;
  /// "converged", or why it stopped: max_iterations, qp_budget, far_from_minimum, nonconvex,
  /// hessian, qp_infeasible, qp_steps, line_search, short_steps
  std::string reason;
  std::vector<SqpIterate> history;
};

/// The polish's SQP settings for `problem`: its feasibility test the problem's constr_viol_tol,
/// at most `max_iterations` (and the default's), no second solve of a step along its own
/// working set; `stationarity` and `cost_change` (SqpOptions::converged_change) where
/// positive, else the problem's cost's own (PolishOptions::sqp_stationarity, sqp_cost_change).
SqpOptions polishSqpOptions(const gait::GaitProblem& problem, double stationarity, double cost_change,
                            int max_iterations);

/// SQP from x0, or from `warm` (x0 is then ignored). `hint`: the first QP's working set when
/// not warm, as (constraint, side) with constraints counted as in DualQpResult::active (a
/// nearby solution's active set); empty: the constraints x0 violates or nearly holds.
SqpResult sqp(const gait::GaitProblem& problem, const Eigen::VectorXd& x0, const SqpOptions& options,
              const SqpWarm* warm = nullptr, const std::vector<std::pair<int, int>>& hint = {});

}  // namespace gaitsweep::polish
