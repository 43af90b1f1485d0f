#include "gaitsweep/gait/transition.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "gaitsweep/gait/trajectory.hpp"

namespace gaitsweep::gait {
namespace {

constexpr int kEndOrders = 3;  // q, q̇, q̈ given at both ends

/// The first `r` control points of every joint of a step of time `kt_to` that starts in the
/// state in which `p` (a step of time `kt_from`) starts: with a clamped basis the s-derivatives
/// at 0 are A c (A lower triangular), and d^k/ds^k scales with k_t^k.
Eigen::VectorXd rescaledStart(const spline::SplineTrajectory& traj, const Eigen::VectorXd& p, double kt_from,
                              double kt_to, int r) {
  if (p.size() != traj.numParams())
    throw std::invalid_argument("transition: the previous gait has " + std::to_string(p.size()) +
                                " spline parameters; the trajectory " + std::to_string(traj.numParams()));
  if (!(kt_from > 0.0) || !(kt_to > 0.0)) throw std::invalid_argument("transition: step times must be positive");
  spline::BasisRow row;
  traj.spline().basis(0.0, r - 1, row);
  Eigen::MatrixXd A(r, r);
  for (int k = 0; k < r; ++k)
    for (int i = 0; i < r; ++i) A(k, i) = row.value[k][i];
  Eigen::VectorXd scale(r);
  for (int k = 0; k < r; ++k) scale[k] = std::pow(kt_to / kt_from, k);
  const Eigen::MatrixXd map = A.partialPivLu().solve(scale.asDiagonal() * A);
  const int n = traj.spline().size();
  Eigen::VectorXd out = p;
  for (int j = 0; j < traj.numJoints(); ++j) out.segment(j * n, r) = map * p.segment(j * n, r);
  return out;
}

}  // namespace

TransitionProblem::TransitionProblem(const model::Model& model, const spline::SplineTrajectory& trajectory,
                                     const ProblemOptions& options, Cost cost, const Task& from,
                                     const Eigen::VectorXd& p_from, const Task& to, const Eigen::VectorXd& p_to)
    : subspace_(spline::CyclicSubspace::withFixedEnds(
          trajectory, rescaledStart(trajectory, p_from, from.kt_s, to.kt_s, kEndOrders), p_to, kEndOrders)),
      p_from_(p_from),
      p_to_(p_to) {
  // The front foot is planted where the new gait's end state puts it.
  Eigen::Matrix<double, 4, 6> d;
  trajectory.evaluate(p_to, to.kt_s, to.kt_s, 2, d);
  model::Data data(model);
  TrajectorySample end;
  sampleAt(model, data, to.kt_s, d.row(0).transpose(), d.row(1).transpose(), d.row(2).transpose(),
           model::ContactT<double>::single(), end);
  Task task = to;
  task.front_x_m = end.swing[0];
  problem_ = std::make_unique<GaitProblem>(model, trajectory, subspace_, options, task, cost);
}

TransitionProblem::~TransitionProblem() = default;

Eigen::VectorXd TransitionProblem::blendStart(const Eigen::VectorXd& w) const {
  const spline::BSpline& spline = problem_->trajectory().spline();
  const int n = spline.size(), d = spline.degree();
  const std::vector<double>& knots = spline.knots();
  const double rp = problem_->options().single_support_ratio;
  Eigen::VectorXd p = p_to_;
  for (int i = 0; i < n; ++i) {
    double xi = 0.0;  // Greville abscissa of control point i
    for (int m = 1; m <= d; ++m) xi += knots[i + m];
    const double b = blendWeight(xi / d / rp);
    for (int j = 0; j < problem_->trajectory().numJoints(); ++j)
      p[j * n + i] = b * p_to_[j * n + i] + (1.0 - b) * p_from_[j * n + i];
  }
  Eigen::VectorXd x(problem_->numVariables());
  x.head(problem_->numZ()) = subspace_.toZ(p);
  if (problem_->numW() > 0) {
    if (w.size() != problem_->numW())
      throw std::invalid_argument("transition: the load share has " + std::to_string(w.size()) +
                                  " parameters; the problem " + std::to_string(problem_->numW()));
    x.tail(problem_->numW()) = w;
  }
  return x;
}

}  // namespace gaitsweep::gait
