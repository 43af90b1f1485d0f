#include "gaitsweep/gait/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include "gaitsweep/gait/nominal.hpp"
#include "gaitsweep/kkt/ma27.hpp"

namespace gaitsweep::gait {
namespace {

/// The multipliers of a solution: of the constraint rows and of the variable bounds.
struct Duals {
  Eigen::VectorXd lambda, z_lower, z_upper;
};

/// Translates between Ipopt and GaitProblem; holds no modelling logic.
class GaitTNLP : public Ipopt::TNLP {
 public:
  GaitTNLP(const GaitProblem& problem, Eigen::VectorXd x0, const Duals* warm = nullptr)
      : problem_(problem), x0_(std::move(x0)), warm_(warm),
        exact_(problem.options().hessian == Hessian::kFiniteDifference) {
    problem_.jacobianPattern(jac_rows_, jac_cols_);
    if (exact_) problem_.hessianPattern(hess_rows_, hess_cols_);
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac,
                    Ipopt::Index& nnz_h, IndexStyleEnum& style) override {
    n = problem_.numVariables();
    m = problem_.numConstraints();
    nnz_jac = problem_.jacobianNonZeros();
    nnz_h = exact_ ? problem_.hessianNonZeros() : 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    Eigen::VectorXd lo, up;
    problem_.variableBounds(lo, up);
    for (int i = 0; i < n; ++i) {
      x_l[i] = std::isfinite(lo[i]) ? lo[i] : -2e19;
      x_u[i] = std::isfinite(up[i]) ? up[i] : 2e19;
    }
    problem_.constraintBounds(lo, up);
    for (int i = 0; i < m; ++i) {
      g_l[i] = std::isfinite(lo[i]) ? lo[i] : -2e19;
      g_u[i] = std::isfinite(up[i]) ? up[i] : 2e19;
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_l, Ipopt::Number* z_u, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override {
    if (!init_x || ((init_z || init_lambda) && !warm_)) return false;
    for (int i = 0; i < n; ++i) x[i] = x0_[i];
    if (init_z)
      for (int i = 0; i < n; ++i) {
        z_l[i] = warm_->z_lower[i];
        z_u[i] = warm_->z_upper[i];
      }
    if (init_lambda)
      for (int i = 0; i < m; ++i) lambda[i] = warm_->lambda[i];
    return true;
  }

  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& f) override {
    if (!update(n, x, new_x, false)) return false;
    f = eval_.cost;
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad) override {
    if (!update(n, x, new_x, true)) return false;
    for (int i = 0; i < n; ++i) grad[i] = eval_.gradient[i];
    return true;
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override {
    if (!update(n, x, new_x, false)) return false;
    for (int i = 0; i < m; ++i) g[i] = eval_.g[i];
    return eval_.g.allFinite();
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index,
                  Ipopt::Index nele, Ipopt::Index* rows, Ipopt::Index* cols,
                  Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < nele; ++i) {
        rows[i] = jac_rows_[i];
        cols[i] = jac_cols_[i];
      }
      return true;
    }
    if (!update(n, x, new_x, true)) return false;
    for (int i = 0; i < nele; ++i) values[i] = eval_.jacobian[i];
    return eval_.jacobian.allFinite();
  }

  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor,
              Ipopt::Index, const Ipopt::Number* lambda, bool, Ipopt::Index nele,
              Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override {
    if (!exact_) return false;
    if (values == nullptr) {
      for (int i = 0; i < nele; ++i) {
        rows[i] = hess_rows_[i];
        cols[i] = hess_cols_[i];
      }
      return true;
    }
    try {
      // The differences depend on x alone: near the point where they were taken (the last
      // iterations of a solve, a refinement round) they are weighted with the new multipliers.
      const Eigen::Map<const Eigen::VectorXd> at(x, n);
      ++hessians_;
      if (parts_.x.size() != n || !((at - parts_.x).lpNorm<Eigen::Infinity>() <= problem_.options().hessian_reuse)) {
        problem_.hessianParts(at, parts_);
        ++hessian_differences_;
      }
      problem_.hessian(parts_, obj_factor, lambda, hess_);
    } catch (const std::exception&) {
      return false;
    }
    for (int i = 0; i < nele; ++i) values[i] = hess_[i];
    return hess_.allFinite();
  }

  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_l, const Ipopt::Number* z_u, Ipopt::Index m,
                         const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    duals_.z_lower = Eigen::Map<const Eigen::VectorXd>(z_l, n);
    duals_.z_upper = Eigen::Map<const Eigen::VectorXd>(z_u, n);
    duals_.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  }

