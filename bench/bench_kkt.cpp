// Google Benchmark: the condensed KKT solver (common/kkt) on the augmented system that Ipopt
// factors for the default gait NLP at (0.6 m, 0.8 s): the Lagrangian Hessian and the
// Jacobian at a seeded start, every inequality row with its slack, the slacks' barrier
// terms spread log-uniformly over 1e-6 ... 1e6 (active rows to inactive ones), as in the
// last iterations of a solve. Unknowns in Ipopt's order: x, s, y_c, y_d. Build Release; run
// on one core, e.g.
//   taskset -c 1 build/bench/gaitsweep-kkt-bench --benchmark_repetitions=5

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/kkt/condensed.hpp"
#include "gaitsweep/model/model.hpp"

namespace {

using namespace gaitsweep;

/// The augmented system as 1-based triplets (lower triangle), as Ipopt hands it to MA27.
struct Augmented {
  int n = 0;
  std::vector<int> row, col;
  std::vector<double> value;
  kkt::Triplets pattern() const { return {n, static_cast<std::int64_t>(value.size()), row.data(), col.data(), 1}; }
  void add(int i, int j, double v) {
    row.push_back(std::max(i, j) + 1);
    col.push_back(std::min(i, j) + 1);
    value.push_back(v);
  }
};

Augmented gaitSystem() {
  static const model::Model robot = model::loadModel(GAITSWEEP_SOURCE_DIR "/models/biped6.urdf");
  const spline::SplineTrajectory traj{spline::BSpline(5, 32), 6};
  const spline::CyclicSubspace cyclic{traj, {3, 4, 5, 0, 1, 2}, 3};
  const gait::GaitProblem problem{robot, traj, cyclic, gait::ProblemOptions{}, {0.6, 0.8}, gait::Cost::kVelocity};
  const Eigen::VectorXd x = gait::drawStart(problem, gait::StartOptions{}, 1);
  const int nx = problem.numVariables(), m = problem.numConstraints();
  std::vector<double> multipliers(m, 0.01);
  Eigen::VectorXd hessian;
  problem.hessian(x, 1.0, multipliers.data(), hessian);
  gait::Evaluation e;
  problem.evaluate(x, true, e);
  std::vector<int> hr, hc, jr, jc;
  problem.hessianPattern(hr, hc);
  problem.jacobianPattern(jr, jc);
  Eigen::VectorXd lower, upper;
  problem.constraintBounds(lower, upper);
  std::vector<int> index(m);  // row → y_c or y_d position; inequalities also own a slack
  int equalities = 0, inequalities = 0;
  for (int r = 0; r < m; ++r) (lower[r] == upper[r] ? equalities : inequalities) += 1;
  const int s0 = nx, yc0 = nx + inequalities, yd0 = yc0 + equalities;
  Augmented a;
  a.n = yd0 + inequalities;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-6.0, 6.0);
  for (int i = 0; i < nx; ++i) a.add(i, i, 1e-8);  // δ_x
  for (std::size_t k = 0; k < hr.size(); ++k) a.add(hr[k], hc[k], hessian[static_cast<Eigen::Index>(k)]);
  for (int r = 0, c = 0, d = 0; r < m; ++r) {
    if (lower[r] == upper[r]) {
      index[r] = yc0 + c++;
    } else {
      index[r] = yd0 + d;
      a.add(s0 + d, s0 + d, std::pow(10.0, exponent(rng)));  // Σ_s
      a.add(yd0 + d, s0 + d, -1.0);
      a.add(yd0 + d, yd0 + d, 0.0);
      ++d;
    }
  }
  for (std::size_t k = 0; k < jr.size(); ++k) a.add(index[jr[k]], jc[k], e.jacobian[static_cast<Eigen::Index>(k)]);
  return a;
}

struct Factor {
  Augmented system = gaitSystem();
  kkt::Analysis analysis = kkt::analyse(system.pattern());
  std::vector<double> a;
  std::vector<int> iw;
  Factor() {
    a.assign(static_cast<std::size_t>(analysis.doubles) + system.value.size(), 0.0);
    iw.assign(static_cast<std::size_t>(analysis.ints), 0);
  }
  kkt::FactorResult factor(const double* values) {
    return kkt::factorize(system.pattern(), values, analysis.role.data(), 1e-8,
                          {a.data(), static_cast<std::int64_t>(a.size()), iw.data(), static_cast<std::int64_t>(iw.size())});
  }
};

void BM_KktFactorize(benchmark::State& state) {
  Factor f;
  for (auto _ : state) {
    const kkt::FactorResult r = f.factor(f.system.value.data());
    benchmark::DoNotOptimize(r.negative);
  }
  state.counters["order"] = f.system.n;
  state.counters["dense"] = f.factor(f.system.value.data()).dense;
}
BENCHMARK(BM_KktFactorize)->Unit(benchmark::kMicrosecond);

void BM_KktSolve(benchmark::State& state) {
  Factor f;
  f.factor(f.system.value.data());
  std::vector<double> rhs(static_cast<std::size_t>(f.system.n), 1.0), work(rhs.size());
  for (auto _ : state) {
    std::fill(rhs.begin(), rhs.end(), 1.0);
    kkt::solve({f.a.data(), static_cast<std::int64_t>(f.a.size()), f.iw.data(), static_cast<std::int64_t>(f.iw.size())},
               rhs.data(), work.data());
    benchmark::DoNotOptimize(rhs.data());
  }
}
BENCHMARK(BM_KktSolve)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
