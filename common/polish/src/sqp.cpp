#include "sqp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "dual_qp.hpp"

namespace gaitsweep::polish {
namespace {

using Members = std::vector<std::pair<int, int>>;

/// The same constraints held on the same sides, in any order.
bool sameMembers(Members a, Members b) {
  if (a.size() != b.size()) return false;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  return a == b;
}

/// The rows and bounds of the problem (scaled as Ipopt sees them), and one linearization.
class Linearization {
 public:
  explicit Linearization(const gait::GaitProblem& problem)
      : problem_(problem), n_(problem.numVariables()), m_(problem.numConstraints()) {
    problem.constraintBounds(gl_, gu_);
    problem.variableBounds(xl_, xu_);
    std::vector<int> jac_rows, jac_cols;
    problem.jacobianPattern(jac_rows, jac_cols);
    problem.hessianPattern(hess_rows_, hess_cols_);
    sigma_ = problem.objectiveScale();
    // The pattern lists the compressed rows themselves (GaitProblem::jacobianPattern), so the
    // values of an evaluation are the Jacobian's in order.
    const std::size_t nnz = jac_rows.size();
    J_.resize(m_, n_);
    J_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
    int* outer = J_.outerIndexPtr();
    std::fill(outer, outer + m_ + 1, 0);
    for (std::size_t k = 0; k < nnz; ++k) {
      const int r = jac_rows[k], c = jac_cols[k];
      if (r < 0 || r >= m_ || c < 0 || c >= n_ || (k > 0 && (r < jac_rows[k - 1] || (r == jac_rows[k - 1] && c <= jac_cols[k - 1]))))
        throw std::logic_error("sqp: the problem's Jacobian pattern is not in compressed row order at entry " +
                               std::to_string(k));
      ++outer[r + 1];
    }
    for (int r = 0; r < m_; ++r) outer[r + 1] += outer[r];
    std::copy(jac_cols.begin(), jac_cols.end(), J_.innerIndexPtr());
    std::fill(J_.valuePtr(), J_.valuePtr() + nnz, 0.0);
  }

  int n() const { return n_; }
  int m() const { return m_; }
  bool isEquality(int c) const { return c < m_ && gl_[c] == gu_[c]; }
  double lower(int c) const { return c < m_ ? gl_[c] : xl_[c - m_]; }
  double upper(int c) const { return c < m_ ? gu_[c] : xu_[c - m_]; }
  /// Constraint c's value at the linearization (rows, then the variables for their bounds).
  double value(int c) const { return c < m_ ? eval_.g[c] : x_[c - m_]; }
  Eigen::VectorXd clip(const Eigen::VectorXd& x) const { return x.cwiseMax(xl_).cwiseMin(xu_); }

  /// Values and first derivatives at x.
  void linearize(const Eigen::VectorXd& x) {
    x_ = x;
    problem_.evaluate(x, true, eval_);
    grad_ = sigma_ * eval_.gradient;
    std::copy(eval_.jacobian.data(), eval_.jacobian.data() + J_.nonZeros(), J_.valuePtr());
  }
  double cost() const { return sigma_ * eval_.cost; }
  const Eigen::VectorXd& g() const { return eval_.g; }
  const Eigen::VectorXd& gradient() const { return grad_; }
  const SparseRows& jacobian() const { return J_; }

  /// The scaled cost and the ℓ1 and ∞ norms of the violation at a trial point (values only;
  /// the linearization stays).
  void trial(const Eigen::VectorXd& x, double& f, double& l1, double& linf) {
    problem_.evaluate(x, false, trial_);
    f = sigma_ * trial_.cost;
    violations(trial_.g, x, l1, linf);
  }
  void violations(const Eigen::VectorXd& g, const Eigen::VectorXd& x, double& l1, double& linf) const {
    l1 = linf = 0.0;
    for (int r = 0; r < m_; ++r) {
      const double v = std::max({gl_[r] - g[r], g[r] - gu_[r], 0.0});
      l1 += v;
      linf = std::max(linf, v);
    }
    for (int i = 0; i < n_; ++i) {
      const double v = std::max({xl_[i] - x[i], x[i] - xu_[i], 0.0});
      l1 += v;
      linf = std::max(linf, v);
    }
  }

