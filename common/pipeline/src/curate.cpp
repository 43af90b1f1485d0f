#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <cstring>
#include <sstream>

#include <Eigen/SVD>

#include "gaitsweep/learn/gmm.hpp"
#include "gaitsweep/learn/poly.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::pipeline {

namespace {

/// The best candidate as best_per_point orders them: refined first, then lowest cost.
bool better(const store::CandidateRow& a, const store::CandidateRow& b) {
  const bool ra = a.kind == "refine", rb = b.kind == "refine";
  if (ra != rb) return ra;
  if (a.cost != b.cost) return a.cost < b.cost;
  return a.result_id < b.result_id;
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
  std::vector<std::vector<Eigen::VectorXd>> cand_z;
  for (auto& [id, cands] : by_point) {
    cand_z.emplace_back();
    for (const store::CandidateRow& c : cands) cand_z.back().push_back(zOf(c));
  }
  std::vector<int> pick(n, 0);
  {
    Eigen::MatrixXd Kall(n, 2);
    int r = 0;
    for (auto& [id, cands] : by_point) Kall.row(r++) << cands.front().ks, cands.front().kt;
    learn::InputScaler sc;
    sc.fit(Kall);
    const int nn = std::min(4, n - 1);
    for (int sweep = 0; sweep < 5; ++sweep) {
      bool changed = false;
      int row = 0;
      for (auto& [id, cands] : by_point) {
        const int i = row++;
        if (cands.size() < 2) continue;
        std::vector<std::pair<double, int>> d;
        const Eigen::Vector2d ki = sc.apply(Kall.row(i).transpose());
        for (int j = 0; j < n; ++j)
          if (j != i) d.push_back({(sc.apply(Kall.row(j).transpose()) - ki).squaredNorm(), j});
        std::partial_sort(d.begin(), d.begin() + nn, d.end());
        Eigen::VectorXd target = Eigen::VectorXd::Zero(nz);
        for (int k = 0; k < nn; ++k) target += cand_z[d[k].second][pick[d[k].second]];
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
  Eigen::MatrixXd K(n, 2), Z(n, nz);
  Eigen::MatrixXd C(n, 1);
  for (int i = 0; i < n; ++i) {
    K.row(i) << chosen[i]->ks, chosen[i]->kt;
    Z.row(i) = zOf(*chosen[i]).transpose();
    C(i, 0) = chosen[i]->cost;
  }
  // Residuals of z (and of the cost) from a smooth fit over k: neighbouring points on one
  // branch share a smooth z(k); another branch shows up as a systematic offset.
  learn::PolyLearner smooth(std::min(3, std::max(1, n / 6)), 1e-3), smooth_cost(std::min(2, std::max(1, n / 6)), 1e-3);
  smooth.fit(K, Z);
  smooth_cost.fit(K, C);
  const Eigen::MatrixXd R = Z - smooth.predict(K);
  const Eigen::RowVectorXd rmean = R.colwise().mean();
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(R.rowwise() - rmean, Eigen::ComputeThinV);
  const int modes = std::max(1, std::min<int>({o.residual_modes, static_cast<int>(svd.singularValues().size()), n - 1}));
  const Eigen::MatrixXd V = svd.matrixV().leftCols(modes);
  Eigen::VectorXd scale = ((R.rowwise() - rmean) * V).colwise().norm().transpose() / std::sqrt(static_cast<double>(n));
  for (Eigen::Index i = 0; i < scale.size(); ++i)
    if (!(scale[i] > 0.0)) scale[i] = 1.0;
  const auto features = [&](const Eigen::MatrixXd& Zr, const Eigen::MatrixXd& Kr) {
    return Eigen::MatrixXd((((Zr - smooth.predict(Kr)).rowwise() - rmean) * V).array().rowwise() /
                           scale.transpose().array());
  };
  const Eigen::MatrixXd F = features(Z, K);
  learn::GmmOptions go;
  go.seed = o.seed;
  go.reg_covar = 1e-4;
  const int max_k = std::max(1, std::min(o.max_components, n / (2 * (modes + 1))));
  const learn::GaussianMixture gmm = learn::fitBestGmm(F, max_k, go);
  rep.components = gmm.components();
  const std::vector<int> label = gmm.labels(F);

  // The main branch: the lowest cost relative to the smooth cost fit.
  std::vector<double> rel(rep.components, 0.0);
  std::vector<int> count(rep.components, 0);
  const Eigen::MatrixXd cfit = smooth_cost.predict(K);
  for (int i = 0; i < n; ++i) {
    rel[label[i]] += C(i, 0) / std::max(1e-12, std::abs(cfit(i, 0))) - 1.0;
    ++count[label[i]];
  }
  int main_branch = 0;
  for (int c = 0; c < rep.components; ++c) {
    rel[c] /= std::max(1, count[c]);
    if (count[c] > 0 && (count[main_branch] == 0 || rel[c] < rel[main_branch])) main_branch = c;
  }

  std::vector<store::DatasetRow> rows;
  char buf[256];
  int i = 0;
  for (auto& [id, cands] : by_point) {
    store::DatasetRow d;
    d.point_id = id;
    d.result_id = chosen[i]->result_id;
    d.branch = label[i];
    d.kept = true;
    const bool moved = chosen[i] != &cands.front();
    if (moved) {
      std::snprintf(buf, sizeof buf, "continuity: result %lld (cost %+.2f %% over the best) is closer to its neighbours",
                    static_cast<long long>(chosen[i]->result_id), 100.0 * (chosen[i]->cost / cands.front().cost - 1.0));
      ++rep.switched;
    }
    if (rep.components == 1) {
      d.reason = moved ? buf : "best result; BIC finds a single branch";
    } else if (label[i] == main_branch) {
      d.reason = moved ? buf : "best result, on the main branch";
    } else {
      // Another start of this point on the main branch, within the cost slack?
      const store::CandidateRow* alt = nullptr;
      for (const store::CandidateRow& c : cands) {
        if (&c == &cands.front() || c.cost > cands.front().cost * (1.0 + o.cost_slack)) continue;
        Eigen::MatrixXd zc = zOf(c).transpose(), kc(1, 2);
        kc << c.ks, c.kt;
        if (gmm.labels(features(zc, kc))[0] == main_branch && (!alt || better(c, *alt))) alt = &c;
      }
      if (alt) {
        std::snprintf(buf, sizeof buf, "switched from branch %d to the main branch %d: result %lld, cost %+.2f %%",
                      label[i], main_branch, static_cast<long long>(alt->result_id),
                      100.0 * (alt->cost / cands.front().cost - 1.0));
        d.result_id = alt->result_id;
        d.branch = main_branch;
        d.reason = buf;
        ++rep.switched;
      } else {
        std::snprintf(buf, sizeof buf, "dropped: on branch %d, not the main branch %d, and no start on it within %.0f %%",
                      label[i], main_branch, 100.0 * o.cost_slack);
        d.kept = false;
        d.reason = buf;
        ++rep.dropped;
      }
    }
    rep.kept += d.kept ? 1 : 0;
    rows.push_back(std::move(d));
    ++i;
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
  s << "curation: " << rep.points << " points, " << rep.components << " branch(es) by BIC; kept " << rep.kept
    << " (" << rep.switched << " switched to the main branch), dropped " << rep.dropped << "; kNN CV MSE in p "
    << rep.mse_before << " before, " << rep.mse_after << " after";
  rep.summary = s.str();
  say(rep.summary);
  return rep;
}

}  // namespace gaitsweep::pipeline
