// Curation: each point's result for training, in named steps. (1) every point's candidates,
// best first; (2) continuity: a start within the cost slack that its neighbours predict
// better; (3) branches: jumps in the slope of z between neighbours, separated by a Gaussian
// mixture; (4) points off the main branch join it within the cost slack where they can;
// (5) the rest are dropped, but only if dropping them pays in cross-validated error.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "gaitsweep/learn/gmm.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/pipeline/seeding.hpp"
#include "neighbours.hpp"

namespace gaitsweep::pipeline {

namespace {

/// The best candidate as best_per_point orders them (store::betterResult).
bool better(const store::CandidateRow& a, const store::CandidateRow& b) {
  return store::betterResult(a.cost, a.kind == "refine", a.result_id, b.cost, b.kind == "refine", b.result_id);
}

double cvMse(const Dataset& d, const config::Definition& problem, const CurateOptions& o) {
  const CvPlan plan = planFolds(d, std::min(o.folds, d.size()), o.edge, o.seed);
  learn::LearnerSpec knn;
  knn.kind = "knn";
  knn.neighbors = std::min(5, std::max(1, d.size() - d.size() / plan.folds - 1));
  knn.weights = "distance";
  return crossValidate(d, problem, plan, knn).mse;
}

/// Every point's converged results (best first) and their z, in point order.
struct Candidates {
  std::vector<std::int64_t> point_id;
  std::vector<std::vector<store::CandidateRow>> rows;  //!< per point, best first
  std::vector<std::vector<Eigen::VectorXd>> z;         //!< z of each candidate
  Eigen::MatrixXd K;                                   //!< each point's (k_s, k_t)
  int size() const { return static_cast<int>(rows.size()); }
  bool withinSlack(int i, std::size_t c, double slack) const {
    return rows[i][c].cost <= rows[i].front().cost * (1.0 + slack);
  }
};

Candidates gatherCandidates(const store::Store& db, const spline::CyclicSubspace& cyclic) {
  std::map<std::int64_t, std::vector<store::CandidateRow>> by_point;
  for (store::CandidateRow& c : db.convergedResults()) by_point[c.point_id].push_back(std::move(c));
  Candidates out;
  out.K.resize(static_cast<Eigen::Index>(by_point.size()), 2);
  for (auto& [id, cands] : by_point) {
    std::sort(cands.begin(), cands.end(), better);
    out.K.row(out.size()) << cands.front().ks, cands.front().kt;
    out.point_id.push_back(id);
    out.z.emplace_back();
    for (const store::CandidateRow& c : cands)
      out.z.back().push_back(
          cyclic.toZ(Eigen::Map<const Eigen::VectorXd>(c.p.data(), static_cast<Eigen::Index>(c.p.size()))));
    out.rows.push_back(std::move(cands));
  }
  return out;
}


/// Continuity: among the starts of a point within the cost slack, the one whose z is clearly
/// closer to what its neighbours' current choices predict; a few sweeps, until none changes.
std::vector<int> chooseForContinuity(const Candidates& c, const Neighbours& nb, double slack, int nz) {
  std::vector<int> pick(c.size(), 0);
  for (int sweep = 0; sweep < 5; ++sweep) {
    bool changed = false;
    for (int i = 0; i < c.size(); ++i) {
      if (c.rows[i].size() < 2) continue;
      Eigen::VectorXd target = Eigen::VectorXd::Zero(nz);
      for (const int j : nb.of[i]) target += c.z[j][pick[j]];
      target /= nb.count;
      int best = pick[i];
      double best_d = (c.z[i][best] - target).squaredNorm();
      for (std::size_t k = 0; k < c.rows[i].size(); ++k) {
        if (!c.withinSlack(i, k, slack)) continue;
        const double dk = (c.z[i][k] - target).squaredNorm();
        if (dk < 0.5 * best_d) best = static_cast<int>(k), best_d = dk;  // a clear gain only
      }
      if (best != pick[i]) pick[i] = best, changed = true;
    }
    if (!changed) break;
  }
  return pick;
}

/// The branches and the main one.
struct Branches {
  std::vector<int> label;     //!< connected component of every point
  int components = 1;
  int main = 0;               //!< the component holding most points
  double smooth_limit = 0.0;  //!< the steepest slope between neighbours that was kept
};

/// On one branch z(k) is smooth, so the slope ‖z_i − z_j‖ / ‖k_i − k_j‖ between neighbours
/// stays within one population; a jump to another local minimum is an outlier population. A
/// Gaussian mixture on the log slopes (BIC: 1 or 2 components) finds it; edges in the steep
/// component, if it is clearly steeper, are cut, and the connected components of what remains
/// are the branches.
Branches findBranches(const Eigen::MatrixXd& Z, const Neighbours& nb, std::uint64_t seed) {
  const int n = static_cast<int>(Z.rows());
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < n; ++i)
    for (const int j : nb.linked[i]) edges.push_back({std::min(i, j), std::max(i, j)});
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  Eigen::MatrixXd logslope(static_cast<Eigen::Index>(edges.size()), 1);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto [i, j] = edges[e];
    logslope(static_cast<Eigen::Index>(e), 0) =
        std::log(std::max(1e-300, (Z.row(i) - Z.row(j)).norm() / nb.distance(i, j)));
  }
  learn::GmmOptions go;
  go.seed = seed;
  go.reg_covar = 1e-6;
  const learn::GaussianMixture gmm = learn::fitBestGmm(logslope, std::min(2, static_cast<int>(edges.size())), go);
  Branches b;
  std::vector<bool> cut(edges.size(), false);
  b.smooth_limit = std::exp(logslope.maxCoeff());
  if (gmm.components() == 2) {
    const int steep = gmm.means()(0, 0) > gmm.means()(1, 0) ? 0 : 1;
    // "Clearly": the steep population at least 3 times steeper and 3 standard deviations out.
    const double gap = gmm.means()(steep, 0) - gmm.means()(1 - steep, 0);
    const double sd = std::sqrt(gmm.covariances()[1 - steep](0, 0));
    if (gap > std::log(3.0) && gap > 3.0 * sd) {
      const std::vector<int> lab = gmm.labels(logslope);
      b.smooth_limit = 0.0;
      for (std::size_t e = 0; e < edges.size(); ++e) {
        cut[e] = lab[e] == steep;
        if (!cut[e]) b.smooth_limit = std::max(b.smooth_limit, std::exp(logslope(static_cast<Eigen::Index>(e), 0)));
      }
    }
  }
  // Labels the connected components of the uncut edges; returns the main one's size.
  const auto labelComponents = [&] {
    DisjointSets sets(n);
    for (std::size_t e = 0; e < edges.size(); ++e)
      if (!cut[e]) sets.join(edges[e].first, edges[e].second);
    std::map<int, int> component;
    b.label.resize(n);
    for (int i = 0; i < n; ++i)
      b.label[i] = component.emplace(sets.root(i), static_cast<int>(component.size())).first->second;
    b.components = static_cast<int>(component.size());
    std::vector<int> count(b.components, 0);
    for (int i = 0; i < n; ++i) ++count[b.label[i]];
    b.main = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
    return count[b.main];
  };
  // A main branch must hold most points: when the cuts shatter the grid instead (a broad
  // tail of steep edges, not a second population), the slopes are taken as one branch.
  if (2 * labelComponents() < n) {
    std::fill(cut.begin(), cut.end(), false);
    b.smooth_limit = std::exp(logslope.maxCoeff());
    labelComponents();
  }
  return b;
}

