// Single-query prediction latency of every learner at 220 training samples and 178 outputs
// (the paper's grid after an 11-fold split; z of 174 plus 4 load-share parameters).
// Run in Release on one core: taskset -c 1 build/bench/gaitsweep-learn-bench

#include <cmath>
#include <memory>

#include <benchmark/benchmark.h>

#include "gaitsweep/learn/learner.hpp"
#include "synthetic_tasks.hpp"

namespace {

using gaitsweep::learn::Learner;
using gaitsweep::learn::LearnerSpec;

struct Data {
  Eigen::MatrixXd K, Z;
  Data() { gaitsweep::bench::syntheticTasks(K, Z); }
};

const Data& data() {
  static const Data d;
  return d;
}

void predictOne(benchmark::State& state, LearnerSpec spec) {
  spec.threads = 0;
  const std::unique_ptr<Learner> l = gaitsweep::learn::makeLearner(spec);
  l->fit(data().K, data().Z);
  Eigen::VectorXd out(l->outputs());
  Eigen::Vector2d k(0.4137, 0.7731);
  for (auto _ : state) {
    l->predict(k, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    k[0] = k[0] > 1.1 ? 0.05 : k[0] + 0.0123;  // move through the range
  }
  state.SetLabel(gaitsweep::learn::describe(spec));
}

LearnerSpec spec(const char* kind) {
  LearnerSpec s;
  s.kind = kind;
  return s;
}

void BM_Knn(benchmark::State& st) {
  LearnerSpec s = spec("knn");
  s.neighbors = 5;
  s.weights = "distance";
  predictOne(st, s);
}
void BM_Tree(benchmark::State& st) {
  LearnerSpec s = spec("tree");
  s.max_depth = 5;
  predictOne(st, s);
}
void BM_Poly(benchmark::State& st) {
  LearnerSpec s = spec("poly");
  s.degree = 5;
  predictOne(st, s);
}
void BM_Gpr(benchmark::State& st) {
  LearnerSpec s = spec("gpr");
  s.correlation = "absolute_exponential";
  s.nugget = 3e-2;
  s.optimize_theta = false;
  s.theta0 = 1.0;
  predictOne(st, s);
}
void BM_EpsSvr(benchmark::State& st) {
  LearnerSpec s = spec("epssvr");
  s.C = 10.0;
  s.epsilon = 0.01;
  predictOne(st, s);
}
void BM_NuSvr(benchmark::State& st) {
  LearnerSpec s = spec("nusvr");
  s.C = 10.0;
  s.nu = 0.473;
  predictOne(st, s);
}

BENCHMARK(BM_Knn);
BENCHMARK(BM_Tree);
BENCHMARK(BM_Poly);
BENCHMARK(BM_Gpr);
BENCHMARK(BM_EpsSvr);
BENCHMARK(BM_NuSvr);

}  // namespace

BENCHMARK_MAIN();
