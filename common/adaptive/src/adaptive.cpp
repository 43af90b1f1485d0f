#include "gaitsweep/adaptive/adaptive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <stdexcept>

#include "gaitsweep/gait/global_search.hpp"
#include "gaitsweep/learn/gpr.hpp"
#include "gaitsweep/learn/learner.hpp"
#include "gaitsweep/learn/parallel.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::adaptive {
namespace {

/// The radical inverse of i in `base` (the Halton sequence's coordinate).
double radicalInverse(std::uint64_t i, unsigned base) {
  double f = 1.0, r = 0.0;
  while (i > 0) {
    f /= base;
    r += f * static_cast<double>(i % base);
    i /= base;
  }
  return r;
}

double unitDistance(const Box& box, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (box.unit(a) - box.unit(b)).norm();
}

learn::LearnerSpec specOf(const std::string& learner, int neighbors = 5) {
  learn::LearnerSpec s;
  s.kind = learner;
  s.neighbors = neighbors;
  s.threads = 1;  // the rounds parallelize over candidates and folds instead
  return s;
}

/// Per training row: its k-fold cross-validation error (mean squared error of the learner's
/// outputs [z, w]).
std::vector<double> cvErrors(const learn::LearnerSpec& spec, const Eigen::MatrixXd& K, const Eigen::MatrixXd& X,
                             int threads) {
  const int n = static_cast<int>(K.rows());
  const int folds = std::min(10, n);
  std::vector<double> err(static_cast<std::size_t>(n), 0.0);
  // Folds by a seeded permutation: the errors do not depend on the thread count.
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937_64(7));
  learn::parallelFor(folds, threads, [&](int f) {
    std::vector<int> train, test;
    for (int j = 0; j < n; ++j) (j % folds == f ? test : train).push_back(order[static_cast<std::size_t>(j)]);
    if (train.size() < 2) return;
    Eigen::MatrixXd Kt(static_cast<Eigen::Index>(train.size()), 2), Xt(static_cast<Eigen::Index>(train.size()), X.cols());
    for (std::size_t r = 0; r < train.size(); ++r) {
      Kt.row(static_cast<Eigen::Index>(r)) = K.row(train[r]);
      Xt.row(static_cast<Eigen::Index>(r)) = X.row(train[r]);
    }
    const std::unique_ptr<learn::Learner> l = learn::makeLearner(spec);
    l->fit(Kt, Xt);
    Eigen::VectorXd out(X.cols());
    for (const int i : test) {
      l->predict(Eigen::Vector2d(K(i, 0), K(i, 1)), out);
      err[static_cast<std::size_t>(i)] = (out.transpose() - X.row(i)).squaredNorm() / static_cast<double>(X.cols());
    }
  });
  return err;
}

}  // namespace

std::vector<Eigen::Vector2d> candidates(const Box& box, int n, std::uint64_t seed, int round) {
  std::mt19937_64 rng(seed * 1000003ull + static_cast<std::uint64_t>(round));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double sa = u(rng), sb = u(rng), se = u(rng);
  const auto at = [&](double a, double b) {
    return Eigen::Vector2d(box.ks_min + a * (box.ks_max - box.ks_min), box.kt_min + b * (box.kt_max - box.kt_min));
  };
  // A quarter on the box's edges (where the held-out violations peak: a model has data on
  // one side only), by a shifted van der Corput sequence along the perimeter; the rest inside.
  const int on_edges = n / 4;
  std::vector<Eigen::Vector2d> out;
  for (int i = 1; i <= n - on_edges; ++i)
    out.push_back(at(std::fmod(radicalInverse(static_cast<std::uint64_t>(i), 2) + sa, 1.0),
                     std::fmod(radicalInverse(static_cast<std::uint64_t>(i), 3) + sb, 1.0)));
  for (int i = 1; i <= on_edges; ++i) {
    const double t = 4.0 * std::fmod(radicalInverse(static_cast<std::uint64_t>(i), 2) + se, 1.0);
    const int edge = std::min(3, static_cast<int>(t));
    const double f = t - edge;
    out.push_back(edge == 0 ? at(f, 0.0) : edge == 1 ? at(1.0, f) : edge == 2 ? at(1.0 - f, 1.0) : at(0.0, 1.0 - f));
  }
  return out;
}

double spacing(const config::Config& config, int points_after) {
  if (config.sweep.adaptive.min_spacing > 0.0) return config.sweep.adaptive.min_spacing;
  const int ns = config.grid.ks.points, nt = config.grid.kt.points;
  const double hs = ns > 1 ? 1.0 / (ns - 1) : 1.0, ht = nt > 1 ? 1.0 / (nt - 1) : 1.0;
  // A quarter of the spacing of a uniform design of that many points in the unit square, at
  // which the rounds may sample a hard region; never wider than half the grid's finer step.
  // (Half the spacing kept the velocity cost's rounds away from its hardest region, quick
  // steps, where the held-out maxima lay within 0.03 of a point: 0.333-0.364 at 121 points
  // against 0.235.)
  return std::min(0.5 * std::min(hs, ht), 0.25 / std::sqrt(std::max(1, points_after)));
}

