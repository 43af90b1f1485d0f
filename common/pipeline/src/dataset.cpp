#include <stdexcept>
#include <unordered_map>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::pipeline {

config::Definition sweepDefinition(const store::Store& db) {
  const std::optional<store::SweepInfo> sweep = db.sweep();
  if (!sweep) throw std::invalid_argument("the database holds no sweep; run a sweep first");
  if (sweep->urdf_text.empty())
    throw std::invalid_argument("the database's sweep has no robot recorded (made before schema version 2); "
                                "open it once with `gaitsweep coordinator` or `run` to record it");
  return config::fromTexts(sweep->config_text, sweep->urdf_text, "the database's config");
}

Dataset Dataset::subset(const std::vector<int>& rows) const {
  Dataset d;
  const auto n = static_cast<Eigen::Index>(rows.size());
  d.K.resize(n, K.cols());
  d.X.resize(n, X.cols());
  d.P.resize(n, P.cols());
  d.cost.resize(n);
  d.nz = nz;
  d.nw = nw;
  for (Eigen::Index i = 0; i < n; ++i) {
    const int r = rows[static_cast<std::size_t>(i)];
    d.K.row(i) = K.row(r);
    d.X.row(i) = X.row(r);
    d.P.row(i) = P.row(r);
    d.cost[i] = cost[r];
    d.point_id.push_back(point_id[r]);
    d.result_id.push_back(result_id[r]);
    if (round.size() == static_cast<std::size_t>(size())) d.round.push_back(round[r]);
    if (collocation.size() == static_cast<std::size_t>(size())) d.collocation.push_back(collocation[r]);
  }
  return d;
}

namespace {

template <class Row>
Dataset fromRows(const std::vector<Row>& rows, const config::Definition& problem) {
  const spline::CyclicSubspace& cyclic = problem.setup->cyclic;
  const int np = cyclic.P().rows(), nz = cyclic.dimension();
  const int nw = rows.empty() ? 0 : static_cast<int>(rows.front().w.size());
  Dataset d;
  d.nz = nz;
  d.nw = nw;
  const auto n = static_cast<Eigen::Index>(rows.size());
  d.K.resize(n, 2);
  d.X.resize(n, nz + nw);
  d.P.resize(n, np);
  d.cost.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Row& r = rows[static_cast<std::size_t>(i)];
    if (static_cast<int>(r.p.size()) != np || static_cast<int>(r.w.size()) != nw)
      throw std::invalid_argument("result " + std::to_string(r.result_id) + " has " + std::to_string(r.p.size()) +
                                  " spline parameters and " + std::to_string(r.w.size()) +
                                  " distribution parameters; the sweep's layout has " + std::to_string(np) +
                                  " and " + std::to_string(nw));
    const Eigen::Map<const Eigen::VectorXd> p(r.p.data(), np);
    d.K.row(i) << r.ks, r.kt;
    d.P.row(i) = p.transpose();
    d.X.row(i).head(nz) = cyclic.toZ(p).transpose();
    for (int j = 0; j < nw; ++j) d.X(i, nz + j) = r.w[static_cast<std::size_t>(j)];
    d.cost[i] = r.cost;
    d.point_id.push_back(r.point_id);
    d.result_id.push_back(r.result_id);
    d.collocation.push_back(r.collocation);
  }
  return d;
}

}  // namespace

Dataset loadDataset(const store::Store& db, const config::Definition& problem, bool curated) {
  Dataset d;
  std::vector<store::DatasetRow> rows = curated ? db.dataset() : std::vector<store::DatasetRow>{};
  if (!rows.empty()) {
    std::vector<store::DatasetRow> kept;
    for (store::DatasetRow& r : rows)
      if (r.kept) kept.push_back(std::move(r));
    d = fromRows(kept, problem);
  } else {
    d = fromRows(db.bestPerPoint(), problem);
  }
  std::unordered_map<std::int64_t, int> round_of;
  for (const store::PointRow& p : db.points()) round_of[p.id] = p.round;
  for (const std::int64_t id : d.point_id) d.round.push_back(round_of.count(id) ? round_of[id] : 0);
  if (d.size() < 2)
    throw std::invalid_argument("the database has " + std::to_string(d.size()) +
                                " point(s) with a converged result; the learners need at least 2");
  return d;
}

TrainedModel train(const Dataset& data, const config::Definition& problem, const learn::LearnerSpec& spec, double cv_mse) {
  TrainedModel t;
  t.learner = learn::makeLearner(spec);
  t.learner->fit(data.K, data.X);
  learn::ModelInfo& info = t.info;
  info.learner = spec.kind;
  info.spec = learn::describe(spec);
  const config::Config& cfg = problem.config;
  info.layout.joints = problem.setup->trajectory.numJoints();
  info.layout.degree = cfg.spline.degree;
  info.layout.control_points = cfg.spline.control_points;
  info.layout.cyclic_orders = cfg.spline.cyclic_orders;
  info.layout.z_dim = data.nz;
  info.layout.w_dim = data.nw;
  info.layout.p_dim = static_cast<int>(data.P.cols());
  info.layout.leg_swap.assign(problem.setup->model.leg_swap.begin(), problem.setup->model.leg_swap.end());
  info.robot_hash = learn::hashHex(problem.urdf_text);
  info.problem_hash = model::problemHash(cfg.text);
  info.cost = gait::costName(problem.config.sweep.cost);
  info.ks_min = data.K.col(0).minCoeff();
  info.ks_max = data.K.col(0).maxCoeff();
  info.kt_min = data.K.col(1).minCoeff();
  info.kt_max = data.K.col(1).maxCoeff();
  info.train_samples = data.size();
  info.cv_mse = cv_mse;
  info.urdf_text = problem.urdf_text;
  info.config_text = cfg.text;
  info.created_by = "gaitsweep";
  info.step.single_support_ratio = cfg.problem.single_support_ratio;
  info.step.least_squares = cfg.problem.split == gait::Split::kLeastSquares;
  info.step.load_share_points = cfg.problem.load_share_points;
  info.step.gravity = cfg.robot.gravity;
  const config::Setup& setup = *problem.setup;
  if (data.collocation.size() == static_cast<std::size_t>(data.size()))
    for (int i = 0; i < data.size(); ++i) {
      const std::vector<double>& times = data.collocation[static_cast<std::size_t>(i)];
      // Where a polish near the sample starts its first QP: the rows its solution holds at a
      // bound, in the problem with its own collocation (about 1 ms a sample).
      const gait::GaitProblem nlp(setup.model, setup.trajectory, setup.cyclic, cfg.problem, {data.K(i, 0), data.K(i, 1)},
                                  cfg.sweep.cost, times);
      info.collocations.push_back({data.K(i, 0), data.K(i, 1), times,
                                   gait::activeConstraints(nlp, data.X.row(i).transpose())});
    }
  return t;
}

}  // namespace gaitsweep::pipeline
