// SVR training: our SMO (dense kernel matrix, outputs warm-started in chains) against libsvm
// 3.24 (Debian's), side by side on the same data, one thread, every output of one fit.
//
//   taskset -c 1 build/bench/gaitsweep-svr-fit-bench                       (synthetic 220 x 178)
//   GAITSWEEP_BENCH_DB=sweep.db taskset -c 1 build/bench/gaitsweep-svr-fit-bench  (a sweep's data)
//
// The settings are the slowest of `evaluate`'s grid (ε-SVR C = 100, ε = 0.01; ν-SVR C = 10,
// ν = 0.75) and a cheap one.

#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <libsvm/svm.h>

#include "gaitsweep/learn/svr.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/store/store.hpp"
#include "synthetic_tasks.hpp"

namespace {

using gaitsweep::learn::SvrKernel;
using gaitsweep::learn::SvrLearner;
using gaitsweep::learn::SvrOptions;
using gaitsweep::learn::SvrType;

struct Data {
  Eigen::MatrixXd K, Z;
  std::string source;
  Data() {
    if (const char* db = std::getenv("GAITSWEEP_BENCH_DB")) {
      const gaitsweep::store::Store store(db, gaitsweep::store::Access::kRead);
      const gaitsweep::pipeline::Dataset d =
          gaitsweep::pipeline::loadDataset(store, gaitsweep::pipeline::sweepDefinition(store));
      K = d.K;
      Z = d.X;
      source = db;
      return;
    }
    gaitsweep::bench::syntheticTasks(K, Z);
    source = "synthetic";
  }
};

const Data& data() {
  static const Data d;
  return d;
}

SvrOptions options(SvrType type, double C, double eps_or_nu) {
  SvrOptions o;
  o.type = type;
  o.kernel = SvrKernel::kRbf;
  o.C = C;
  (type == SvrType::kEpsilon ? o.epsilon : o.nu) = eps_or_nu;
  o.gamma = 0.5;
  o.threads = 1;
  return o;
}

void quiet(const char*) {}

/// What SvrLearner did before it had its own solver: standardize, one svm_train per output.
void fitLibsvm(const SvrOptions& o, const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  const int n = static_cast<int>(K.rows());
  const Eigen::RowVector2d mean = K.colwise().mean();
  const Eigen::RowVector2d scale = ((K.rowwise() - mean).array().square().colwise().sum() / n).sqrt();
  std::vector<svm_node> nodes(3 * n);
  std::vector<svm_node*> rows(n);
  for (int i = 0; i < n; ++i) {
    nodes[3 * i] = {1, (K(i, 0) - mean[0]) / scale[0]};
    nodes[3 * i + 1] = {2, (K(i, 1) - mean[1]) / scale[1]};
    nodes[3 * i + 2] = {-1, 0.0};
    rows[i] = &nodes[3 * i];
  }
  svm_parameter p{};
  p.svm_type = o.type == SvrType::kEpsilon ? EPSILON_SVR : NU_SVR;
  p.kernel_type = RBF;
  p.gamma = o.gamma;
  p.cache_size = 100;
  p.eps = o.tolerance;
  p.C = o.C;
  p.nu = o.nu;
  p.p = o.epsilon;
  p.shrinking = 1;
  svm_set_print_string_function(&quiet);
  std::vector<double> y(n);
  svm_problem prob{n, y.data(), rows.data()};
  for (int j = 0; j < Z.cols(); ++j) {
    const double m = Z.col(j).mean();
    const double s = std::sqrt((Z.col(j).array() - m).square().mean());
    for (int i = 0; i < n; ++i) y[i] = (Z(i, j) - m) / (s > 0.0 ? s : 1.0);
    svm_model* model = svm_train(&prob, &p);
    benchmark::DoNotOptimize(model->rho[0]);
    svm_free_and_destroy_model(&model);
  }
}

void BM_Smo(benchmark::State& state, SvrOptions o) {
  for (auto _ : state) {
    SvrLearner svr(o);
    svr.fit(data().K, data().Z);
    benchmark::DoNotOptimize(svr.supportVectors());
  }
  state.SetLabel(data().source);
}

void BM_Libsvm(benchmark::State& state, SvrOptions o) {
  for (auto _ : state) fitLibsvm(o, data().K, data().Z);
  state.SetLabel(data().source);
}

BENCHMARK_CAPTURE(BM_Smo, eps_C100_e0_01, options(SvrType::kEpsilon, 100.0, 0.01))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Libsvm, eps_C100_e0_01, options(SvrType::kEpsilon, 100.0, 0.01))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Smo, nu_C10_nu0_75, options(SvrType::kNu, 10.0, 0.75))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Libsvm, nu_C10_nu0_75, options(SvrType::kNu, 10.0, 0.75))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Smo, eps_C1_e0_1, options(SvrType::kEpsilon, 1.0, 0.1))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Libsvm, eps_C1_e0_1, options(SvrType::kEpsilon, 1.0, 0.1))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
