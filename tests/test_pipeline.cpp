// The stages after the sweep on a synthetic database: fold plan and edge filter, exact
// cross-validation on exactly polynomial data, curation switching points back to the main
// branch, and the evaluation rows.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "test_helpers.hpp"

#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/pipeline/seeding.hpp"
#include "gaitsweep/pipeline/status.hpp"

namespace gaitsweep::pipeline {
namespace {

using gaitsweep::testing::readFile;

/// A grid (6 x 5 unless given) with 2 starts per point. Start 0 lies on the main branch z_A(k) (cubic in k),
/// start 1 on a second branch z_A + offset. In a corner (`trap`, 6 points) the second branch
/// is 3 % cheaper, so the refine starts from it and "best result" picks it; elsewhere it is
/// 10 % dearer. With `stripes`, every other k_s line (all its starts) is shifted by 0.2: steep
/// slopes between all lines, no second population of points. With `lone`, the trap is one
/// interior point (0.4, 0.79): a single point left on the other branch, which continuity re-joins.
struct Grid {
  int ks_points = 6, kt_points = 5;
  double ks_step = 0.2, kt_step = 0.145;
};
struct SyntheticSweep {
  std::string path;
  std::unique_ptr<store::Store> db;
  std::unique_ptr<config::Definition> problem;
  explicit SyntheticSweep(const std::string& name, bool branches, bool stripes = false, Grid grid = Grid(),
                          bool lone = false)
      : path((std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "-" + name)).string()) {
    for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::remove((path + suffix).c_str());
    db = std::make_unique<store::Store>(path);
    const std::string cfg = readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/configs/default.toml");
    const std::string urdf = readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/models/biped6.urdf");
    const auto sweep = db->openSweep({cfg, learn::hashHex(cfg), urdf, learn::hashHex(urdf), "velocity", "ipopt"}, 0.0);
    problem = std::make_unique<config::Definition>(sweepDefinition(*db));
    std::vector<store::PlannedPoint> points;
    for (int i = 0; i < grid.ks_points; ++i)
      for (int j = 0; j < grid.kt_points; ++j) points.push_back({grid.ks_step * i, 0.5 + grid.kt_step * j, {1, 2}});
    db->planTasks(sweep, points);
    const spline::CyclicSubspace& cyclic = problem->setup->cyclic;
    std::uint64_t lease_id = 0;
    for (;;) {
      const std::optional<store::Lease> l = db->leaseNext("w", 1.0, 100.0, ++lease_id);
      if (!l) break;
      const bool second = l->kind == store::TaskKind::kOptimize && l->seed == 2;
      const bool trap = lone ? std::abs(l->ks - 0.4) < 1e-9 && std::abs(l->kt - 0.79) < 1e-9 : l->ks > 0.5 && l->kt > 0.7;
      Eigen::VectorXd z(cyclic.dimension());
      for (int c = 0; c < z.size(); ++c)
        z[c] = 0.05 * std::sin(0.1 * c) * (1.0 + l->ks - 0.5 * l->ks * l->kt + 0.3 * l->kt * l->kt * l->kt) +
               (branches && second ? 0.2 : 0.0) +
               (stripes && static_cast<int>(std::lround(l->ks / 0.2)) % 2 == 0 ? 0.2 : 0.0);
      store::ResultRecord r;
      r.task_id = l->task_id;
      r.lease_id = l->lease_id;
      r.worker_id = "w";
      r.solver_status = "success";
      const double base = 1.0 + l->ks * l->ks / l->kt;
      r.cost = l->kind == store::TaskKind::kRefine ? base
               : second                            ? base * (branches && trap ? 1.0 : 1.1)
                                                   : base * (branches && trap ? 1.03 : 1.0);
      const Eigen::VectorXd p = cyclic.toP(z);
      r.p.assign(p.data(), p.data() + p.size());
      r.w = {0.0, 0.0, 0.0, 0.0};
      if (l->kind == store::TaskKind::kRefine) {
        // The refine of a point starts from its lowest-cost start: the trap's branch.
        if (!l->warm_p.empty()) r.p = l->warm_p;
      }
      db->recordResult(r, 2.0);
    }
  }
  /// Plans `refines` as a seeding round's tasks and solves each from its warm start at the
  /// cost `cost(lease)`.
  void seed(const std::vector<store::PlannedRefine>& refines, const std::function<double(const store::Lease&)>& cost) {
    ASSERT_EQ(db->planRefines(db->sweep()->id, refines), static_cast<int>(refines.size()));
    std::uint64_t lease_id = 500;
    while (const std::optional<store::Lease> l = db->leaseNext("w", 3.0, 100.0, ++lease_id)) {
      store::ResultRecord r;
      r.task_id = l->task_id;
      r.lease_id = l->lease_id;
      r.worker_id = "w";
      r.solver_status = "success";
      r.cost = cost(*l);
      r.p = l->warm_p;
      r.w = l->warm_w;
      db->recordResult(r, 4.0);
    }
  }
  ~SyntheticSweep() {
    db.reset();
    for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::remove((path + suffix).c_str());
  }
};

TEST(Pipeline, FoldsAreBalancedAndTheEdgeZoneIsNeverTested) {
  SyntheticSweep s("pipeline_folds.db", false);
  const Dataset d = loadDataset(*s.db, *s.problem, false);
  ASSERT_EQ(d.size(), 30);
  EXPECT_EQ(d.nz, 174);
  const CvPlan plan = planFolds(d, 5, 0.3, 7);
  std::vector<int> count(5, 0);
  for (int f : plan.fold) ++count[f];
  for (int c : count) EXPECT_EQ(c, 6);
  for (int i = 0; i < d.size(); ++i) {
    // ks in [0.3, 0.7] and kt in [0.674, 0.906] are testable: ks 0.4, 0.6 and kt 0.79.
    const bool inside = d.K(i, 0) > 0.3 && d.K(i, 0) < 0.7 && d.K(i, 1) > 0.7 && d.K(i, 1) < 0.9;
    EXPECT_EQ(plan.testable[i], inside) << d.K.row(i);
  }
  EXPECT_THROW(planFolds(d, 31, 0.3, 1), std::invalid_argument);
  EXPECT_THROW(planFolds(d, 5, 0.5, 1), std::invalid_argument);
}

TEST(Pipeline, CrossValidationIsExactForAPolynomialOfTheLearnersDegree) {
  SyntheticSweep s("pipeline_cv.db", false);
  const Dataset d = loadDataset(*s.db, *s.problem, false);
  const CvPlan plan = planFolds(d, 5, 0.0, 3);
  learn::LearnerSpec poly;
  poly.kind = "poly";
  poly.degree = 3;
  poly.alpha = 0.0;
  EXPECT_LT(crossValidate(d, *s.problem, plan, poly).mse, 1e-20);
  learn::LearnerSpec knn;
  knn.kind = "knn";
  knn.neighbors = 3;
  const CvResult r = crossValidate(d, *s.problem, plan, knn);
  EXPECT_GT(r.mse, 1e-8);
  EXPECT_EQ(r.test_samples, 30);
  EXPECT_NEAR(r.train_samples, 24.0, 1e-9);
  // Training only on every 2nd k_s line: fewer samples, larger error.
  const CvResult sparse = crossValidate(d, *s.problem, plan, knn, 0, 2);
  EXPECT_LT(sparse.train_samples, r.train_samples);
}

TEST(Pipeline, ScoredCrossValidationReportsTheMedianAndTheShareWithinDenseTol) {
  SyntheticSweep s("pipeline_cv_scored.db", false);
  const Dataset d = loadDataset(*s.db, *s.problem, false);
  const CvPlan plan = planFolds(d, 5, 0.0, 3);
  learn::LearnerSpec knn;
  knn.kind = "knn";
  knn.neighbors = 3;
  s.problem->config.problem.dense_tol = std::numeric_limits<double>::infinity();
  const CvResult all = crossValidate(d, *s.problem, plan, knn, -1, 1, true);
  EXPECT_EQ(all.dense_feasible_share, 1.0);
  EXPECT_GT(all.median_violation_dense, 0.0);  // synthetic trajectories are no gaits
  EXPECT_LE(all.median_violation_dense, all.max_violation_dense);
  // A bound between the median and the max: at least half of the points, not all of them.
  s.problem->config.problem.dense_tol = 0.5 * (all.median_violation_dense + all.max_violation_dense);
  const CvResult some = crossValidate(d, *s.problem, plan, knn, -1, 1, true);
  EXPECT_GE(some.dense_feasible_share, 0.5);
  EXPECT_LT(some.dense_feasible_share, 1.0);
  EXPECT_EQ(some.median_violation_dense, all.median_violation_dense);
}

TEST(Pipeline, CurationSwitchesTrappedPointsBackToTheMainBranch) {
  SyntheticSweep s("pipeline_curate.db", true);
  const CurationReport rep = curate(*s.db, *s.problem, CurateOptions{});
  EXPECT_EQ(rep.points, 30);
  EXPECT_EQ(rep.switched, 9);  // the 9 trapped points
  EXPECT_EQ(rep.components, 2);
  EXPECT_EQ(rep.dropped, 0);
  EXPECT_LT(rep.mse_after, 0.5 * rep.mse_before) << rep.summary;
  // Every kept result is on the main branch now: its z has no offset.
  const Dataset d = loadDataset(*s.db, *s.problem, true);
  const Dataset before = loadDataset(*s.db, *s.problem, false);
  EXPECT_EQ(d.size(), 30);
  EXPECT_LT(d.X.leftCols(d.nz).maxCoeff(), 0.15);
  EXPECT_GT(before.X.leftCols(before.nz).maxCoeff(), 0.15);
  int reasons = 0;
  for (const store::DatasetRow& r : s.db->dataset())
    reasons += r.reason.rfind("continuity", 0) == 0 || r.reason.rfind("switched", 0) == 0;
  EXPECT_EQ(reasons, rep.switched);
}

TEST(Pipeline, CurationOfASeededSweepSkipsTheContinuityStep) {
  SyntheticSweep plain("pipeline_unseeded.db", true, false, Grid(), true);
  const CurationReport without = curate(*plain.db, *plain.problem, CurateOptions{});
  const auto continuityReasons = [](const store::Store& db) {
    int n = 0;
    for (const store::DatasetRow& r : db.dataset()) n += r.reason.rfind("continuity", 0) == 0;
    return n;
  };
  ASSERT_TRUE(without.continuity);
  ASSERT_GT(continuityReasons(*plain.db), 0) << "the unseeded sweep's trap is re-joined by continuity";
  // The same sweep after a seeding round (one refine task from a neighbour's best).
  SyntheticSweep s("pipeline_seeded.db", true, false, Grid(), true);
  const std::vector<store::BestRow> best = s.db->bestPerPoint();
  s.seed({{best[0].point_id, kSeedSlots, best[1].result_id}}, [](const store::Lease&) { return 1e3; });  // dearer
  const CurationReport seeded = curate(*s.db, *s.problem, CurateOptions{});
  EXPECT_FALSE(seeded.continuity);
  EXPECT_EQ(continuityReasons(*s.db), 0);
  EXPECT_NE(seeded.summary.find("seeded: no continuity step"), std::string::npos) << seeded.summary;
  CurateOptions on;
  on.continuity_when_seeded = true;
  EXPECT_TRUE(curate(*s.db, *s.problem, on).continuity);
  EXPECT_EQ(continuityReasons(*s.db), continuityReasons(*plain.db));
}

TEST(Pipeline, CurationThatWouldShatterTheGridKeepsOneBranch) {
  // Cutting the steep edges would leave six k_s lines of five points each: no main branch
  // holds most points, so the slopes are one population and nothing is dropped.
  SyntheticSweep s("pipeline_stripes.db", false, true);
  const CurationReport rep = curate(*s.db, *s.problem, CurateOptions{});
  EXPECT_EQ(rep.points, 30);
  EXPECT_EQ(rep.components, 1) << rep.summary;
  EXPECT_EQ(rep.dropped, 0) << rep.summary;
  EXPECT_EQ(loadDataset(*s.db, *s.problem, true).size(), 30);
}

TEST(Pipeline, CurationOfAGridFinerInKsThanInKtKeepsEveryLine) {
  // 22 x 3 points, as the paper's range with every fifth k_t line: each point's nearest
  // neighbours all lie on its own k_t line, yet the lines belong to one smooth branch (and
  // were once taken as three, two of them dropped).
  SyntheticSweep s("pipeline_lines.db", false, false, {22, 3, 1.2 / 21, 0.29});
  const CurationReport rep = curate(*s.db, *s.problem, CurateOptions{});
  EXPECT_EQ(rep.points, 66);
  EXPECT_EQ(rep.components, 1) << rep.summary;
  EXPECT_EQ(rep.dropped, 0) << rep.summary;
  EXPECT_EQ(loadDataset(*s.db, *s.problem, true).size(), 66);
}

TEST(Pipeline, EvaluationStoresEveryStudyAndSelectsOneSettingPerLearner) {
  SyntheticSweep s("pipeline_eval.db", false);
  EvaluateOptions o;
  o.folds = 5;
  o.learners = {"knn", "poly"};
  o.quick = true;
  o.runtime_sizes = {30, 15};
  o.density_strides = {1, 2};
  const EvaluationReport rep = evaluate(*s.db, *s.problem, o);
  ASSERT_EQ(rep.best.size(), 2u);
  EXPECT_EQ(rep.overall.spec.kind, "poly");  // the data are a cubic polynomial in k
  EXPECT_EQ(rep.selected_by, "mse");
  for (const LearnerResult& b : rep.best) {
    EXPECT_LE(rep.overall.cv_mse, b.cv_mse);
    EXPECT_TRUE(std::isfinite(b.cv_max_violation_dense)) << b.spec.kind << ": its predictions are scored";
  }
  // By violation: the learner whose cross-validated predictions violate least.
  EvaluateOptions by_violation = o;
  by_violation.select = "violation";
  const EvaluationReport v = evaluate(*s.db, *s.problem, by_violation);
  EXPECT_EQ(v.selected_by, "violation");
  ASSERT_EQ(v.best.size(), 2u);
  const LearnerResult& least = v.best[0].cv_max_violation_dense <= v.best[1].cv_max_violation_dense ? v.best[0] : v.best[1];
  EXPECT_EQ(v.overall.spec.kind, least.spec.kind);
  EXPECT_EQ(v.overall.cv_max_violation_dense, least.cv_max_violation_dense);
  EXPECT_NE(v.best[0].cv_max_violation_dense, v.best[1].cv_max_violation_dense) << "a test that can tell them apart";
  // Each learner's own setting by violation too: every setting scored, the least violating selected.
  std::map<std::string, double> least_of, selected_of;
  for (const store::EvaluationRow& r : s.db->evaluations()) {
    if (r.study != "grid_search") continue;
    ASSERT_TRUE(std::isfinite(r.max_violation_dense)) << r.spec;
    least_of[r.learner] = least_of.count(r.learner) ? std::min(least_of[r.learner], r.max_violation_dense) : r.max_violation_dense;
    if (r.selected) selected_of[r.learner] = r.max_violation_dense;
  }
  ASSERT_EQ(selected_of.size(), 2u);
  for (const auto& [learner, least] : least_of) EXPECT_EQ(selected_of[learner], least) << learner;
  by_violation.select = "luck";
  EXPECT_THROW(evaluate(*s.db, *s.problem, by_violation), std::invalid_argument);
  // The rows stored last are the MSE run's again (later checks read them).
  evaluate(*s.db, *s.problem, o);
  std::map<std::string, int> studies, selected;
  for (const store::EvaluationRow& r : s.db->evaluations()) {
    ++studies[r.study];
    selected[r.learner] += r.selected;
    if (r.study == "runtime") {
      EXPECT_GT(r.predict_seconds, 0.0);
    }
    if (r.study == "density") {
      EXPECT_TRUE(r.axis == "ks" || r.axis == "kt");
      EXPECT_TRUE(std::isfinite(r.optimality_loss));
    }
  }
  EXPECT_EQ(studies["grid_search"], 6);  // quick grids: knn n = 1, 5 x 2 weightings; poly degree 3, 5
  EXPECT_EQ(studies["cross_validation"], 2);
  EXPECT_EQ(studies["runtime"], 4);
  EXPECT_EQ(studies["density"], 8);
  EXPECT_EQ(selected["knn"], 1);
  EXPECT_EQ(selected["poly"], 1);
  // The selected learner, trained on everything, is a loadable model.
  const TrainedModel t = train(loadDataset(*s.db, *s.problem), *s.problem, rep.overall.spec, rep.overall.cv_mse);
  const learn::Predictor p = learn::Predictor::fromBytes(learn::serializeModel(*t.learner, t.info));
  EXPECT_EQ(p.info().train_samples, 30);
  EXPECT_NO_THROW(p.checkProblem(s.problem->config.text));
  // Each sample's record holds the constraints its solution holds at a bound, in the problem
  // with its collocation: here at least the distribution parameters, all 0 (their lower bound).
  ASSERT_EQ(p.info().collocations.size(), 30u);
  const config::Setup& setup = *s.problem->setup;
  const Dataset data = loadDataset(*s.db, *s.problem);
  for (int i = 0; i < data.size(); ++i) {
    const learn::SampleCollocation& c = p.info().collocations[static_cast<std::size_t>(i)];
    const gait::GaitProblem nlp(setup.model, setup.trajectory, setup.cyclic, s.problem->config.problem, {c.ks, c.kt},
                                gait::Cost::kVelocity, c.times);
    EXPECT_EQ(c.active, gait::activeConstraints(nlp, data.X.row(i).transpose())) << "sample " << i;
    for (int j = 0; j < 4; ++j) {
      const int w_lower = -(nlp.numConstraints() + nlp.numZ() + j + 1);
      EXPECT_NE(std::find(c.active.begin(), c.active.end(), w_lower), c.active.end()) << "sample " << i << ", w " << j;
    }
  }
}

}  // namespace
}  // namespace gaitsweep::pipeline

