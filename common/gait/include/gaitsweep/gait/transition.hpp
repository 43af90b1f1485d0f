#pragma once
/// \file
/// Optimized transition steps (the paper's remedy for blended switches, Sec. VII-E): the step
/// from one gait into another solved as the gait NLP itself, every constraint and the same
/// cost, on the spline subspace whose ends are the two gaits'.
///
/// The step has the new gait's step time k_t and single-support ratio. It starts in the
/// previous gait's start state (a cyclic gait ends, legs swapped, where it starts), its
/// derivatives rescaled to the new step time, and it ends in the new gait's end state; so a
/// walk stays C² through it and the next step continues as after the new gait. Its swing foot
/// leaves from where the previous gait left it and lands where the new gait puts its front
/// foot. The knot at t = 0 carries no rows (its state is given), and there is no lift-off row:
/// the start is the previous step's business. Solve it with gait::solveFrom() from
/// blendStart(), the eq. 10 blend on the control points.

#include <memory>

#include <Eigen/Core>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/task.hpp"

namespace gaitsweep::gait {

class TransitionProblem {
 public:
  /// `from` and `to` are the two gaits' task points and spline parameters. Throws
  /// std::invalid_argument when a parameter vector does not fit the trajectory or a task is out
  /// of range. Keeps references to model and trajectory.
  TransitionProblem(const model::Model& model, const spline::SplineTrajectory& trajectory,
                    const ProblemOptions& options, Cost cost, const Task& from, const Eigen::VectorXd& p_from,
                    const Task& to, const Eigen::VectorXd& p_to);
  ~TransitionProblem();
  TransitionProblem(const TransitionProblem&) = delete;
  TransitionProblem& operator=(const TransitionProblem&) = delete;

  const GaitProblem& problem() const { return *problem_; }
  /// The start x = [z; w]: each interior control point blended from the previous gait's to
  /// the new one's by b_BC at its Greville abscissa over single support (eq. 10 on the control
  /// points), and the load share `w` (the new gait's).
  Eigen::VectorXd blendStart(const Eigen::VectorXd& w) const;

 private:
  spline::CyclicSubspace subspace_;
  Eigen::VectorXd p_from_, p_to_;
  std::unique_ptr<GaitProblem> problem_;
};

}  // namespace gaitsweep::gait