/// Each point's reason after continuity (and how many moved to another start).
std::vector<std::string> continuityReasons(const Candidates& c, const std::vector<int>& pick, int components,
                                           int& switched) {
  std::vector<std::string> reason(c.size());
  char buf[256];
  for (int i = 0; i < c.size(); ++i) {
    if (pick[i] != 0) {
      const store::CandidateRow& chosen = c.rows[i][pick[i]];
      std::snprintf(buf, sizeof buf, "continuity: result %lld (cost %+.2f %% over the best) is closer to its neighbours",
                    static_cast<long long>(chosen.result_id), 100.0 * (chosen.cost / c.rows[i].front().cost - 1.0));
      reason[i] = buf;
      ++switched;
    } else {
      reason[i] = components == 1 ? "best result; a single branch" : "best result, on the main branch";
    }
  }
  return reason;
}

/// Points off the main branch take, within the cost slack, the start that continues their
/// main-branch neighbours most smoothly (no steeper than the steepest kept slope); a switched
/// point joins the main branch, so the main branch grows inward until nothing changes.
int joinMainBranch(const Candidates& c, const Neighbours& nb, const Branches& b, double slack, std::vector<int>& pick,
                   Eigen::MatrixXd& Z, std::vector<int>& branch, std::vector<std::string>& reason) {
  int switched = 0;
  char buf[256];
  for (bool changed = b.components > 1; changed;) {
    changed = false;
    for (int i = 0; i < c.size(); ++i) {
      if (branch[i] == b.main) continue;
      Eigen::VectorXd target = Eigen::VectorXd::Zero(Z.cols());
      double spacing = 0.0;
      int on_main = 0;
      for (const int j : nb.linked[i])
        if (branch[j] == b.main) target += Z.row(j).transpose(), spacing += nb.distance(i, j), ++on_main;
      if (on_main == 0) continue;
      target /= on_main;
      spacing /= on_main;
      double best_d = b.smooth_limit * spacing;
      int alt = -1;
      for (std::size_t k = 0; k < c.rows[i].size(); ++k) {
        if (!c.withinSlack(i, k, slack)) continue;
        const double dk = (c.z[i][k] - target).norm();
        if (dk <= best_d) best_d = dk, alt = static_cast<int>(k);
      }
      if (alt < 0) continue;
      std::snprintf(buf, sizeof buf, "switched from branch %d to the main branch %d: result %lld, cost %+.2f %%",
                    b.label[i], b.main, static_cast<long long>(c.rows[i][alt].result_id),
                    100.0 * (c.rows[i][alt].cost / c.rows[i].front().cost - 1.0));
      reason[i] = buf;
      pick[i] = alt;
      Z.row(i) = c.z[i][alt].transpose();
      branch[i] = b.main;
      ++switched;
      changed = true;
    }
  }
  return switched;
}

