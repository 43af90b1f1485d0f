// SQP trace: the polish's first method at one task point, iteration by iteration, next to
// Ipopt's polish from the same prediction. A diagnostic for convergence questions (why the
// SQP stops where it does, how far its cost lies from Ipopt's):
//   build/bench/gaitsweep-sqp-trace --model FILE --ks KS --kt KT [--stationarity S] [--cost-change C]
//       [--max-iterations N] [--no-active-set] [--realign N] [--far-change F] [--working-set]
//       [--probe N]
// Per iteration: the scaled cost, the max violation, the stationarity (scaled as Ipopt's dual
// residual), the QP steps, the Hessian's shift and augmentation relative to its scale, the step
// length and size, its first-order, predicted and actual decrease; with --working-set the
// working set's changes; with --probe N the cost and violation along step N beyond its length.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/polish/polish.hpp"
#include "guarded_main.hpp"
#include "sqp.hpp"

using namespace gaitsweep;

namespace {

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s --model FILE --ks KS --kt KT [--stationarity S] [--cost-change C] [--max-iterations N] [--no-active-set] "
               "[--realign N] [--far-change F] [--working-set] [--probe N]\n",
               argv0);
  return 2;
}

}  // namespace

int run(int argc, char** argv) {
  std::string model_path;
  // The polish's own settings unless told otherwise (its SQP solves each step once: realign 0).
  const polish::PolishOptions polish_defaults;
  double ks = -1.0, kt = -1.0, stationarity = polish_defaults.sqp_stationarity,
         cost_change = polish_defaults.sqp_cost_change, far_change = 0.0;
  int max_iterations = 12, realign = 0, probe = -1;
  bool active_set = true, trace_set = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--no-active-set") active_set = false;
    else if (a == "--working-set") trace_set = true;
    else if ((v = value()) == nullptr) return usage(argv[0]);
    else if (a == "--model") model_path = v;
    else if (a == "--ks") ks = std::atof(v);
    else if (a == "--kt") kt = std::atof(v);
    else if (a == "--stationarity") stationarity = std::atof(v);
    else if (a == "--cost-change") cost_change = std::atof(v);
    else if (a == "--max-iterations") max_iterations = std::atoi(v);
    else if (a == "--realign") realign = std::atoi(v);
    else if (a == "--far-change") far_change = std::atof(v);
    else if (a == "--probe") probe = std::atoi(v);
    else return usage(argv[0]);
  }
  if (model_path.empty() || ks < 0.0 || kt < 0.0) return usage(argv[0]);
  const learn::Predictor predictor = learn::Predictor::load(model_path);
  const config::Definition definition =
      config::fromTexts(predictor.info().config_text, predictor.info().urdf_text, "the model's config");
  const config::Setup& setup = *definition.setup;
  const gait::ProblemOptions& po = definition.config.problem;
  const Eigen::Vector2d k(ks, kt);
  const learn::SampleCollocation* sample = predictor.nearestSample(k);
  const std::vector<double> none;
  const gait::GaitProblem problem(setup.model, setup.trajectory, setup.cyclic, po, {ks, kt},
                                  gait::parseCost(predictor.info().cost), sample ? sample->times : none);
  Eigen::VectorXd x0(predictor.outputs());
  predictor.predict(k, x0);
  const std::vector<std::pair<int, int>> hint =
      sample && active_set ? gait::workingSetOf(sample->active, problem) : std::vector<std::pair<int, int>>{};

  polish::SqpOptions so = polish::polishSqpOptions(problem, stationarity, cost_change, max_iterations);
  so.max_iterations = max_iterations;
  so.realign = realign;
  if (far_change > 0.0) so.far_change = far_change;  // else the polish's own
  const polish::SqpResult r = polish::sqp(problem, x0, so, nullptr, hint);
  std::printf("k = (%.4f, %.4f), %s cost, %d hinted members\n", ks, kt, predictor.info().cost.c_str(),
              static_cast<int>(hint.size()));
  std::printf("%4s %14s %10s %10s %6s %10s %5s %6s %10s %10s %10s %10s %4s\n", "it", "cost", "violation", "stationary", "qp",
              "shift", "aug", "alpha", "|d|", "slope", "predicted", "actual", "kept");
  // A member as block@knot.row (or x<i> for a bound) and its side.
  const auto member = [&](const std::pair<int, int>& a) {
    std::string name;
    if (a.first >= problem.numConstraints()) {
      name = "x" + std::to_string(a.first - problem.numConstraints());
    } else {
      const gait::GaitProblem::RowInfo ri = problem.rowInfo(a.first);
      name = ri.block + "@" + std::to_string(ri.knot) + "." + std::to_string(ri.row_in_block);
    }
    return " " + name + (a.second > 0 ? "+" : a.second < 0 ? "-" : "=");
  };
  // The members of `of` that `other` lacks.
  const auto missing = [&](const std::vector<std::pair<int, int>>& of, const std::vector<std::pair<int, int>>& other) {
    std::string out;
    for (const auto& a : of)
      if (std::find(other.begin(), other.end(), a) == other.end()) out += member(a);
    return out;
  };
  for (std::size_t i = 0; i < r.history.size(); ++i) {
    const polish::SqpIterate& h = r.history[i];
    const double actual = i + 1 < r.history.size() ? h.cost - r.history[i + 1].cost : 0.0;
    std::printf("%4zu %14.8g %10.3g %10.3g %6d %10.3g %3.0e %6.3f %10.3g %10.3g %10.3g %10.3g %4s\n", i, h.cost,
                h.violation, h.stationarity, h.qp_steps, h.shift, h.augment, h.alpha, h.step, h.slope, h.predicted, actual,
                h.kept_hessian ? "yes" : "");
    if (trace_set) {
      const auto& before = i > 0 ? r.history[i - 1].active : hint;
      std::printf("       %zu members; added%s; dropped%s\n", h.active.size(), missing(h.active, before).c_str(),
                  missing(before, h.active).c_str());
    }
  }
  const gait::Score sqp_score = gait::score(problem, r.point.x);
  std::printf("sqp: %s after %d iterations (%d Hessians weighted), cost %.8g, max violation %.3g\n", r.reason.c_str(),
              r.iterations, r.hessians, sqp_score.cost, sqp_score.max_violation);
  if (probe >= 0) {
    // The cost and violation along iteration `probe`'s step, beyond its length.
    polish::SqpOptions a = so, b = so;
    a.max_iterations = probe;
    b.max_iterations = probe + 1;
    a.stationarity_tol = b.stationarity_tol = 0.0;
    const Eigen::VectorXd xa = polish::sqp(problem, x0, a, nullptr, hint).point.x;
    const Eigen::VectorXd d = polish::sqp(problem, x0, b, nullptr, hint).point.x - xa;
    std::printf("along step %d (|d| %.3g):\n", probe, d.lpNorm<Eigen::Infinity>());
    for (const double t : {0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0}) {
      const gait::Score sc = gait::score(problem, xa + t * d);
      std::printf("  t %4.1f cost %.8g violation %.3g (%s)\n", t, sc.cost, sc.max_violation, sc.worst.worst_block.c_str());
    }
  }
  gait::FirstRun first;  // as the polish runs Ipopt from a prediction
  first.monotone = true;
  first.mu_init = polish_defaults.mu_init;
  first.bound_push = polish_defaults.bound_push;
  first.max_iter = polish_defaults.max_iterations;
  const gait::SolveResult ip = gait::solveFrom(problem, x0, po.tol, first);
  std::printf("ipopt from the prediction: %s after %d iterations, cost %.8g (sqp %+.3f %%)\n",
              gait::statusName(ip.status), ip.iterations, ip.score.cost,
              100.0 * (sqp_score.cost - ip.score.cost) / ip.score.cost);
  const gait::SolveResult from_sqp = gait::solveFrom(problem, r.point.x, po.tol, first);
  std::printf("ipopt from the sqp's point: %s after %d iterations, cost %.8g\n", gait::statusName(from_sqp.status),
              from_sqp.iterations, from_sqp.score.cost);
  return 0;
}

int main(int argc, char** argv) { return gaitsweep::bench::guardedMain(argc, argv, run); }