  /// B = ∇²(σ f + λᵀ g) from the parts: the cost's part σ ∇²f (which the parts alone fix:
  /// every knot's, for the torque cost) kept while the parts stay, plus the rows' part, which
  /// reads only the knots that carry a multiplier (near a solution a few of them).
  void hessian(const gait::HessianParts& parts, const Eigen::VectorXd& lambda) {
    const auto differenced = static_cast<std::size_t>(
        std::count_if(parts.knots.begin(), parts.knots.end(), [](const auto& k) { return k.differences.size() > 0; }));
    if (cost_part_knots_ != differenced || cost_part_.rows() != n_) {
      const Eigen::VectorXd none = Eigen::VectorXd::Zero(m_);
      problem_.hessian(parts, sigma_, none.data(), hess_values_);
      cost_part_.setZero(n_, n_);
      scatter(cost_part_);
      cost_part_knots_ = differenced;
    }
    problem_.hessian(parts, 0.0, lambda.data(), hess_values_);
    B_ = cost_part_;
    scatter(B_);
    scale_ = std::max(1.0, B_.diagonal().cwiseAbs().maxCoeff());
  }
  /// Adds the Hessian values (the pattern's lower triangle) to the symmetric M.
  void scatter(Eigen::MatrixXd& M) const {
    for (std::size_t k = 0; k < hess_rows_.size(); ++k) {
      const int r = hess_rows_[k], c = hess_cols_[k];
      M(r, c) += hess_values_[k];
      if (r != c) M(c, r) += hess_values_[k];
    }
  }
  /// B given (another linearization's, of the same unknowns).
  void setHessian(const Eigen::MatrixXd& B) {
    B_ = B;
    scale_ = std::max(1.0, B_.diagonal().cwiseAbs().maxCoeff());
  }
  bool hasHessian() const { return B_.rows() == n_; }
  const Eigen::MatrixXd& hessianMatrix() const { return B_; }

  /// Factors B + `proximal` · scale · I, made positive definite for the QP. Where it is not,
  /// first by curvature c Σ â âᵀ along the unit gradients of the working set `W`: that leaves
  /// the step of W unchanged (its rows are held anyway) wherever the Hessian is positive
  /// definite on their null space (the second-order condition of a minimum), with a small
  /// shift δ I where it nearly is; then by δ I alone. False when nothing factors.
  bool factor(const Members& W, double proximal) {
    const double delta = std::max(1e-8, proximal) * scale_;
    const auto factors = [&](const Eigen::MatrixXd& M, double d) {
      shifted_ = M;
      shifted_.diagonal().array() += d;
      llt_.compute(shifted_);
      return llt_.info() == Eigen::Success;
    };
    shift_ = 0.0;
    augmented_ = false;
    // Once the working set needed curvature along it, it needs it again: no plain attempt.
    if (last_augment_ == 0.0 && seed_augment_ == 0.0 && factors(B_, delta)) return true;
    if (!W.empty()) {
      // Σ â âᵀ over the members' few non-zeros.
      Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(n_, n_);
      for (const auto& [c, side] : W) {
        if (c >= m_) {
          AtA(c - m_, c - m_) += 1.0;
          continue;
        }
        const double norm2 = std::max(J_.row(c).squaredNorm(), 1e-300);
        for (SparseRows::InnerIterator a(J_, c); a; ++a)
          for (SparseRows::InnerIterator b(J_, c); b; ++b) AtA(b.index(), a.index()) += a.value() * b.value() / norm2;
      }
      // From the last augmentation that worked: it barely changes between iterations.
      const double c0 = last_augment_ > 0.0 ? last_augment_ : seed_augment_ > 0.0 ? seed_augment_ * scale_ : 1e-2 * scale_;
      // The ladder's least rung c that factors at d. B + c Σ â âᵀ + d I grows with c: where its
      // top does not factor, no rung does (then the next d at once, instead of every rung).
      const double top = 1e4 * scale_;
      for (double d = delta; c0 <= top && d <= std::max(1e-1 * scale_, delta); d *= 100.0) {
        double c = c0;
        bool factored = factors(B_ + c * AtA, d);
        if (!factored && 10.0 * c0 <= top && factors(B_ + top * AtA, d))
          for (c = 10.0 * c0; c <= top && !(factored = factors(B_ + c * AtA, d)); c *= 10.0) {
          }
        if (factored) {
          last_augment_ = c;
          shift_ = d;
          augmented_ = true;
          augment_members_ = W;
          return true;
        }
      }
    }
    for (double d = 10.0 * delta; d <= 1e12 * scale_; d *= 10.0)
      if (factors(B_, d)) {
        shift_ = d;
        return true;
      }
    return false;
  }
  /// Where the search for the curvature along the working set starts (relative to the
  /// Hessian's scale; 0: a plain factorization first, then 1e-2).
  void seedAugment(double relative) { seed_augment_ = relative; }
  /// Whether the last factorization added curvature along its working set.
  bool augmentedAlong() const { return augmented_; }