/// The dataset rows: a point off the main branch is dropped.
std::vector<store::DatasetRow> datasetRows(const Candidates& c, const std::vector<int>& pick,
                                           const std::vector<int>& branch, int main, double slack,
                                           std::vector<std::string> reason, CurationReport& rep) {
  std::vector<store::DatasetRow> rows;
  char buf[256];
  for (int i = 0; i < c.size(); ++i) {
    store::DatasetRow d;
    d.point_id = c.point_id[i];
    d.result_id = c.rows[i][pick[i]].result_id;
    d.branch = branch[i];
    d.kept = branch[i] == main;
    if (!d.kept) {
      std::snprintf(buf, sizeof buf, "dropped: on branch %d, not the main branch %d, and no start joins it within %.0f %%",
                    branch[i], main, 100.0 * slack);
      reason[i] = buf;
      ++rep.dropped;
    }
    d.reason = reason[i];
    rep.kept += d.kept ? 1 : 0;
    rows.push_back(std::move(d));
  }
  return rows;
}

/// Stores the rows; dropping a branch must pay for itself: unless it cuts the cross-validated
/// error by a fifth, the mixture's components are taken as one curved branch and every point
/// stays. Fills the report's MSEs; returns the dataset before curation.
Dataset storeRows(store::Store& db, const config::Definition& problem, const CurateOptions& o,
                  std::vector<store::DatasetRow>& rows, CurationReport& rep, const Log& log, double now) {
  const Dataset before = loadDataset(db, problem, false);
  db.replaceDataset(rows, now);
  rep.mse_before = cvMse(before, problem, o);
  rep.mse_after = cvMse(loadDataset(db, problem, true), problem, o);
  if (rep.dropped > 0 && !(rep.mse_after < 0.8 * rep.mse_before)) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "; %d component(s) off the main branch kept: dropping them gave MSE %.3g vs %.3g",
                  rep.components - 1, rep.mse_after, rep.mse_before);
    for (store::DatasetRow& d : rows)
      if (!d.kept) d.kept = true, d.reason = "kept: " + d.reason.substr(std::strlen("dropped: "));
    rep.kept += rep.dropped;
    rep.dropped = 0;
    db.replaceDataset(rows, now);
    rep.mse_after = cvMse(loadDataset(db, problem, true), problem, o);
    if (log) log(std::string("curation") + buf);
  }
  return before;
}