namespace gaitsweep::pipeline {
namespace {

TEST(Status, AFinishedSweepHasNoEtaAndItsCounts) {
  SyntheticSweep s("pipeline_status.db", false);  // every result received at t = 2 s
  const SweepStatus st = sweepStatus(*s.db, 30.0);
  EXPECT_EQ(st.progress.points_total, 30);
  EXPECT_EQ(st.points_with_best, 30);
  EXPECT_EQ(st.progress.tasks_pending + st.progress.tasks_leased, 0);
  EXPECT_TRUE(st.finished);
  EXPECT_TRUE(st.complete);
  EXPECT_EQ(st.eta_seconds, 0.0);
  EXPECT_DOUBLE_EQ(st.throughput_per_second, st.progress.results_total / 60.0);
  EXPECT_DOUBLE_EQ(st.converged_fraction, 1.0);
  EXPECT_TRUE(st.failed_tasks.empty());
  EXPECT_EQ(st.config_hash.size(), 16u);
  ASSERT_TRUE(st.best_cost_range.has_value());
  EXPECT_DOUBLE_EQ(st.best_cost_range->first, 1.0);  // ks = 0: cost 1 + ks² / kt
  EXPECT_DOUBLE_EQ(st.best_cost_range->second, 1.0 + 1.0 * 1.0 / 0.5);
  // A minute later nothing arrived recently: the throughput is 0 (and the ETA still 0: done).
  const SweepStatus later = sweepStatus(*s.db, 100.0);
  EXPECT_EQ(later.throughput_per_second, 0.0);
  EXPECT_EQ(later.eta_seconds, 0.0);
}

TEST(Status, ASeededSweepCountsItsRoundsAndTheBestsTheyGave) {
  SyntheticSweep s("pipeline_status_seeded.db", false);
  EXPECT_EQ(sweepStatus(*s.db, 30.0).seeding_rounds, 0);
  const std::vector<store::BestRow> best = s.db->bestPerPoint();
  // Round 1: two refines; the first lowers its point's best, the second does not.
  s.seed({{best[0].point_id, kSeedSlots, best[1].result_id}, {best[1].point_id, kSeedSlots, best[0].result_id}},
         [&](const store::Lease& l) {
           return std::abs(l.ks - best[0].ks) < 1e-12 && std::abs(l.kt - best[0].kt) < 1e-12 ? 0.5 * best[0].cost : 1e3;
         });
  const SweepStatus st = sweepStatus(*s.db, 30.0);
  EXPECT_EQ(st.seeding_rounds, 1);
  EXPECT_EQ(st.points_best_from_seeding, 1);
  EXPECT_TRUE(st.finished);
}

TEST(Status, AnUnstartedSweepHasAnUnknownEta) {
  const std::string path = (std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "-status.db")).string();
  for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::remove((path + suffix).c_str());
  {
    store::Store db(path);
    const std::string cfg = readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/configs/default.toml");
    const auto sweep = db.openSweep({cfg, learn::hashHex(cfg), "<robot/>", learn::hashHex("<robot/>"), "velocity", "ipopt"}, 0.0);
    db.planTasks(sweep, {{0.2, 0.8, {1, 2}}});
    const SweepStatus st = sweepStatus(db, 10.0);
    EXPECT_EQ(st.progress.tasks_pending, 2);
    EXPECT_EQ(st.eta_seconds, -1.0);
    EXPECT_FALSE(st.finished);
    EXPECT_FALSE(st.complete);
    EXPECT_EQ(st.points_with_best, 0);
    EXPECT_FALSE(st.best_cost_range.has_value());
  }
  for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::remove((path + suffix).c_str());
}

TEST(Status, NearestIsTheClosestGridPointAndTheFirstOnATie) {
  std::vector<store::BestRow> rows(3);
  rows[0].ks = 0.2, rows[0].kt = 0.5;
  rows[1].ks = 0.4, rows[1].kt = 0.5;
  rows[2].ks = 0.2, rows[2].kt = 0.7;
  EXPECT_FALSE(nearest({}, 0.3, 0.5).has_value());
  const auto a = nearest(rows, 0.39, 0.52);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->first, 1u);
  EXPECT_NEAR(a->second, std::hypot(0.01, 0.02), 1e-12);
  EXPECT_EQ(nearest(rows, 0.3, 0.5)->first, 0u);  // equidistant from 0 and 1
  EXPECT_EQ(nearest(rows, 0.2, 0.7)->second, 0.0);
}

TEST(Policies, TheStoresConvergedStatusIsTheSolversSuccess) {
  EXPECT_STREQ(store::kConvergedStatus, gait::statusName(gait::SolveStatus::kSuccess));
}

}  // namespace
}  // namespace gaitsweep::pipeline