  /// The multipliers of a step for B itself: the QP held its rows with B + c Σ â âᵀ, whose
  /// extra term c â (âᵀd) belongs to member a's multiplier (c (aᵀd) / |a|² more), or for a
  /// bound to ν (c d_i more). The step is the same either way.
  void unaugment(DualQpResult& r) const {
    if (!augmented_ || !r.solved) return;
    for (const auto& [c, side] : augment_members_) {
      if (c < m_) {
        const double norm2 = std::max(J_.row(c).squaredNorm(), 1e-300);
        double ad = 0.0;
        for (SparseRows::InnerIterator a(J_, c); a; ++a) ad += a.value() * r.d[a.index()];
        r.lambda[c] += last_augment_ * ad / norm2;
      } else {
        r.nu[c - m_] += last_augment_ * r.d[c - m_];
      }
    }
  }

  /// The ℓ1 violation the linearization predicts after step d.
  double predictedViolation(const Eigen::VectorXd& d) const {
    const Eigen::VectorXd g = eval_.g + J_ * d;
    double l1 = 0.0, linf = 0.0;
    violations(g, x_ + d, l1, linf);
    return l1;
  }
  /// −(∇fᵀd + ½ dᵀ B d): the decrease of the cost that the QP's model predicts for step d.
  double modelDecrease(const Eigen::VectorXd& d) const {
    return -(grad_.dot(d) + 0.5 * d.dot(B_.selfadjointView<Eigen::Lower>() * d));
  }
  /// The last augmentation's curvature c relative to the Hessian's scale (0: none).
  double relativeAugment() const { return augmented_ ? last_augment_ / scale_ : 0.0; }
  /// The last curvature that made a factorization work, relative to the Hessian's scale (0: none).
  double lastAugment() const { return last_augment_ / scale_; }
  /// The last factorization's shift δ relative to the Hessian's scale.
  double relativeShift() const { return shift_ / scale_; }

  /// The QP of the step from the linearization, with working set `hint` tried first.
  DualQpResult step(const Members& hint, int max_steps) const { return stepWith(eval_.g, hint, max_steps, nullptr); }
  /// The second-order correction of step d (after a trial() at x + d): the same QP with the
  /// rows' values g(x + d) − J d in place of g(x), which bends the step along their curvature.
  /// `step`: that step's QP, whose factors (the same Hessian and rows) start this one.
  DualQpResult correction(const Eigen::VectorXd& d, const DualQpResult& step, int max_steps) const {
    return stepWith(trial_.g - J_ * d, step.active, max_steps, step.factors.get());
  }