  const Eigen::VectorXd& solution() const { return solution_; }
  int hessians() const { return hessians_; }
  int hessianDifferences() const { return hessian_differences_; }
  const Duals& duals() const { return duals_; }

 private:
  /// Evaluates at x once per new point; derivatives only when asked for.
  bool update(int n, const Ipopt::Number* x, bool new_x, bool derivatives) {
    if (new_x || x_.size() != n) {
      x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
      have_values_ = have_derivatives_ = false;
    }
    if (derivatives ? have_derivatives_ : have_values_) return true;
    try {
      problem_.evaluate(x_, derivatives, eval_);
    } catch (const std::exception&) {
      return false;
    }
    have_values_ = true;
    have_derivatives_ = have_derivatives_ || derivatives;
    return true;
  }

  const GaitProblem& problem_;
  Eigen::VectorXd x0_;
  const Duals* warm_;
  Duals duals_;
  Eigen::VectorXd x_;
  Evaluation eval_;
  bool have_values_ = false, have_derivatives_ = false;
  bool exact_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  Eigen::VectorXd hess_;
  HessianParts parts_;
  int hessians_ = 0, hessian_differences_ = 0;
  Eigen::VectorXd solution_;
};

}  // namespace

const char* statusName(SolveStatus s) {
  switch (s) {
    case SolveStatus::kSuccess: return "success";
    case SolveStatus::kDenseInfeasible: return "dense_infeasible";
    case SolveStatus::kAcceptable: return "acceptable";
    case SolveStatus::kInfeasible: return "infeasible";
    case SolveStatus::kSmallStep: return "small_step";
    case SolveStatus::kDiverging: return "diverging";
    case SolveStatus::kStopped: return "stopped";
    case SolveStatus::kFeasiblePoint: return "feasible_point";
    case SolveStatus::kMaxIterations: return "max_iterations";
    case SolveStatus::kRestorationFailed: return "restoration_failed";
    case SolveStatus::kStepError: return "step_error";
    case SolveStatus::kMaxTime: return "max_time";
    case SolveStatus::kTooFewDegrees: return "too_few_degrees_of_freedom";
    case SolveStatus::kInvalidProblem: return "invalid_problem";
    case SolveStatus::kInvalidOption: return "invalid_option";
    case SolveStatus::kInvalidNumber: return "invalid_number";
    case SolveStatus::kException: return "exception";
    case SolveStatus::kOutOfMemory: return "out_of_memory";
    case SolveStatus::kInternalError: return "internal_error";
  }
  return "internal_error";
}

SolveStatus statusFromIpopt(int code) {
  switch (static_cast<Ipopt::ApplicationReturnStatus>(code)) {
    case Ipopt::Solve_Succeeded: return SolveStatus::kSuccess;
    case Ipopt::Solved_To_Acceptable_Level: return SolveStatus::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected: return SolveStatus::kInfeasible;
    case Ipopt::Search_Direction_Becomes_Too_Small: return SolveStatus::kSmallStep;
    case Ipopt::Diverging_Iterates: return SolveStatus::kDiverging;
    case Ipopt::User_Requested_Stop: return SolveStatus::kStopped;
    case Ipopt::Feasible_Point_Found: return SolveStatus::kFeasiblePoint;
    case Ipopt::Maximum_Iterations_Exceeded: return SolveStatus::kMaxIterations;
    case Ipopt::Restoration_Failed: return SolveStatus::kRestorationFailed;
    case Ipopt::Error_In_Step_Computation: return SolveStatus::kStepError;
    case Ipopt::Maximum_CpuTime_Exceeded: return SolveStatus::kMaxTime;
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return SolveStatus::kTooFewDegrees;
    case Ipopt::Invalid_Problem_Definition: return SolveStatus::kInvalidProblem;
    case Ipopt::Invalid_Option: return SolveStatus::kInvalidOption;
    case Ipopt::Invalid_Number_Detected: return SolveStatus::kInvalidNumber;
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown: return SolveStatus::kException;
    case Ipopt::Insufficient_Memory: return SolveStatus::kOutOfMemory;
    case Ipopt::Internal_Error: return SolveStatus::kInternalError;
  }
  return SolveStatus::kInternalError;
}

