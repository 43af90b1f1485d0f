// Google Benchmark: inverse dynamics (double and 18-direction AD) and spline evaluation,
// the inner loop of every NLP evaluation, and the gait NLP's own evaluations per Ipopt
// iteration (values, values with gradient and Jacobian, the Lagrangian Hessian, and the
// Hessian's two steps: the differences at x, and their weighting with the multipliers that
// an iteration reusing them pays) at the default collocation. Build Release; run on one core, e.g.
//   taskset -c 1 build/bench/gaitsweep-bench --benchmark_repetitions=5

#include <random>

#include <benchmark/benchmark.h>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace {

using namespace gaitsweep;
using Vec6 = Eigen::Matrix<double, 6, 1>;

const model::Model& robot() {
  static const model::Model m = model::loadModel(GAITSWEEP_SOURCE_DIR "/models/biped6.urdf");
  return m;
}

struct States {
  static constexpr int kCount = 64;
  std::array<Vec6, kCount> q, v, a;
  States() {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < kCount; ++i)
      for (int j = 0; j < 6; ++j) {
        q[i][j] = 0.5 * u(rng) + (j % 3 == 1 ? 0.8 : 0.0);
        v[i][j] = 3.0 * u(rng);
        a[i][j] = 20.0 * u(rng);
      }
  }
};

template <typename S>
model::ContactT<S> contactFor(int phase) {
  if (phase == 0) return model::ContactT<S>::single();
  if (phase == 1) return model::ContactT<S>::leastSquares();
  return model::ContactT<S>::loadShare(S(0.4), S(0.4));
}

void BM_InverseDynamics(benchmark::State& state) {
  const model::Model& m = robot();
  model::Data d(m);
  const States x;
  const auto contact = contactFor<double>(static_cast<int>(state.range(0)));
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model::inverseDynamics(m, d, x.q[i], x.v[i], x.a[i], contact));
    i = (i + 1) % States::kCount;
  }
}
BENCHMARK(BM_InverseDynamics)->ArgName("phase")->Arg(0)->Arg(1)->Arg(2);

void BM_InverseDynamicsAD(benchmark::State& state) {
  const model::Model& m = robot();
  model::DataAD d(m);
  const States x;
  const auto contact = contactFor<model::AD18>(static_cast<int>(state.range(0)));
  std::array<Eigen::Matrix<model::AD18, 6, 1>, 3> in[States::kCount];
  for (int i = 0; i < States::kCount; ++i) model::seedAD(x.q[i], x.v[i], x.a[i], in[i][0], in[i][1], in[i][2]);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model::inverseDynamics(m, d, in[i][0], in[i][1], in[i][2], contact));
    i = (i + 1) % States::kCount;
  }
}
BENCHMARK(BM_InverseDynamicsAD)->ArgName("phase")->Arg(0)->Arg(1)->Arg(2);

void BM_SplineEvaluate(benchmark::State& state) {
  const spline::SplineTrajectory traj(spline::BSpline(5, 32), 6);
  const Eigen::VectorXd p = Eigen::VectorXd::LinSpaced(traj.numParams(), -0.5, 0.5);
  Eigen::Matrix<double, 4, 6> out;
  double t = 0.0;
  for (auto _ : state) {
    traj.evaluate(p, t, 1.0, 2, out);
    benchmark::DoNotOptimize(out.data());
    t = t < 0.99 ? t + 0.0123 : 0.0;
  }
}
BENCHMARK(BM_SplineEvaluate);

/// The default gait NLP at (0.6 m, 0.8 s), velocity cost, at a seeded start.
struct Nlp {
  spline::SplineTrajectory traj{spline::BSpline(5, 32), 6};
  spline::CyclicSubspace cyclic{traj, {3, 4, 5, 0, 1, 2}, 3};
  gait::GaitProblem problem{robot(), traj, cyclic, gait::ProblemOptions{}, {0.6, 0.8}, gait::Cost::kVelocity};
  Eigen::VectorXd x = gait::drawStart(problem, gait::StartOptions{}, 1);
  std::vector<double> multipliers = std::vector<double>(problem.numConstraints(), 0.01);
};

void BM_GaitEvaluate(benchmark::State& state) {
  const Nlp nlp;
  gait::Evaluation e;
  const bool derivatives = state.range(0) != 0;
  for (auto _ : state) {
    nlp.problem.evaluate(nlp.x, derivatives, e);
    benchmark::DoNotOptimize(e.g.data());
  }
}
BENCHMARK(BM_GaitEvaluate)->ArgName("derivatives")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// Building the problems of one task: its collocation, and the 1 ms grid of the dense check
/// (built by every solve and every polish).
void BM_GaitBuild(benchmark::State& state) {
  const Nlp nlp;
  const gait::ProblemOptions options;
  const bool dense = state.range(0) != 0;
  for (auto _ : state) {
    const gait::GaitProblem p = dense ? gait::GaitProblem(robot(), nlp.traj, nlp.cyclic, options, {0.6, 0.8},
                                                          gait::Cost::kVelocity, options.dense_dt)
                                      : gait::GaitProblem(robot(), nlp.traj, nlp.cyclic, options, {0.6, 0.8},
                                                          gait::Cost::kVelocity);
    benchmark::DoNotOptimize(p.numConstraints());
  }
}
BENCHMARK(BM_GaitBuild)->ArgName("dense")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_GaitHessian(benchmark::State& state) {
  const Nlp nlp;
  Eigen::VectorXd values;
  for (auto _ : state) {
    nlp.problem.hessian(nlp.x, 1.0, nlp.multipliers.data(), values);
    benchmark::DoNotOptimize(values.data());
  }
}
BENCHMARK(BM_GaitHessian)->Unit(benchmark::kMicrosecond);

void BM_GaitHessianParts(benchmark::State& state) {  // the differences alone (x-dependent)
  const Nlp nlp;
  gait::HessianParts parts;
  for (auto _ : state) {
    nlp.problem.hessianParts(nlp.x, parts);
    benchmark::DoNotOptimize(parts.knots.data());
  }
}
BENCHMARK(BM_GaitHessianParts)->Unit(benchmark::kMicrosecond);

void BM_GaitHessianFromParts(benchmark::State& state) {  // weighted with new multipliers
  const Nlp nlp;
  gait::HessianParts parts;
  nlp.problem.hessianParts(nlp.x, parts);
  Eigen::VectorXd values;
  for (auto _ : state) {
    nlp.problem.hessian(parts, 1.0, nlp.multipliers.data(), values);
    benchmark::DoNotOptimize(values.data());
  }
}
BENCHMARK(BM_GaitHessianFromParts)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