 private:
  /// Where the linearized rows contradict each other (far from feasible, or a narrow band
  /// among them), the QP asks only half, then a tenth, of each violated row's way back
  /// (Powell's relaxation); the rows that hold keep their bounds.
  DualQpResult stepWith(const Eigen::VectorXd& g, const Members& hint, int max_steps,
                        const WorkingSetFactors* factors) const {
    const Eigen::MatrixXd L = llt_.matrixL();
    DualQpResult r = solveDualQp(L, grad_, J_, gl_ - g, gu_ - g, xl_ - x_, xu_ - x_, hint, 1e-10, max_steps, factors);
    for (const double keep : {0.5, 0.9}) {
      if (r.solved || !r.infeasible) break;
      const Eigen::VectorXd lo = gl_ - g, hi = gu_ - g;
      const Eigen::VectorXd relaxed_lo = lo - keep * lo.cwiseMax(0.0), relaxed_hi = hi - keep * hi.cwiseMin(0.0);
      // From where the failed QP stopped: its working set, each violated equality held at the
      // relaxed side it now has (measured against the hint again: 42,926 working-set changes
      // instead of 44,663 in the 47 relaxed QPs of 200 velocity polishes). Its steps count too.
      Members from;
      for (const auto& [c, side] : r.active) {
        if (side != 0 || c >= m_) from.emplace_back(c, side);
        else if (lo[c] > 0.0) from.emplace_back(c, -1);
        else if (hi[c] < 0.0) from.emplace_back(c, 1);
      }
      const int spent = r.steps;
      r = solveDualQp(L, grad_, J_, relaxed_lo, relaxed_hi, xl_ - x_, xu_ - x_, from, 1e-10, max_steps);
      r.steps += spent;
      r.factors.reset();  // of the relaxed rows (its equalities held as inequalities)
    }
    return r;
  }