Score scoreWith(const GaitProblem& problem, const GaitProblem& dense, const Eigen::VectorXd& x,
                std::vector<double>* dense_knots) {
  Score s;
  Evaluation e;
  problem.evaluate(x, false, e);
  s.cost = e.cost;
  s.max_violation = problem.violation(x).max;
  s.worst = dense.violation(x, dense_knots);
  s.max_violation_dense = s.worst.max;
  return s;
}

Score score(const GaitProblem& problem, const Eigen::VectorXd& x) {
  const GaitProblem dense(problem.model(), problem.trajectory(), problem.cyclic(), problem.options(), problem.task(),
                          problem.cost(), problem.options().dense_dt);
  return scoreWith(problem, dense, x);
}

Scorer::Scorer(const model::Model& model, const spline::SplineTrajectory& trajectory,
               const spline::CyclicSubspace& cyclic, const ProblemOptions& options, const Task& task, Cost cost)
    : nlp_(model, trajectory, cyclic, options, task, cost),
      dense_(model, trajectory, cyclic, options, task, cost, options.dense_dt) {}

Score Scorer::score(const Eigen::VectorXd& x) const { return scoreWith(nlp_, dense_, x); }

Eigen::VectorXd drawStart(const GaitProblem& problem, const StartOptions& start,
                          std::uint64_t seed) {
  const spline::CyclicSubspace& cyclic = problem.cyclic();
  const spline::SplineTrajectory& traj = problem.trajectory();
  const Eigen::VectorXd z0 =
      fitNominalStep(problem.model(), traj, cyclic, problem.task(),
                     problem.options().single_support_ratio, start);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int n = traj.spline().size(), d = traj.spline().degree();
  const std::vector<double>& knots = traj.spline().knots();
  const std::vector<int>& free = cyclic.freeIndices();
  Eigen::VectorXd z = z0;
  for (int j = 0; j < traj.numJoints(); ++j) {
    std::vector<double> amp(start.noise_modes);
    for (int k = 0; k < start.noise_modes; ++k) amp[k] = start.noise / (k + 1) * gauss(rng);
    for (int i = 0; i < z.size(); ++i) {
      const int pi = free[i];
      if (pi / n != j) continue;
      const int c = pi % n;
      double xi = 0.0;  // Greville abscissa of control point c
      for (int m = 1; m <= d; ++m) xi += knots[c + m];
      xi /= d;
      for (int k = 0; k < start.noise_modes; ++k) z[i] += amp[k] * std::sin(M_PI * (k + 1) * xi);
    }
  }
  Eigen::VectorXd x(problem.numVariables());
  x << z, problem.defaultDistribution();
  return x;
}

