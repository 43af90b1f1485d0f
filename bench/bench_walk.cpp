// Planning a walk: 20 steps seeded at random within the model's range (|Δk_s| ≤ 0.2 m,
// |Δk_t| ≤ 0.1 s per step), each gait predicted, the switches blended (eq. 10) and the inverse
// dynamics sampled at 1 kHz, as Planner::plan does it for a step planner. Also its parts:
// the predictions alone and the blend alone, and the walk without blending. Release, one core:
//   taskset -c 1 build/bench/gaitsweep-walk-bench MODEL... [--benchmark_repetitions=3 ...]
// The figure of merit is the time per step of walk (the "per_step" counter).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "gaitsweep/plan/planner.hpp"

namespace {

using gaitsweep::gait::Task;

std::vector<Task> randomWalk(const gaitsweep::learn::ModelInfo& info, int steps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Task> walk;
  Task t{0.5 * (info.ks_min + info.ks_max), 0.5 * (info.kt_min + info.kt_max)};
  for (int n = 0; n < steps; ++n) {
    walk.push_back(t);
    t.ks_m = std::clamp(t.ks_m + 0.2 * unit(rng), info.ks_min, info.ks_max);
    t.kt_s = std::clamp(t.kt_s + 0.1 * unit(rng), info.kt_min, info.kt_max);
  }
  return walk;
}

struct Case {
  std::unique_ptr<gaitsweep::learn::Predictor> predictor;
  std::vector<Task> walk;
};

void perStep(benchmark::State& state, int steps) {
  state.counters["per_step"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
}

void planWalk(benchmark::State& state, const Case* c, bool blend) {
  gaitsweep::plan::Planner planner(*c->predictor, {0.001, blend});
  planner.reserve(static_cast<int>(c->walk.size()), c->predictor->info().kt_max);
  for (auto _ : state) {
    const gaitsweep::plan::WalkPlan& w = planner.plan(c->walk);
    benchmark::DoNotOptimize(w.samples.data());
  }
  perStep(state, static_cast<int>(c->walk.size()));
  state.counters["samples"] = static_cast<double>(planner.walk().samples.size());
}

void predictOnly(benchmark::State& state, const Case* c) {
  gaitsweep::plan::Planner planner(*c->predictor);
  planner.reserve(static_cast<int>(c->walk.size()), c->predictor->info().kt_max);
  for (auto _ : state) {
    planner.predict(c->walk);
    benchmark::DoNotOptimize(planner.gait(0).p.data());
  }
  perStep(state, static_cast<int>(c->walk.size()));
}

void blendOnly(benchmark::State& state, const Case* c) {
  gaitsweep::plan::Planner planner(*c->predictor);
  planner.reserve(static_cast<int>(c->walk.size()), c->predictor->info().kt_max);
  planner.predict(c->walk);
  for (auto _ : state) {
    const gaitsweep::plan::WalkPlan& w = planner.blend();
    benchmark::DoNotOptimize(w.samples.data());
  }
  perStep(state, static_cast<int>(c->walk.size()));
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::vector<Case> cases;
  for (int i = 1; i < argc; ++i) {
    try {
      Case c;
      c.predictor = std::make_unique<gaitsweep::learn::Predictor>(gaitsweep::learn::Predictor::load(argv[i]));
      c.walk = randomWalk(c.predictor->info(), 20, 1);
      gaitsweep::plan::Planner check(*c.predictor);  // a model without a step layout fails here
      cases.push_back(std::move(c));
    } catch (const gaitsweep::learn::ModelFileError& e) {
      std::fprintf(stderr, "%s: %s\n", argv[i], e.what());
      return 2;
    }
  }
  if (cases.empty()) {
    std::fprintf(stderr, "usage: %s MODEL... [benchmark flags]\n", argv[0]);
    return 2;
  }
  for (const Case& c : cases) {
    const std::string name = c.predictor->info().learner + " (" + std::to_string(c.predictor->info().train_samples) +
                             " samples), 20 steps";
    benchmark::RegisterBenchmark(("plan walk / " + name).c_str(), planWalk, &c, true)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("plan walk, no blend / " + name).c_str(), planWalk, &c, false)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("predict only / " + name).c_str(), predictOnly, &c)->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("blend + inverse dynamics only / " + name).c_str(), blendOnly, &c)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
