// Prediction latency through the embeddable library (libgaitsweep_predictor.so, the one
// `cmake --install` installs): one Predictor::predict per iteration for each model file given,
// with p (the spline parameters) and without. Release, one core:
//   taskset -c 1 build/bench/gaitsweep-embed-bench MODEL... [--benchmark_repetitions=3 ...]

#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <vector>

#include <gaitsweep/predictor.hpp>

namespace {

void predictX(benchmark::State& state, const gaitsweep::learn::Predictor* model) {
  Eigen::VectorXd x(model->outputs());
  const Eigen::Vector2d k(0.537, 0.771);  // off the paper grid
  for (auto _ : state) {
    model->predict(k, x);
    benchmark::DoNotOptimize(x.data());
    benchmark::ClobberMemory();
  }
}

void predictXP(benchmark::State& state, const gaitsweep::learn::Predictor* model) {
  Eigen::VectorXd x(model->outputs()), p(model->pDim());
  const Eigen::Vector2d k(0.537, 0.771);
  for (auto _ : state) {
    model->predict(k, x, p);
    benchmark::DoNotOptimize(p.data());
    benchmark::ClobberMemory();
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::vector<gaitsweep::learn::Predictor> models;
  std::vector<std::string> names;
  for (int i = 1; i < argc; ++i) {
    try {
      models.push_back(gaitsweep::learn::Predictor::load(argv[i]));
      names.push_back(models.back().info().learner + " (" + std::to_string(models.back().info().train_samples) +
                      " samples)");
    } catch (const gaitsweep::learn::ModelFileError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
  }
  if (models.empty()) {
    std::fprintf(stderr, "usage: %s MODEL... [benchmark flags]\n", argv[0]);
    return 2;
  }
  std::printf("gaitsweep %s\n", gaitsweep::version());
  for (std::size_t i = 0; i < models.size(); ++i) {
    benchmark::RegisterBenchmark(("predict x / " + names[i]).c_str(), predictX, &models[i]);
    benchmark::RegisterBenchmark(("predict x, p / " + names[i]).c_str(), predictXP, &models[i]);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