namespace {

/// One Ipopt run, scored with the dense problem `dense`; from the multipliers `warm` when
/// given (a refinement round), and with the solution's multipliers written to `duals`.
SolveResult ipoptRun(const GaitProblem& problem, const GaitProblem& dense, const Eigen::VectorXd& x0, double tol,
                     const FirstRun& first, const Duals* warm = nullptr, Duals* duals = nullptr,
                     std::vector<double>* dense_knots = nullptr) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  const ProblemOptions& o = problem.options();
  app->Options()->SetIntegerValue("print_level", o.print_level);
  if (o.print_level >= 3) app->Options()->SetStringValue("print_timing_statistics", "yes");
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation",
                                 o.hessian == Hessian::kLimitedMemory ? "limited-memory" : "exact");
  if (o.linear_solver == LinearSolver::kCondensed && gaitsweep_kkt_ma27_available()) {
    // gaitsweep::kkt behind Ipopt's MA27 door (libhsl.so, linked and so loaded): the 1,100
    // inequality rows and their slacks are eliminated as 1×1 and 2×2 pivots and the ~200
    // remaining unknowns factored dense. MA27's MC19 scaling is not there, and not needed.
    app->Options()->SetStringValue("linear_solver", "ma27");
    app->Options()->SetStringValue("linear_system_scaling", "none");
  } else {
    app->Options()->SetStringValue("linear_solver", "mumps");
  }
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  // Rows and cost are scaled by the problem itself (GaitProblem row scales, objectiveScale);
  // Ipopt's gradient-based scaling on top of them measurably hurt convergence.
  app->Options()->SetStringValue("nlp_scaling_method", "none");
  // For the same reason MUMPS' own scalings are off: about 25 % less time per solve.
  app->Options()->SetIntegerValue("mumps_permuting_scaling", 0);
  app->Options()->SetIntegerValue("mumps_scaling", 0);
  // MUMPS' automatic ordering stays: SCOTCH's measured 12-19 % faster on the 20 velocity pairs
  // (median 1.32-1.45 s against 1.64 s) but is not reproducible within a process (its random
  // state carries over from one factorization to the next), and a solve must be bit for bit
  // the same for the same seed.
  // Second-order corrections cost constraint evaluations and back-solves and, measured on
  // the 20-pair benchmark, did not save a single iteration here.
  app->Options()->SetIntegerValue("max_soc", 0);
  app->Options()->SetNumericValue("tol", tol);
  app->Options()->SetNumericValue("constr_viol_tol", std::min(o.constr_viol_tol, 100 * tol));
  app->Options()->SetIntegerValue("max_iter", first.max_iter > 0 ? first.max_iter : o.max_iter);
  app->Options()->SetIntegerValue("limited_memory_max_history", o.lbfgs_memory);
  app->Options()->SetNumericValue("obj_scaling_factor", problem.objectiveScale());
  app->Options()->SetNumericValue("max_cpu_time", o.max_seconds);
  if (!warm && first.monotone) {
    // The adaptive strategy ignores mu_init and starts from its own oracle, far from x0.
    app->Options()->SetStringValue("mu_strategy", "monotone");
    app->Options()->SetNumericValue("mu_init", first.mu_init);
  }
  if (!warm)  // FirstRun's default is Ipopt's own
    for (const char* push : {"bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac"})
      app->Options()->SetNumericValue(push, first.bound_push);
  if (warm) {
    // From the last round's primal-dual point: measured on the benchmark's pairs, pushes of
    // 1e-3 need about half the iterations of a cold re-start; pushes of 1e-4 took 91 instead
    // of 79 (velocity medians), and of 1e-6 pin the previously active rows to their bounds
    // and stall in restoration. The adaptive barrier starts from its own oracle (mu_init
    // 1e-2, 1e-3 and 1e-4 gave the same iterations on every pair); a monotone barrier from
    // 1e-5 saved 3 of 79 iterations and is not worth a second strategy.
    app->Options()->SetStringValue("warm_start_init_point", "yes");
    for (const char* push : {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
                             "warm_start_slack_bound_frac", "warm_start_mult_bound_push"})
      app->Options()->SetNumericValue(push, 1e-3);
  }
  SolveResult r;
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    r.status = SolveStatus::kInvalidOption;
    return r;
  }
  Ipopt::SmartPtr<GaitTNLP> nlp = new GaitTNLP(problem, x0, warm);
  const auto t0 = std::chrono::steady_clock::now();
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = statusFromIpopt(status);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats))
    r.iterations = stats->IterationCount();
  r.hessians = nlp->hessians();
  r.hessian_differences = nlp->hessianDifferences();
  r.x = nlp->solution().size() == problem.numVariables() ? nlp->solution() : x0;
  r.z = r.x.head(problem.numZ());
  r.w = r.x.tail(problem.numW());
  r.p = problem.splineParameters(r.x);
  if (r.x.allFinite()) r.score = scoreWith(problem, dense, r.x, dense_knots);
  r.collocation = problem.extraTimes();
  if (duals) *duals = nlp->duals();
  return r;
}

/// The multipliers of `from` carried over to `to` (rows `to` adds start at zero).
Duals carryOver(const Duals& d, const GaitProblem& from, const GaitProblem& to) {
  return {carryRows(from, to, d.lambda), d.z_lower, d.z_upper};
}

}  // namespace

