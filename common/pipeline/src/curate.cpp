#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <cstring>
#include <functional>
#include <numeric>
#include <sstream>

#include <Eigen/SVD>

#include "gaitsweep/learn/gmm.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::pipeline {

namespace {

/// The best candidate as best_per_point orders them (store::betterResult).
bool better(const store::CandidateRow& a, const store::CandidateRow& b) {
  return store::betterResult(a.cost, a.kind == "refine", a.result_id, b.cost, b.kind == "refine", b.result_id);
}

double cvMse(const Dataset& d, const Problem& problem, std::uint64_t seed) {
  const CvPlan plan = planFolds(d, std::min(11, d.size()), 0.3, seed);
  learn::LearnerSpec knn;
  knn.kind = "knn";
  knn.neighbors = std::min(5, std::max(1, d.size() - d.size() / plan.folds - 1));
  knn.weights = "distance";
  return crossValidate(d, problem, plan, knn).mse;
}

}  // namespace

CurationReport curate(store::Store& db, const Problem& problem, const CurateOptions& o, const Log& log) {
  const auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  const spline::CyclicSubspace& cyclic = problem.setup->cyclic;
  std::map<std::int64_t, std::vector<store::CandidateRow>> by_point;
  for (store::CandidateRow& c : db.convergedResults()) by_point[c.point_id].push_back(std::move(c));
  CurationReport rep;
  rep.points = static_cast<int>(by_point.size());
  if (rep.points < 2) throw std::invalid_argument("curation needs at least 2 points with a converged result");

  // Each point's default choice and its z.
  std::vector<const store::CandidateRow*> chosen;
  for (auto& [id, cands] : by_point) {
    std::sort(cands.begin(), cands.end(), better);
    chosen.push_back(&cands.front());
  }
  const int n = rep.points, nz = cyclic.dimension();
  const auto zOf = [&](const store::CandidateRow& c) {
    return cyclic.toZ(Eigen::Map<const Eigen::VectorXd>(c.p.data(), static_cast<Eigen::Index>(c.p.size())));
  };
  // Continuity: among the starts of a point that cost at most cost_slack more than its best,
  // take the one whose z is closest to what its neighbours predict (leave-one-out kNN on the
  // current choices); a few sweeps, until nothing changes.
  // Every point's 4 nearest neighbours in standardized k, once (continuity and branches use them).
  Eigen::MatrixXd K(n, 2);
  {
    int r = 0;
    for (auto& [id, cands] : by_point) K.row(r++) << cands.front().ks, cands.front().kt;
  }
  learn::InputScaler ks;
  ks.fit(K);
  const int nn = std::min(4, n - 1);
  std::vector<std::vector<int>> nbrs(n);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < n; ++j)
      if (j != i) d.push_back({(ks.apply(K.row(j).transpose()) - ks.apply(K.row(i).transpose())).squaredNorm(), j});
    std::partial_sort(d.begin(), d.begin() + nn, d.end());
    for (int k = 0; k < nn; ++k) nbrs[i].push_back(d[k].second);
  }
  std::vector<std::vector<Eigen::VectorXd>> cand_z;
  for (auto& [id, cands] : by_point) {
    cand_z.emplace_back();
    for (const store::CandidateRow& c : cands) cand_z.back().push_back(zOf(c));
  }
  std::vector<int> pick(n, 0);
  {
    for (int sweep = 0; sweep < 5; ++sweep) {
      bool changed = false;
      int row = 0;
      for (auto& [id, cands] : by_point) {
        const int i = row++;
        if (cands.size() < 2) continue;
        Eigen::VectorXd target = Eigen::VectorXd::Zero(nz);
        for (const int j : nbrs[i]) target += cand_z[j][pick[j]];
        target /= nn;
        int best = pick[i];
        double best_d = (cand_z[i][best] - target).squaredNorm();
        for (std::size_t c = 0; c < cands.size(); ++c) {
          if (cands[c].cost > cands.front().cost * (1.0 + o.cost_slack)) continue;
          const double dc = (cand_z[i][c] - target).squaredNorm();
          if (dc < 0.5 * best_d) best = static_cast<int>(c), best_d = dc;  // a clear gain only
        }
        if (best != pick[i]) pick[i] = best, changed = true;
      }
      if (!changed) break;
    }
    int i = 0;
    for (auto& [id, cands] : by_point) chosen[i] = &cands[pick[i]], ++i;
  }
  Eigen::MatrixXd Z(n, nz);
  for (int i = 0; i < n; ++i) Z.row(i) = cand_z[i][pick[i]].transpose();
  // Branches. On one branch z(k) is smooth, so the slope ‖z_i − z_j‖ / ‖k_i − k_j‖ between
  // neighbours (4 nearest, standardized k) stays within one population; a jump to another
  // local minimum is an outlier population of slopes. A Gaussian mixture on the log slopes
  // (BIC: 1 or 2 components) finds it; edges in the steep component, if it is clearly steeper,
  // are cut, and the connected components of what remains are the branches.
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < n; ++i)
    for (const int j : nbrs[i]) edges.push_back({std::min(i, j), std::max(i, j)});
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const auto kdist = [&](int i, int j) {
    return std::max(1e-12, (ks.apply(K.row(i).transpose()) - ks.apply(K.row(j).transpose())).norm());
  };
  Eigen::MatrixXd logslope(static_cast<Eigen::Index>(edges.size()), 1);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto [i, j] = edges[e];
    logslope(static_cast<Eigen::Index>(e), 0) = std::log(std::max(1e-300, (Z.row(i) - Z.row(j)).norm() / kdist(i, j)));
  }
  learn::GmmOptions go;
  go.seed = o.seed;
  go.reg_covar = 1e-6;
  const learn::GaussianMixture gmm = learn::fitBestGmm(logslope, std::min(2, static_cast<int>(edges.size())), go);
  std::vector<bool> cut(edges.size(), false);
  double smooth_limit = std::exp(logslope.maxCoeff());  // the steepest kept slope
  if (gmm.components() == 2) {
    const int steep = gmm.means()(0, 0) > gmm.means()(1, 0) ? 0 : 1;
    // "Clearly": the steep population at least 3 times steeper and 3 standard deviations out.
    const double gap = gmm.means()(steep, 0) - gmm.means()(1 - steep, 0);
    const double sd = std::sqrt(gmm.covariances()[1 - steep](0, 0));
    if (gap > std::log(3.0) && gap > 3.0 * sd) {
      const std::vector<int> lab = gmm.labels(logslope);
      smooth_limit = 0.0;
      for (std::size_t e = 0; e < edges.size(); ++e) {
        cut[e] = lab[e] == steep;
        if (!cut[e]) smooth_limit = std::max(smooth_limit, std::exp(logslope(static_cast<Eigen::Index>(e), 0)));
      }
    }
  }
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
  for (std::size_t e = 0; e < edges.size(); ++e)
    if (!cut[e]) parent[root(edges[e].first)] = root(edges[e].second);
  std::map<int, int> component;
  std::vector<int> label(n);
  for (int i = 0; i < n; ++i) label[i] = component.emplace(root(i), static_cast<int>(component.size())).first->second;
  rep.components = static_cast<int>(component.size());

  // The main branch: the component holding most points (the learners need one smooth branch
  // over most of the task space); points elsewhere may move to it only within cost_slack.
  std::vector<int> count(rep.components, 0);
  for (int i = 0; i < n; ++i) ++count[label[i]];
  const int main_branch = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());

  // Points off the main branch take, within the cost slack, the start that continues their
  // main-branch neighbours most smoothly (no steeper than the steepest kept slope); a switched
  // point joins the main branch, so the main branch grows inward until nothing changes.
  std::vector<std::string> reason(n);
  std::vector<bool> dropped(n, false);
  std::vector<int> branch = label;
  char buf[256];
  {
    int row = 0;
    for (auto& [id, cands] : by_point) {
      const int i = row++;
      if (chosen[i] != &cands.front()) {
        std::snprintf(buf, sizeof buf, "continuity: result %lld (cost %+.2f %% over the best) is closer to its neighbours",
                      static_cast<long long>(chosen[i]->result_id), 100.0 * (chosen[i]->cost / cands.front().cost - 1.0));
        reason[i] = buf;
        ++rep.switched;
      } else {
        reason[i] = rep.components == 1 ? "best result; a single branch" : "best result, on the main branch";
      }
    }
  }
  for (bool changed = rep.components > 1; changed;) {
    changed = false;
    int row = 0;
    for (auto& [id, cands] : by_point) {
      const int i = row++;
      if (branch[i] == main_branch) continue;
      Eigen::VectorXd target = Eigen::VectorXd::Zero(nz);
      double spacing = 0.0;
      int on_main = 0;
      for (const int j : nbrs[i])
        if (branch[j] == main_branch) target += Z.row(j).transpose(), spacing += kdist(i, j), ++on_main;
      if (on_main == 0) continue;
      target /= on_main;
      spacing /= on_main;
      double best_d = smooth_limit * spacing;
      int alt = -1;
      for (std::size_t c = 0; c < cands.size(); ++c) {
        if (cands[c].cost > cands.front().cost * (1.0 + o.cost_slack)) continue;
        const double dc = (cand_z[i][c] - target).norm();
        if (dc <= best_d) best_d = dc, alt = static_cast<int>(c);
      }
      if (alt < 0) continue;
      std::snprintf(buf, sizeof buf, "switched from branch %d to the main branch %d: result %lld, cost %+.2f %%",
                    label[i], main_branch, static_cast<long long>(cands[alt].result_id),
                    100.0 * (cands[alt].cost / cands.front().cost - 1.0));
      reason[i] = buf;
      chosen[i] = &cands[alt];
      Z.row(i) = cand_z[i][alt].transpose();
      branch[i] = main_branch;
      ++rep.switched;
      changed = true;
    }
  }
  std::vector<store::DatasetRow> rows;
  {
    int row = 0;
    for (auto& [id, cands] : by_point) {
      const int i = row++;
      store::DatasetRow d;
      d.point_id = id;
      d.result_id = chosen[i]->result_id;
      d.branch = branch[i];
      d.kept = branch[i] == main_branch;
      if (!d.kept) {
        std::snprintf(buf, sizeof buf, "dropped: on branch %d, not the main branch %d, and no start joins it within %.0f %%",
                      branch[i], main_branch, 100.0 * o.cost_slack);
        reason[i] = buf;
        ++rep.dropped;
      }
      d.reason = reason[i];
      rep.kept += d.kept ? 1 : 0;
      rows.push_back(std::move(d));
    }
  }
  const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const Dataset before = loadDataset(db, problem, false);
  db.replaceDataset(rows, now);
  rep.mse_before = cvMse(before, problem, o.seed);
  rep.mse_after = cvMse(loadDataset(db, problem, true), problem, o.seed);
  // Dropping a branch must pay for itself: unless it cuts the cross-validated error by a
  // fifth, the mixture's components are taken as one curved branch and every point stays.
  if (rep.dropped > 0 && !(rep.mse_after < 0.8 * rep.mse_before)) {
    std::snprintf(buf, sizeof buf, "; %d component(s) off the main branch kept: dropping them gave MSE %.3g vs %.3g",
                  rep.components - 1, rep.mse_after, rep.mse_before);
    for (store::DatasetRow& d : rows)
      if (!d.kept) d.kept = true, d.reason = "kept: " + d.reason.substr(std::strlen("dropped: "));
    rep.kept += rep.dropped;
    rep.dropped = 0;
    db.replaceDataset(rows, now);
    rep.mse_after = cvMse(loadDataset(db, problem, true), problem, o.seed);
    say(std::string("curation") + buf);
  }
  const Dataset after = loadDataset(db, problem, true);
  std::vector<store::EvaluationRow> evals;
  for (const store::EvaluationRow& r : db.evaluations())
    if (r.study != "curation") evals.push_back(r);
  for (int k = 0; k < 2; ++k) {
    store::EvaluationRow r;
    r.study = "curation";
    r.learner = "knn";
    r.spec = k == 0 ? "before: best result per point" : "after: curated";
    r.train_samples = k == 0 ? before.size() : after.size();
    r.mse = k == 0 ? rep.mse_before : rep.mse_after;
    r.optimality_loss = r.max_violation = r.max_violation_dense = r.predict_seconds = std::nan("");
    evals.insert(evals.begin() + k, r);
  }
  db.replaceEvaluations(evals, now);
  std::ostringstream s;
  s.precision(4);
  s << "curation: " << rep.points << " points, " << rep.components << " branch(es); kept " << rep.kept << " ("
    << rep.switched << " moved to another start), dropped " << rep.dropped << "; kNN CV MSE in p "
    << rep.mse_before << " before, " << rep.mse_after << " after";
  rep.summary = s.str();
  say(rep.summary);
  return rep;
}

}  // namespace gaitsweep::pipeline