/// The "curation" evaluation pair (before, after), in front of the other studies' rows.
void storeCurationRows(store::Store& db, int before, int after, const CurationReport& rep, double now) {
  std::vector<store::EvaluationRow> evals;
  for (const store::EvaluationRow& r : db.evaluations())
    if (r.study != "curation") evals.push_back(r);
  for (int k = 0; k < 2; ++k) {
    store::EvaluationRow r;
    r.study = "curation";
    r.learner = "knn";
    r.spec = k == 0 ? "before: best result per point" : "after: curated";
    r.train_samples = k == 0 ? before : after;
    r.mse = k == 0 ? rep.mse_before : rep.mse_after;
    r.optimality_loss = r.max_violation = r.max_violation_dense = r.predict_seconds = std::nan("");
    evals.insert(evals.begin() + k, r);
  }
  db.replaceEvaluations(evals, now);
}

}  // namespace

CurationReport curate(store::Store& db, const config::Definition& problem, const CurateOptions& o, const Log& log) {
  const spline::CyclicSubspace& cyclic = problem.setup->cyclic;
  const Candidates c = gatherCandidates(db, cyclic);
  CurationReport rep;
  rep.points = c.size();
  if (rep.points < 2) throw std::invalid_argument("curation needs at least 2 points with a converged result");
  const Neighbours nb = nearestNeighbours(c.K, 4);
  rep.continuity = o.continuity_when_seeded || seedingRoundsPlanned(db) == 0;
  std::vector<int> pick = rep.continuity ? chooseForContinuity(c, nb, o.cost_slack, cyclic.dimension())
                                         : std::vector<int>(static_cast<std::size_t>(c.size()), 0);
  Eigen::MatrixXd Z(rep.points, cyclic.dimension());
  for (int i = 0; i < rep.points; ++i) Z.row(i) = c.z[i][pick[i]].transpose();
  const Branches b = findBranches(Z, nb, o.seed);
  rep.components = b.components;
  std::vector<std::string> reason = continuityReasons(c, pick, b.components, rep.switched);
  std::vector<int> branch = b.label;
  rep.switched += joinMainBranch(c, nb, b, o.cost_slack, pick, Z, branch, reason);
  std::vector<store::DatasetRow> rows = datasetRows(c, pick, branch, b.main, o.cost_slack, reason, rep);
  const double now = store::now();
  const Dataset before = storeRows(db, problem, o, rows, rep, log, now);
  storeCurationRows(db, before.size(), loadDataset(db, problem, true).size(), rep, now);
  std::ostringstream s;
  s.precision(4);
  s << "curation: " << rep.points << " points" << (rep.continuity ? "" : " (seeded: no continuity step)") << ", "
    << rep.components << " branch(es); kept " << rep.kept << " ("
    << rep.switched << " moved to another start), dropped " << rep.dropped << "; kNN CV MSE in p "
    << rep.mse_before << " before, " << rep.mse_after << " after";
  rep.summary = s.str();
  if (log) log(rep.summary);
  return rep;
}

}  // namespace gaitsweep::pipeline