std::vector<int> activeConstraints(const GaitProblem& problem, const Eigen::VectorXd& x, double tol) {
  Eigen::VectorXd gl, gu, xl, xu;
  problem.constraintBounds(gl, gu);
  problem.variableBounds(xl, xu);
  Evaluation e;
  problem.evaluate(x, false, e);
  const int m = problem.numConstraints();
  std::vector<int> out;
  const auto at = [tol](double v, double bound) { return std::isfinite(bound) && std::abs(v - bound) <= tol * (1.0 + std::abs(bound)); };
  const auto consider = [&](int c, double v, double lo, double hi) {
    if (lo == hi) return;
    if (at(v, hi)) out.push_back(c + 1);
    else if (at(v, lo)) out.push_back(-(c + 1));
  };
  for (int r = 0; r < m; ++r) consider(r, e.g[r], gl[r], gu[r]);
  for (int i = 0; i < x.size(); ++i) consider(m + i, x[i], xl[i], xu[i]);
  return out;
}

std::vector<std::pair<int, int>> workingSetOf(const std::vector<int>& active, const GaitProblem& problem) {
  const int constraints = problem.numConstraints() + problem.numVariables();
  std::vector<std::pair<int, int>> out;
  for (const int a : active)
    if (a != 0 && std::abs(a) <= constraints) out.emplace_back(std::abs(a) - 1, a > 0 ? 1 : -1);
  return out;
}

Eigen::VectorXd carryRows(const GaitProblem& from, const GaitProblem& to, const Eigen::VectorXd& values) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(to.numConstraints());
  const std::vector<int> map = to.rowsIn(from);
  for (std::size_t r = 0; r < map.size(); ++r)
    if (map[r] >= 0) out[static_cast<Eigen::Index>(r)] = values[map[r]];
  return out;
}

std::unique_ptr<GaitProblem> refinedProblem(const GaitProblem& last, const GaitProblem& dense,
                                            const Eigen::VectorXd& x, double tol) {
  return refinedProblem(last, dense, dense.knotViolations(x), tol);
}

std::unique_ptr<GaitProblem> refinedProblem(const GaitProblem& last, const GaitProblem& dense,
                                            const std::vector<double>& dense_knots, double tol) {
  const std::vector<double> add = violationPeaks(last, dense, dense_knots, tol);
  if (add.empty()) return nullptr;
  std::vector<double> extra = last.extraTimes();
  extra.insert(extra.end(), add.begin(), add.end());
  std::sort(extra.begin(), extra.end());
  return std::make_unique<GaitProblem>(last.model(), last.trajectory(), last.cyclic(), last.options(), last.task(),
                                       last.cost(), extra);
}

std::vector<double> violationPeaks(const GaitProblem& problem, const GaitProblem& dense, const Eigen::VectorXd& x,
                                   double tol) {
  return violationPeaks(problem, dense, dense.knotViolations(x), tol);
}

std::vector<double> violationPeaks(const GaitProblem& problem, const GaitProblem& dense,
                                   const std::vector<double>& v, double tol) {
  if (v.size() != dense.knots().size())
    throw std::invalid_argument("violationPeaks: " + std::to_string(v.size()) + " knot violations for a grid of " +
                                std::to_string(dense.knots().size()) + " knots");
  const std::vector<Knot>& grid = dense.knots();
  std::vector<double> existing;
  for (const Knot& k : problem.knots()) existing.push_back(k.s);
  std::vector<double> peaks;
  const auto add = [&](std::size_t i) {
    const double s = grid[i].s;
    if (!(s > 0.0 && s < 1.0)) return;
    const bool known = std::any_of(existing.begin(), existing.end(), [s](double e) { return std::abs(e - s) < 1e-9; });
    if (!known && (peaks.empty() || std::abs(peaks.back() - s) > 1e-9)) peaks.push_back(s);
  };
  // Each run of violating grid times: its ends and, between them, its local maxima.
  for (std::size_t i = 0; i < v.size();) {
    if (!(v[i] > tol)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < v.size() && v[j + 1] > tol) ++j;
    add(i);
    for (std::size_t k = i + 1; k < j; ++k)
      if (v[k] >= v[k - 1] && v[k] >= v[k + 1]) add(k);
    if (j > i) add(j);
    i = j + 1;
  }
  return peaks;
}

SolveResult solveFrom(const GaitProblem& problem, const Eigen::VectorXd& x0, double tol) {
  return solveFrom(problem, x0, tol, FirstRun{});
}