  const gait::GaitProblem& problem_;
  int n_, m_;
  double sigma_ = 1.0, shift_ = 0.0, last_augment_ = 0.0, seed_augment_ = 0.0, scale_ = 1.0;
  bool augmented_ = false;
  Members augment_members_;
  Eigen::VectorXd gl_, gu_, xl_, xu_;
  std::vector<int> hess_rows_, hess_cols_;
  gait::Evaluation eval_, trial_;
  Eigen::VectorXd x_, grad_, hess_values_;
  SparseRows J_;
  Eigen::MatrixXd B_, shifted_;
  /// σ ∇²f from the parts of cost_part_knots_ differenced knots
  Eigen::MatrixXd cost_part_;
  std::size_t cost_part_knots_ = 0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace

SqpOptions polishSqpOptions(const gait::GaitProblem& problem, double stationarity, double cost_change,
                            int max_iterations) {
  const bool torque = problem.cost() == gait::Cost::kTorque;
  SqpOptions so;
  so.feasibility_tol = problem.options().constr_viol_tol;
  // Measured on 200 points per cost (README, "The polish"): the velocity cost's polishes end
  // as well at 1e-2 without a test of the cost's change, which would cost them iterations
  // (median 23 -> 29 ms); the torque cost's crawl (SqpOptions::converged_change) needs both.
  // A test tighter than the cost's own is aimed at, and where the SQP stops short of it, it
  // ends at the last iterate that met the cost's own (instead of handing the polish to Ipopt).
  // Measured on 200 velocity points: aiming at 1e-3, 195 end within 0.5 % of the full solve
  // instead of 192 (the SQP hands over 23 instead of 19; at 3e-3 without the looser ending,
  // 194 and 33), but the median rises 2 % and the p90 from 64 to 120 ms, so the default stays
  // the cost's own. For the torque cost a tighter aim changed no polish's standing (190 within
  // 0.5 % at 1e-3 and at 5e-4).
  const double own = torque ? 3e-3 : 1e-2;
  so.stationarity_tol = stationarity > 0.0 ? stationarity : own;
  if (so.stationarity_tol < own) so.accept_stationarity = own;
  if (cost_change > 0.0) so.converged_change = cost_change;
  else if (torque) so.converged_change = 1e-4;
  so.max_iterations = std::min(so.max_iterations, max_iterations);
  // The torque cost's polishes that still move the cost by 1e-3–3e-3 an iteration once feasible
  // mostly finish: on 200 points 119 finished in the SQP instead of 113, 6 % sooner at the
  // median, the same 190 within 0.5 % of the full solve (with PolishOptions::sqp_cost_rise
  // to catch the dearer minima; 188 of 189 within 0.5 % of the cheapest found).
  if (torque) so.far_change = 3e-3;
  // No second solve of a step along its own working set: from a prediction (unlike from a
  // harsher start, tests/test_polish.cpp) it was measured to cost 15 % of the median polish,
  // and to change the polished cost by 1e-10 at the median and 0.24 % at most (60 velocity
  // points, one core, one run after the other).
  so.realign = 0;
  return so;
}

SqpResult sqp(const gait::GaitProblem& problem, const Eigen::VectorXd& x0, const SqpOptions& options,
              const SqpWarm* warm, const Members& first) {
  Linearization lin(problem);
  if (warm) lin.seedAugment(warm->augment);
  const int n = lin.n(), m = lin.m();
  SqpResult out;
  Eigen::VectorXd x = lin.clip(warm ? warm->point.x : x0);
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m), nu = Eigen::VectorXd::Zero(n);
  lin.linearize(x);
  // The first working set: the members of the warm start's, the hint, or the constraints
  // that x0 violates or nearly holds (within 1 % of their range).
  Members hint;
  if (!warm && !first.empty()) {
    for (const auto& [c, side] : first)
      if (c >= 0 && c < m + n && side != 0) hint.emplace_back(c, side);
  } else if (warm) {
    lambda = warm->point.lambda;
    nu = warm->point.nu;
    for (int c = 0; c < m + n; ++c) {
      const double mult = c < m ? lambda[c] : nu[c - m];
      if (mult != 0.0) hint.emplace_back(c, mult > 0 ? 1 : -1);
    }
  } else {
    for (int c = 0; c < m + n; ++c) {
      if (lin.isEquality(c)) continue;
      const double v = lin.value(c), lo = lin.lower(c), hi = lin.upper(c);
      const double width = std::isfinite(hi - lo) ? hi - lo : 1.0 + std::abs(std::isfinite(hi) ? hi : lo);
      if (v > hi - 0.01 * width) hint.emplace_back(c, 1);
      else if (v < lo + 0.01 * width) hint.emplace_back(c, -1);
    }
  }
  // One set of Hessian differences, at the start: the multipliers of every iteration weight
  // it (differences taken anew at every iterate were measured to save no iteration). A knot's
  // are taken once a multiplier reaches its rows (the velocity cost's own Hessian needs none).
  if (warm && warm->problem && warm->parts) problem.hessianParts(x, out.parts, *warm->problem, *warm->parts);
  else problem.neededHessianParts(x, out.parts, lambda.data());
  double rho = 1.0, f_last = 0.0;
  int nonconvex = 0, short_steps = 0, far = 0;
  // The last iterate that met SqpOptions::accept_stationarity, and what it ends with there.
  struct Accepted {
    SqpPoint point;
    Eigen::MatrixXd hessian;
    double augment = 0.0;
    SqpIterate record;
  };
  std::optional<Accepted> accepted;
  for (int it = 0;; ++it) {
    // Convergence at x with the multipliers of the last step (Ipopt's scaled dual residual).
    double l1 = 0.0, linf = 0.0;
    lin.violations(lin.g(), x, l1, linf);
    const Eigen::VectorXd residual = lin.gradient() + lin.jacobian().transpose() * lambda + nu;
    const double sd = std::max(100.0, (lambda.lpNorm<1>() + nu.lpNorm<1>()) / (m + n)) / 100.0;
    out.violation = linf;
    out.stationarity = residual.lpNorm<Eigen::Infinity>() / sd;
    SqpIterate record;
    record.cost = lin.cost();
    record.violation = linf;
    record.stationarity = out.stationarity;
    // The last step's change of the cost, relative to it (0 before any step or without one).
    const double change = it == 0 || lin.cost() == f_last ? 0.0 : std::abs(lin.cost() - f_last) / std::abs(lin.cost());
    const bool settled_here = (it > 0 || warm) && linf <= options.feasibility_tol && change <= options.converged_change;
    if (settled_here && out.stationarity <= options.accept_stationarity) {
      accepted = Accepted{{x, lambda, nu}, lin.hasHessian() ? lin.hessianMatrix() : Eigen::MatrixXd(), lin.lastAugment(), record};
    }
    if (settled_here && out.stationarity <= options.stationarity_tol) {
      out.history.push_back(record);
      out.converged = true;
      out.reason = "converged";
      break;
    }
    const auto stop = [&](const char* reason) {
      out.history.push_back(record);
      out.reason = reason;
    };
    if (it >= options.max_iterations) {
      stop("max_iterations");
      break;
    }
    // A working set that keeps changing (every QP solved from far) costs more than Ipopt.
    if (out.qp_steps > options.max_total_qp_steps) {
      stop("qp_budget");
      break;
    }
    // Feasible, yet the cost still moves by more than far_change per iteration: x is far from
    // a minimum (a prediction of another shape), where Ipopt's path does better.
    far = linf <= 10.0 * options.feasibility_tol && it > 0 && change > options.far_change ? far + 1 : 0;
    f_last = lin.cost();
    if (far >= 2) {
      stop("far_from_minimum");
      break;
    }
    out.iterations = it + 1;
    // Where only feasibility is missing (x stationary, the cost settled), the step corrects
    // it, which the last Hessian weights as well as a new one: the weighting is skipped.
    const bool settled = out.stationarity <= options.stationarity_tol && change <= options.converged_change;
    const bool keep = options.reuse_stationary_hessian && settled;
    if (keep && it == 0 && warm && warm->hessian) lin.setHessian(*warm->hessian);
    record.kept_hessian = keep && lin.hasHessian();
    if (!record.kept_hessian) {
      problem.completeHessianParts(out.parts, lambda.data());
      lin.hessian(out.parts, lambda);
      ++out.hessians;
    }
    // The step taken: its direction, multipliers and length.
    struct Taken {
      Eigen::VectorXd d, lambda, nu;
      double alpha = 0.0;
    };
    std::optional<Taken> taken;
    const char* failed = nullptr;
    for (int retry = 0; retry < 4 && !failed && !(taken && taken->alpha >= 0.1); ++retry) {
      const double proximal = retry == 0 ? 0.0 : std::pow(10.0, retry - 5);
      if (!lin.factor(hint, proximal)) {
        failed = "hessian";
        break;
      }
      // Where B needs a large shift the step is a short gradient step: Ipopt's inertia
      // correction does better from there.
      if (retry == 0) {
        record.shift = lin.relativeShift();
        record.augment = lin.relativeAugment();
        nonconvex = lin.relativeShift() > options.max_relative_shift ? nonconvex + 1 : 0;
        if (nonconvex >= options.nonconvex_stops) {
          failed = "nonconvex";
          break;
        }
      }
      const auto budget = [&] { return std::max(1, std::min(options.max_qp_steps, options.max_total_qp_steps - out.qp_steps)); };
      DualQpResult step = lin.step(hint, budget());
      out.qp_steps += step.steps;
      record.qp_steps += step.steps;
      // The curvature along the working set belongs along the step's own working set: along a
      // member that the step leaves it bends the step (and its multipliers).
      for (int again = 0; again < options.realign && step.solved && lin.augmentedAlong() && !sameMembers(step.active, hint);
           ++again) {
        hint = step.active;
        if (!lin.factor(hint, proximal)) {
          failed = "hessian";
          break;
        }
        step = lin.step(hint, budget());
        out.qp_steps += step.steps;
        record.qp_steps += step.steps;
      }
      if (failed) break;
      lin.unaugment(step);
      if (!step.solved) {
        if (!taken)
          failed = step.infeasible ? "qp_infeasible" : out.qp_steps >= options.max_total_qp_steps ? "qp_budget" : "qp_steps";
        break;
      }
      hint = step.active;
      // The ℓ1 merit function along the step, its penalty above every multiplier.
      rho = std::max(rho, 1.1 * std::max(step.lambda.lpNorm<Eigen::Infinity>(), step.nu.lpNorm<Eigen::Infinity>()));
      // The decrease the step promises: of the cost, and of the violation down to what the
      // linearization predicts (less than all of it after a relaxation).
      const double phi0 = lin.cost() + rho * l1;
      const double slope = std::min(lin.gradient().dot(step.d) - rho * (l1 - lin.predictedViolation(step.d)), 0.0);
      // The step's second-order correction (the same QP with the rows' values at x + d, from
      // its working set), tried at x plus its direction; nothing where its QP or that trial fails.
      const auto corrected = [&](double& f, double& v1, double& vinf) -> std::optional<DualQpResult> {
        DualQpResult soc = lin.correction(step.d, step, budget());
        out.qp_steps += soc.steps;
        record.qp_steps += soc.steps;
        lin.unaugment(soc);
        if (!soc.solved) return std::nullopt;
        lin.trial(x + soc.d, f, v1, vinf);
        if (!std::isfinite(f) || !std::isfinite(v1)) return std::nullopt;
        return soc;
      };
      double alpha = 1.0;
      for (int ls = 0; ls < 10; ++ls, alpha *= 0.5) {
        double f = 0.0, v1 = 0.0, vinf = 0.0;
        lin.trial(x + alpha * step.d, f, v1, vinf);
        // Armijo on the merit function, or a full step that adds no violation.
        if (std::isfinite(f) && std::isfinite(v1) &&
            (f + rho * v1 <= phi0 + 1e-4 * alpha * slope || (ls == 0 && vinf <= std::max(linf, options.feasibility_tol)))) {
          if (!taken || alpha > taken->alpha) taken = Taken{step.d, step.lambda, step.nu, alpha};
          if (ls == 0 && settled && options.correct_feasibility && vinf > options.feasibility_tol) {
            // From a stationary x the full step holds the linearized rows, and what it leaves
            // infeasible is their curvature: its second-order correction (one more QP, from
            // the step's working set) removes most of that instead of another iteration.
            const double merit = f + rho * v1, before = vinf;
            const std::optional<DualQpResult> soc = corrected(f, v1, vinf);
            if (soc && vinf < before && f + rho * v1 <= merit + 1e-9 * std::abs(merit)) {
              taken = Taken{soc->d, soc->lambda, soc->nu, 1.0};
              ++out.corrections;
            }
          }
          break;
        }
        if (ls == 0 && std::isfinite(f) && std::isfinite(v1)) {
          // Near a solution the merit function rejects Newton steps that the rows' curvature
          // makes slightly infeasible (the Maratos effect): the second-order correction first.
          const std::optional<DualQpResult> soc = corrected(f, v1, vinf);
          if (soc && f + rho * v1 <= phi0 + 1e-4 * slope) {
            taken = Taken{soc->d, soc->lambda, soc->nu, 1.0};
            ++out.corrections;
            break;
          }
        }
      }
      // A step cut below a tenth: once more with a proximal term (1e-4, 1e-3, 1e-2 of the
      // Hessian's scale), which shortens it along the weak curvature instead of along itself.
    }
    if (failed) {
      stop(failed);
      break;
    }
    record.alpha = taken ? taken->alpha : 0.0;
    if (taken) {
      record.step = taken->d.lpNorm<Eigen::Infinity>();
      record.predicted = lin.modelDecrease(taken->d);
      record.slope = -lin.gradient().dot(taken->d);
      record.active = hint;
    }
    out.history.push_back(record);
    if (!taken) {
      out.reason = "line_search";
      break;
    }
    const double alpha = taken->alpha;
    // Steps the merit function keeps cutting short make little progress.
    short_steps = alpha < 0.1 ? short_steps + 1 : 0;
    if (short_steps >= 3) {
      out.reason = "short_steps";
      break;
    }
    x = lin.clip(x + alpha * taken->d);
    lambda += alpha * (taken->lambda - lambda);
    nu += alpha * (taken->nu - nu);
    lin.linearize(x);
  }
  out.point = {x, lambda, nu};
  out.augment = lin.lastAugment();
  if (lin.hasHessian()) out.hessian = lin.hessianMatrix();
  if (!out.converged && accepted) {
    // Stopped short of the tight test after meeting the looser one: the last iterate that did.
    out.point = std::move(accepted->point);
    out.hessian = std::move(accepted->hessian);
    out.augment = accepted->augment;
    out.violation = accepted->record.violation;
    out.stationarity = accepted->record.stationarity;
    out.history.push_back(accepted->record);
    out.converged = out.loose = true;
    out.reason = "converged";
  }
  return out;
}

}  // namespace gaitsweep::polish
