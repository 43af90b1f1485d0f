#include "gaitsweep/polish/polish.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/global_search.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/gait/transition.hpp"
#include "sqp.hpp"

namespace gaitsweep::polish {

struct Polisher::Impl {
  const learn::Predictor& predictor;
  PolishOptions options;
  config::Definition definition;
  gait::Cost cost;
};

namespace {

using Clock = std::chrono::steady_clock;

/// The multi-start solve of a sweep point, as a sweep does it: [sweep] starts_per_point seeded
/// starts, the cheapest converged one refined (the refine wins when it converges and is not
/// dearer); when none holds the dense bound, the start that came closest is refined instead.
std::optional<gait::SolveResult> multiStart(const gait::GaitProblem& problem, const config::Config& c,
                                            const Eigen::Vector2d& k) {
  std::optional<gait::SolveResult> best, closest;
  // The task point's bits stand for the grid index a sweep would use: the same k, the same seeds.
  std::uint64_t ks_bits = 0, kt_bits = 0;
  std::memcpy(&ks_bits, &k[0], sizeof ks_bits);
  std::memcpy(&kt_bits, &k[1], sizeof kt_bits);
  const std::uint64_t point = ks_bits ^ (kt_bits * 0x9E3779B97F4A7C15ull);
  int iterations = 0;
  for (int s = 0; s < c.sweep.starts_per_point; ++s) {
    gait::SolveResult r = gait::solve(problem, c.start, gait::startSeed(c.sweep.seed, point, s));
    iterations += r.iterations;
    if (r.converged() && (!best || r.score.cost < best->score.cost)) best = std::move(r);
    else if (r.status == gait::SolveStatus::kDenseInfeasible &&
             (!closest || r.score.max_violation_dense < closest->score.max_violation_dense))
      closest = std::move(r);
  }
  const std::optional<gait::SolveResult>& from = best ? best : closest;
  if (!from) return std::nullopt;
  gait::SolveResult refined = gait::refine(problem, from->x, from->collocation);
  iterations += refined.iterations;
  std::optional<gait::SolveResult> out = best;
  if (refined.converged() && (!best || refined.score.cost <= best->score.cost)) out = std::move(refined);
  if (!out) return std::nullopt;
  out->iterations = iterations;
  return out;
}

}  // namespace

const char* methodName(PolishMethod method) {
  switch (method) {
    case PolishMethod::kAuto: return "auto";
    case PolishMethod::kSqp: return "sqp";
    case PolishMethod::kIpopt: return "ipopt";
  }
  return "auto";
}

PolishMethod parseMethod(const std::string& name) {
  if (name == "auto") return PolishMethod::kAuto;
  if (name == "sqp") return PolishMethod::kSqp;
  if (name == "ipopt") return PolishMethod::kIpopt;
  throw std::invalid_argument("polish method '" + name + "' is not one of auto, sqp, ipopt");
}

namespace {

/// auto: the SQP for both costs (measured on 200 points per cost from the seeded paper
/// libraries, README "The polish"). For the torque cost that trades a little cost for time:
/// Ipopt alone ends within 0.5 % of the full solve at 192 of them, the SQP (with Ipopt where
/// it stops) at 190, but 9.6× sooner (16.5 against 158 ms), 19× sooner than the nominal solve;
/// without its test of the cost's change it stopped early in the torque cost's flat valleys.
bool usesSqp(PolishMethod method) { return method != PolishMethod::kIpopt; }

}  // namespace

Polisher::Polisher(const learn::Predictor& predictor, PolishOptions options) {
  const learn::ModelInfo& info = predictor.info();
  auto impl = std::make_unique<Impl>(Impl{predictor, options,
                                          config::fromTexts(info.config_text, info.urdf_text, "the model's config"),
                                          gait::parseCost(info.cost)});
  impl_ = std::move(impl);
}

Polisher::~Polisher() = default;
Polisher::Polisher(Polisher&&) noexcept = default;
Polisher& Polisher::operator=(Polisher&&) noexcept = default;

const PolishOptions& Polisher::options() const { return impl_->options; }

PolishResult Polisher::polish(const Eigen::Vector2d& k) const {
  Eigen::VectorXd x(impl_->predictor.outputs());
  impl_->predictor.predict(k, x);
  return polish(k, x);
}

namespace {

/// A result at x with its score (the solver's fields left to the caller).
PolishResult resultAt(const Eigen::VectorXd& x, const gait::Score& score, const gait::GaitProblem& problem,
                      Clock::time_point t0) {
  PolishResult out;
  out.x = x;
  out.p = problem.splineParameters(x);
  out.cost = score.cost;
  out.max_violation = score.max_violation;
  out.max_violation_dense = score.max_violation_dense;
  out.worst_constraint = score.worst.worst_block;
  out.worst_constraint_t = score.worst.worst_t;
  out.polish_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

PolishResult resultOf(const gait::SolveResult& r, const gait::GaitProblem& problem, Clock::time_point t0) {
  PolishResult out = resultAt(r.x, r.score, problem, t0);
  out.success = r.converged();
  out.status = gait::statusName(r.status);
  out.polish_iterations = r.iterations;
  out.refinements = r.refinements;
  return out;
}

/// The SQP polish with the adaptive collocation rounds of every solve (each round from the
/// last one's point, multipliers and Hessian differences); nothing when the SQP stops short
/// in some round or the rounds end above the dense bound (the caller then runs Ipopt).
/// `iterations` and `reason` say what it did either way.
std::optional<PolishResult> sqpPolish(const gait::GaitProblem& problem, const Eigen::VectorXd& x0,
                                      const std::vector<std::pair<int, int>>& hint,
                                      const PolishOptions& options, Clock::time_point t0, int& iterations,
                                      std::string& reason, double& rise) {
  const gait::ProblemOptions& po = problem.options();
  const SqpOptions so =
      polishSqpOptions(problem, options.sqp_stationarity, options.sqp_cost_change, options.max_iterations);
  SqpResult r = sqp(problem, x0, so, nullptr, hint);
  iterations = r.iterations;
  reason = r.reason;
  if (!r.converged) return std::nullopt;
  // How far the cost rose from the prediction's own, on the same collocation.
  rise = r.history.size() > 1 && r.history.front().cost > 0.0 ? r.history.back().cost / r.history.front().cost - 1.0 : 0.0;
  // The dense grid only once there is a point to check (Ipopt, where the SQP stops, builds its own).
  const gait::GaitProblem dense(problem.model(), problem.trajectory(), problem.cyclic(), po, problem.task(),
                                problem.cost(), po.dense_dt);
  std::unique_ptr<gait::GaitProblem> refined;
  std::vector<double> dense_knots;  // the score's, which the next round's knots come from
  gait::Score score = gait::scoreWith(problem, dense, r.point.x, &dense_knots);
  int rounds = 0;
  for (; score.max_violation_dense > po.dense_tol && rounds < po.max_refinements; ++rounds) {
    const gait::GaitProblem& last = refined ? *refined : problem;
    std::unique_ptr<gait::GaitProblem> next = gait::refinedProblem(last, dense, dense_knots, po.dense_tol);
    if (!next) break;
    const SqpWarm warm{{r.point.x, gait::carryRows(last, *next, r.point.lambda), r.point.nu}, &last, &r.parts, r.augment,
                       r.hessian.size() > 0 ? &r.hessian : nullptr};
    r = sqp(*next, warm.point.x, so, &warm);
    iterations += r.iterations;
    reason = r.reason;
    if (!r.converged) return std::nullopt;
    refined = std::move(next);
    score = gait::scoreWith(*refined, dense, r.point.x, &dense_knots);
  }
  if (!(score.max_violation_dense <= po.dense_tol)) {
    reason = "dense_infeasible";
    return std::nullopt;
  }
  PolishResult out = resultAt(r.point.x, score, problem, t0);
  out.success = true;
  out.status = "success";
  out.method = "sqp";
  out.polish_iterations = iterations;
  out.refinements = rounds;
  return out;
}

}  // namespace

PolishResult Polisher::polish(const Eigen::Vector2d& k, const Eigen::VectorXd& x0) const {
  const Impl& m = *impl_;
  if (x0.size() != m.predictor.outputs())
    throw std::invalid_argument("polish: x has " + std::to_string(x0.size()) + " entries; the model has " +
                                std::to_string(m.predictor.outputs()));
  const auto t0 = Clock::now();
  const config::Setup& setup = *m.definition.setup;
  const gait::ProblemOptions& po = m.definition.config.problem;
  // Knots where the nearest training sample needed them: most of a polish's refinement rounds.
  const learn::SampleCollocation* sample = m.predictor.nearestSample(k);
  static const std::vector<double> kNoTimes;
  const gait::GaitProblem problem(setup.model, setup.trajectory, setup.cyclic, po, {k[0], k[1]}, m.cost,
                                  sample ? sample->times : kNoTimes);
  int sqp_iterations = 0;
  std::string sqp_reason;
  std::optional<PolishResult> quick;  // the SQP's polish, where its cost rose too far to take it at once
  if (usesSqp(m.options.method)) {
    // The first QP starts from the rows that sample's solution holds at a bound (the same rows
    // here: the same collocation); without them, from the rows the prediction nearly holds.
    const std::vector<std::pair<int, int>> hint =
        sample && m.options.sample_active_set ? gait::workingSetOf(sample->active, problem)
                                              : std::vector<std::pair<int, int>>{};
    double rise = 0.0;
    quick = sqpPolish(problem, x0, hint, m.options, t0, sqp_iterations, sqp_reason, rise);
    // A prediction's cost lies near the optimum it predicts (the median polish ends within
    // 0.2 % of it): one whose SQP ended far above it met another, dearer minimum, and Ipopt's
    // path from the prediction is tried too.
    if (quick && !(rise > m.options.sqp_cost_rise)) return *quick;
    if (quick) sqp_reason = "cost_rise";
  }
  gait::FirstRun first;
  first.monotone = true;
  first.mu_init = m.options.mu_init;
  first.bound_push = m.options.bound_push;
  first.max_iter = m.options.max_iterations;
  const double tol = m.options.tol > 0.0 ? m.options.tol : po.tol;
  gait::SolveResult r = gait::solveFrom(problem, x0, tol, first);
  r.iterations += sqp_iterations;
  int tries = 1;
  if (!r.converged() && m.options.second_try) {
    tries = 2;
    // Where the small barrier stalls (a prediction far from feasible), the solver's own start
    // from the prediction: on 200 measured points this rescued every polish that failed.
    gait::SolveResult again = gait::solveFrom(problem, x0, tol);
    again.iterations += r.iterations;
    r = std::move(again);
  }
  if (quick && (!r.converged() || quick->cost <= r.score.cost)) {
    quick->polish_iterations += r.iterations;
    quick->polish_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    quick->sqp_stop = sqp_reason;
    return *quick;
  }
  if (r.converged() || !m.options.fallback) {
    PolishResult out = resultOf(r, problem, t0);
    out.tries = tries;
    out.sqp_stop = sqp_reason;
    return out;
  }
  PolishResult full = solve(k);
  full.tries = tries;
  full.polish_iterations += r.iterations;
  full.polish_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  full.fell_back = true;
  full.sqp_stop = sqp_reason;
  return full;
}

PolishResult Polisher::solve(const Eigen::Vector2d& k, int starts) const {
  const Impl& m = *impl_;
  const auto t0 = Clock::now();
  const config::Setup& setup = *m.definition.setup;
  config::Config c = m.definition.config;
  if (starts > 0) c.sweep.starts_per_point = starts;
  const gait::GaitProblem problem(setup.model, setup.trajectory, setup.cyclic, c.problem, {k[0], k[1]}, m.cost);
  std::optional<gait::SolveResult> best = multiStart(problem, c, k);
  if (!best) {
    gait::SolveResult none;
    none.x = Eigen::VectorXd::Zero(m.predictor.outputs());
    PolishResult out = resultOf(none, problem, t0);
    out.status = "no_converged_start";
    out.cost = out.max_violation = out.max_violation_dense = std::numeric_limits<double>::infinity();
    return out;
  }
  return resultOf(*best, problem, t0);
}

PolishResult Polisher::transition(const Eigen::Vector2d& k_from, const Eigen::VectorXd& p_from,
                                  const Eigen::Vector2d& k_to, const Eigen::VectorXd& p_to,
                                  const Eigen::VectorXd& w_to) const {
  const Impl& m = *impl_;
  const auto t0 = Clock::now();
  const config::Setup& setup = *m.definition.setup;
  const gait::ProblemOptions& po = m.definition.config.problem;
  const gait::TransitionProblem transition(setup.model, setup.trajectory, po, m.cost, {k_from[0], k_from[1]}, p_from,
                                           {k_to[0], k_to[1]}, p_to);
  gait::FirstRun first;
  first.max_iter = m.options.transition_iterations;
  const gait::SolveResult r = gait::solveFrom(transition.problem(), transition.blendStart(w_to), po.tol, first);
  return resultOf(r, transition.problem(), t0);
}

}  // namespace gaitsweep::polish