SolveResult solveFrom(const GaitProblem& problem, const Eigen::VectorXd& x0, double tol, const FirstRun& first) {
  const ProblemOptions& o = problem.options();
  const GaitProblem dense(problem.model(), problem.trajectory(), problem.cyclic(), o, problem.task(), problem.cost(),
                          o.dense_dt);
  Duals duals;
  std::vector<double> dense_knots;  // the last converged round's, for the next round's knots
  SolveResult r = ipoptRun(problem, dense, x0, tol, first, nullptr, &duals, &dense_knots);
  std::unique_ptr<GaitProblem> refined;  // the last round's problem
  for (int round = 1; round <= o.max_refinements && r.converged() && r.score.max_violation_dense > o.dense_tol;
       ++round) {
    const GaitProblem& last = refined ? *refined : problem;
    // A converged round was scored (its x is finite), so its knot violations are there.
    std::unique_ptr<GaitProblem> next_problem = refinedProblem(last, dense, dense_knots, o.dense_tol);
    if (!next_problem) break;
    const Duals warm = carryOver(duals, last, *next_problem);
    refined = std::move(next_problem);
    std::vector<double> next_knots;
    const SolveResult next = ipoptRun(*refined, dense, r.x, tol, first, &warm, &duals, &next_knots);
    const int iterations = r.iterations + next.iterations, hessians = r.hessians + next.hessians,
              differences = r.hessian_differences + next.hessian_differences;
    const double seconds = r.seconds + next.seconds;
    // A round that does not converge keeps the last converged solution (and its collocation):
    // a KKT point that misses the dense bound, which a refine can still take further.
    if (next.converged()) {
      r = next;
      dense_knots = std::move(next_knots);
    }
    r.iterations = iterations;
    r.hessians = hessians;
    r.hessian_differences = differences;
    r.seconds = seconds;
    r.refinements = round;
    if (!next.converged()) break;
  }
  if (r.converged() && !(r.score.max_violation_dense <= o.dense_tol)) r.status = SolveStatus::kDenseInfeasible;
  return r;
}

int ipoptDerivativeCheck(const GaitProblem& problem, const Eigen::VectorXd& x, bool second_order,
                         double perturbation, double tol, std::string* report) {
  char path[] = "/tmp/gaitsweep-derivative-check-XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) throw std::runtime_error("derivative check: cannot create a temporary file");
  close(fd);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("output_file", path);
  app->Options()->SetIntegerValue("file_print_level", 4);
  app->Options()->SetStringValue("derivative_test", second_order ? "second-order" : "first-order");
  app->Options()->SetNumericValue("derivative_test_perturbation", perturbation);
  app->Options()->SetNumericValue("derivative_test_tol", tol);
  app->Options()->SetNumericValue("point_perturbation_radius", 0.0);
  app->Options()->SetIntegerValue("max_iter", 0);
  app->Options()->SetStringValue("hessian_approximation",
                                 problem.options().hessian == Hessian::kLimitedMemory
                                     ? "limited-memory"
                                     : "exact");
  if (app->Initialize() != Ipopt::Solve_Succeeded)
    throw std::runtime_error("derivative check: Ipopt did not initialize");
  Ipopt::SmartPtr<GaitTNLP> nlp = new GaitTNLP(problem, x);
  app->OptimizeTNLP(nlp);
  app = nullptr;  // closes the output file
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(path);
  const std::string out = text.str();
  if (report) *report = out;
  if (out.find("No errors detected by derivative checker") != std::string::npos) return 0;
  const std::string key = "Derivative checker detected ";
  const std::size_t at = out.find(key);
  if (at == std::string::npos)
    throw std::runtime_error("derivative check: Ipopt printed no checker summary");
  return std::stoi(out.substr(at + key.size()));
}

SolveResult solve(const GaitProblem& problem, const StartOptions& start, std::uint64_t seed) {
  return solveFrom(problem, drawStart(problem, start, seed), problem.options().tol);
}

SolveResult refine(const GaitProblem& problem, const Eigen::VectorXd& x, const std::vector<double>& collocation) {
  if (collocation.empty() || collocation == problem.extraTimes())
    return solveFrom(problem, x, problem.options().refine_tol);
  const GaitProblem start(problem.model(), problem.trajectory(), problem.cyclic(), problem.options(), problem.task(),
                          problem.cost(), collocation);
  return solveFrom(start, x, problem.options().refine_tol);
}

}  // namespace gaitsweep::gait