std::vector<int> pickSpaced(const std::vector<double>& score, const std::vector<Eigen::Vector2d>& cands,
                            const std::vector<Eigen::Vector2d>& existing, const Box& box, double min_spacing, int n) {
  std::vector<int> order(cands.size());
  std::iota(order.begin(), order.end(), 0);
  // NaN scores (a prediction that could not be scored) rank first: the model is worst there.
  const auto key = [&](int i) { return std::isnan(score[static_cast<std::size_t>(i)]) ? INFINITY : score[static_cast<std::size_t>(i)]; };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) > key(b); });
  std::vector<int> picked;
  std::vector<Eigen::Vector2d> taken = existing;
  for (const int i : order) {
    if (static_cast<int>(picked.size()) >= n) break;
    const Eigen::Vector2d& c = cands[static_cast<std::size_t>(i)];
    const bool clear = std::all_of(taken.begin(), taken.end(), [&](const Eigen::Vector2d& e) {
      return unitDistance(box, c, e) >= min_spacing;
    });
    if (!clear) continue;
    picked.push_back(i);
    taken.push_back(c);
  }
  return picked;
}

std::vector<double> criterionScores(const std::string& criterion, const std::string& learner, const Eigen::MatrixXd& K,
                                    const Eigen::MatrixXd& X, const std::vector<Eigen::Vector2d>& cands, const std::vector<double>& violation,
                                    const Box& box, int threads, const learn::Learner* fitted, int neighbors) {
  std::vector<double> s(cands.size(), 0.0);
  if (criterion == "violation") return violation;
  if (criterion == "violation_distance") {
    // The violation times the distance to the nearest point: a new point mends a model that
    // answers with its neighbours' optima (kNN, a tree) about as far around it as that
    // distance, so a moderate violation in a hole outranks a high one beside a point that has
    // not mended it (where the rows bind, the violation stays high however fine the points).
    const int n = static_cast<int>(K.rows());
    for (std::size_t i = 0; i < cands.size(); ++i) {
      double nearest = INFINITY;
      for (int j = 0; j < n; ++j)
        nearest = std::min(nearest, unitDistance(box, cands[i], Eigen::Vector2d(K(j, 0), K(j, 1))));
      s[i] = std::isnan(violation[i]) ? violation[i] : violation[i] * nearest;
    }
    return s;
  }
  if (criterion == "variance") {
    // The round's own GPR when it is one (variance needs learner = "gpr"), else one fitted here.
    std::unique_ptr<learn::GprLearner> own;
    const auto* gpr = dynamic_cast<const learn::GprLearner*>(fitted);
    if (!gpr) {
      own = std::make_unique<learn::GprLearner>(learn::gprOptions(specOf("gpr")));
      own->fit(K, X);
      gpr = own.get();
    }
    for (std::size_t i = 0; i < cands.size(); ++i) s[i] = gpr->variance(cands[i]).sum();
    return s;
  }
  if (criterion == "cv_error") {
    // The cross-validation error of the nearest training points, weighted by inverse squared
    // distance, times the distance to the nearest one: large where the model errs and no
    // point is near yet.
    const std::vector<double> err = cvErrors(specOf(learner, neighbors), K, X, threads);
    const int n = static_cast<int>(K.rows());
    for (std::size_t i = 0; i < cands.size(); ++i) {
      std::vector<std::pair<double, int>> d;
      for (int j = 0; j < n; ++j) d.emplace_back(unitDistance(box, cands[i], Eigen::Vector2d(K(j, 0), K(j, 1))), j);
      const int m = std::min(4, n);
      std::partial_sort(d.begin(), d.begin() + m, d.end());
      double num = 0.0, den = 0.0;
      for (int q = 0; q < m; ++q) {
        const double w = 1.0 / std::max(1e-12, d[static_cast<std::size_t>(q)].first * d[static_cast<std::size_t>(q)].first);
        num += w * err[static_cast<std::size_t>(d[static_cast<std::size_t>(q)].second)];
        den += w;
      }
      s[i] = (num / den) * d.front().first;
    }
    return s;
  }
  throw std::invalid_argument("[sweep.adaptive] criterion = \"" + criterion + "\": allowed: variance, cv_error, violation, violation_distance");
}

