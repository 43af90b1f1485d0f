#include <algorithm>
#include <cmath>
#include <random>

#include "gaitsweep/adaptive/adaptive.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/parallel.hpp"

namespace gaitsweep::adaptive {

Eigen::Vector2d Box::unit(const Eigen::Vector2d& k) const {
  const double ws = ks_max - ks_min, wt = kt_max - kt_min;
  return {ws > 0 ? (k[0] - ks_min) / ws : 0.0, wt > 0 ? (k[1] - kt_min) / wt : 0.0};
}

Box gridBox(const config::GridOptions& grid) { return {grid.ks.min, grid.ks.max, grid.kt.min, grid.kt.max}; }

std::vector<Eigen::Vector2d> heldOutPoints(const Box& box, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng);
    out.emplace_back(box.ks_min + a * (box.ks_max - box.ks_min), box.kt_min + b * (box.kt_max - box.kt_min));
  }
  return out;
}

Assessment assess(const config::Definition& def, const std::function<Eigen::VectorXd(const Eigen::Vector2d&)>& predict,
                  const std::vector<Eigen::Vector2d>& points, int threads, const std::function<void()>& pump) {
  const config::Setup& setup = *def.setup;
  const config::Config& c = def.config;
  Assessment a;
  a.points.resize(points.size());
  // In chunks, so that `pump` runs between them (the chunks do not change the numbers).
  const int n = static_cast<int>(points.size());
  const int chunk = std::max(1, 4 * learn::threadCount(threads));
  for (int first = 0; first < n; first += chunk) {
    const int count = std::min(chunk, n - first);
    learn::parallelFor(count, threads, [&](int j) {
      const int i = first + j;
      const Eigen::Vector2d& k = points[static_cast<std::size_t>(i)];
      const gait::GaitProblem nlp(setup.model, setup.trajectory, setup.cyclic, c.problem, {k[0], k[1]}, c.sweep.cost);
      const gait::Score s = gait::score(nlp, predict(k));
      PointScore& p = a.points[static_cast<std::size_t>(i)];
      p.k = k;
      p.max_violation_dense = std::isnan(s.max_violation_dense) ? INFINITY : s.max_violation_dense;
      p.worst_constraint = s.worst.worst_block;
    });
    if (pump) pump();
  }
  if (a.points.empty()) return a;
  std::vector<double> v;
  for (const PointScore& p : a.points) v.push_back(p.max_violation_dense);
  std::sort(v.begin(), v.end());
  const auto quantile = [&](double q) { return v[static_cast<std::size_t>(std::floor(q * (v.size() - 1) + 0.5))]; };
  a.max = v.back();
  a.median = quantile(0.5);
  a.p90 = quantile(0.9);
  a.feasible_share = static_cast<double>(std::count_if(v.begin(), v.end(), [&](double x) {
                       return x <= c.problem.dense_tol;
                     })) / v.size();
  return a;
}

}  // namespace gaitsweep::adaptive