RoundOutcome planNextRound(store::Store& db, const config::Config& config, const RoundOptions& o) {
  const config::AdaptiveOptions& a = config.sweep.adaptive;
  const std::optional<store::SweepInfo> sweep = db.sweep();
  if (!sweep) throw std::invalid_argument("adaptive sampling: the database holds no sweep");
  const std::vector<store::AdaptiveRoundRow> rows = db.adaptiveRounds();
  const std::vector<store::PointRow> planned = db.points();
  int rounds_done = 0;
  for (const store::AdaptiveRoundRow& r : rows)
    if (r.points > 0) rounds_done = std::max(rounds_done, r.round);
  const int round = rounds_done + 1;
  const int total = static_cast<int>(planned.size());
  const int room = a.budget_points > 0 ? a.budget_points - total : a.points_per_round;
  RoundOutcome out;
  store::AdaptiveRoundRow& row = out.row;
  row.round = round;
  row.criterion = a.criterion;
  // The learner as the rounds fit it (kNN's n when it is not its default).
  row.learner = a.learner == "knn" && a.neighbors != learn::LearnerSpec().neighbors
                    ? "knn n=" + std::to_string(a.neighbors)
                    : a.learner;
  const char* ended = rounds_done >= a.rounds ? "rounds" : room <= 0 ? "budget" : nullptr;
  // An ended sweep that still ends for the same reason keeps its row (no fit on every resume).
  if (ended && !rows.empty() && rows.back().round == round && rows.back().points == 0 &&
      rows.back().stop_reason == ended) {
    out.row = rows.back();
    out.recomputed = false;
    return out;
  }
  // The rounds end here: the row (no points) says why.
  const auto end = [&](const std::string& reason, const std::string& why = "") {
    row.stop_reason = reason;
    row.planned_at = store::now();
    if (o.log && !why.empty()) o.log("adaptive: the rounds end: " + why);
    db.planRound(sweep->id, row, {});
    return out;
  };
  const config::Definition def = pipeline::sweepDefinition(db);
  const Box box = gridBox(config.grid);
  pipeline::Dataset data;
  const std::unique_ptr<learn::Learner> model = learn::makeLearner(specOf(a.learner, a.neighbors));
  try {
    data = pipeline::loadDataset(db, def, false);
    row.training_points = data.size();
    model->fit(data.K, data.X);
  } catch (const std::invalid_argument& e) {  // fewer points than the learner needs
    return end("too_few_points", e.what());
  }
  if (o.pump) o.pump();
  const std::vector<Eigen::Vector2d> cands = candidates(box, a.candidates, config.sweep.seed, round);
  const Assessment held = assess(
      def,
      [&](const Eigen::Vector2d& k) {
        Eigen::VectorXd x(model->outputs());
        model->predict(k, x);
        return x;
      },
      cands, o.threads, o.pump);
  row.held_out_points = static_cast<int>(cands.size());
  row.held_out_max_violation = held.max;
  row.held_out_median_violation = held.median;
  char line[200];
  std::snprintf(line, sizeof line,
                "adaptive: %s fitted on %d points after round %d: held-out dense violation max %.3g, median %.3g",
                row.learner.c_str(), data.size(), rounds_done, held.max, held.median);
  if (o.log) o.log(line);
  if (!ended && a.target_violation > 0.0 && held.max <= a.target_violation) ended = "target";
  if (ended) return end(ended);
  std::vector<double> violation;
  for (const PointScore& p : held.points) violation.push_back(p.max_violation_dense);
  const std::vector<double> score =
      criterionScores(a.criterion, a.learner, data.K, data.X, cands, violation, box, o.threads, model.get(), a.neighbors);
  std::vector<Eigen::Vector2d> existing;
  for (const store::PointRow& p : planned) existing.emplace_back(p.ks, p.kt);
  const int take = std::min(a.points_per_round, room);
  const std::vector<int> pick = pickSpaced(score, cands, existing, box, spacing(config, total + take), take);
  if (pick.empty()) return end("no_candidate");
  std::vector<store::PlannedPoint> points;
  for (std::size_t j = 0; j < pick.size(); ++j) {
    const Eigen::Vector2d& k = cands[static_cast<std::size_t>(pick[j])];
    out.points.push_back(k);
    const auto idx = static_cast<std::uint64_t>(total) + j;  // Store::planRound's indexes
    points.push_back({k[0], k[1], gait::pointSeeds(config.sweep.seed, idx, config.sweep.starts_per_point)});
  }
  row.points = static_cast<int>(points.size());
  row.planned_at = store::now();  // when it was decided (after the fit and the scores)
  const int first = db.planRound(sweep->id, row, points);
  if (first != total) throw std::logic_error("adaptive: point indexes are not contiguous");
  return out;
}

}  // namespace gaitsweep::adaptive
