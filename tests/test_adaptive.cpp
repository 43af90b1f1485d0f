// Adaptive sampling ([sweep.adaptive]): its keys and identity, the candidates, the spaced batch,
// the criteria, and whole rounds planned on a synthetic sweep database (what is stored, when
// the rounds end, and that a round's decision is the same after a restart).

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "test_helpers.hpp"

#include "gaitsweep/adaptive/adaptive.hpp"
#include "gaitsweep/gait/global_search.hpp"
#include "gaitsweep/identity/identity.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/pipeline/status.hpp"
#include "gaitsweep/report/report.hpp"

namespace gaitsweep::adaptive {
namespace {

using gaitsweep::testing::readFile;

std::string defaultConfig() { return readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/configs/default.toml"); }

config::Config parse(const std::string& text) {
  return config::parseConfig(text, std::string(GAITSWEEP_SOURCE_DIR) + "/configs");
}

std::string withAdaptive(const std::string& keys) { return defaultConfig() + "\n[sweep.adaptive]\n" + keys + "\n"; }

TEST(AdaptiveConfig, KeysDefaultsAndErrorsNameTheKey) {
  const config::Config off = parse(defaultConfig());
  EXPECT_FALSE(off.sweep.adaptive.enabled());
  const config::Config on = parse(withAdaptive(
      "rounds = 4\npoints_per_round = 3\nbudget_points = 30\ntarget_violation = 0.01\ncriterion = \"cv_error\"\n"
      "learner = \"knn\"\nneighbors = 1\ncandidates = 50\nmin_spacing = 0.05"));
  const config::AdaptiveOptions& a = on.sweep.adaptive;
  EXPECT_TRUE(a.enabled());
  EXPECT_EQ(a.rounds, 4);
  EXPECT_EQ(a.points_per_round, 3);
  EXPECT_EQ(a.budget_points, 30);
  EXPECT_EQ(a.target_violation, 0.01);
  EXPECT_EQ(a.criterion, "cv_error");
  EXPECT_EQ(a.learner, "knn");
  EXPECT_EQ(a.neighbors, 1);
  EXPECT_EQ(off.sweep.adaptive.neighbors, 5);
  EXPECT_EQ(a.candidates, 50);
  EXPECT_EQ(a.min_spacing, 0.05);
  const auto error = [](const std::string& keys) {
    try {
      parse(withAdaptive(keys));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error("criterion = \"luck\"").find("[sweep.adaptive] criterion = \"luck\": allowed: variance, cv_error, violation, violation_distance"),
            std::string::npos);
  EXPECT_NE(error("criterion = \"variance\"\nlearner = \"tree\"").find("needs learner = \"gpr\""), std::string::npos);
  EXPECT_NE(error("rounds = 2\nbudget_points = 12").find("budget_points = 12: must exceed the initial grid's 12 points"),
            std::string::npos);
  EXPECT_NE(error("rounds = -1").find("[sweep.adaptive] rounds = -1"), std::string::npos);
  EXPECT_NE(error("min_spacing = 0.7").find("min_spacing = 0.7"), std::string::npos);
  EXPECT_NE(error("neighbors = 0").find("[sweep.adaptive] neighbors = 0"), std::string::npos);
  EXPECT_NE(error("learner = \"oracle\"").find("allowed: knn, tree, poly, epssvr, nusvr, gpr"), std::string::npos);
  EXPECT_NE(error("round = 3").find("round"), std::string::npos) << "unknown keys are refused";
}

TEST(AdaptiveConfig, RoundsAreNotPartOfTheSweepsIdentity) {
  const std::string plain = defaultConfig();
  EXPECT_EQ(identity::problemHash(plain), identity::problemHash(withAdaptive("rounds = 5")));
  EXPECT_EQ(identity::problemHash(withAdaptive("rounds = 5")), identity::problemHash(withAdaptive("rounds = 9")));
  std::string other_grid = plain;
  other_grid.replace(other_grid.find("points = 4"), 10, "points = 5");
  EXPECT_NE(identity::problemHash(plain), identity::problemHash(other_grid)) << "the grid still is";
}

TEST(Adaptive, CandidatesAreSeededInsideTheBoxAndNewEachRound) {
  const Box box{0.0, 1.2, 0.5, 1.08};
  const std::vector<Eigen::Vector2d> a = candidates(box, 64, 1, 1), b = candidates(box, 64, 1, 1),
                                     c = candidates(box, 64, 1, 2);
  ASSERT_EQ(a.size(), 64u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]);
    EXPECT_GE(a[i][0], 0.0);
    EXPECT_LE(a[i][0], 1.2);
    EXPECT_GE(a[i][1], 0.5);
    EXPECT_LE(a[i][1], 1.08);
  }
  EXPECT_NE(a[0], c[0]);
  // A quarter on the edges, as many on each; the rest inside, low-discrepancy: every quarter of
  // the box along k_s holds about a quarter of them.
  std::vector<int> edge(4, 0), quarter(4, 0);
  for (const Eigen::Vector2d& k : a) {
    if (k[1] == 0.5) ++edge[0];
    else if (k[0] == 1.2) ++edge[1];
    else if (k[1] == 1.08) ++edge[2];
    else if (k[0] == 0.0) ++edge[3];
    else ++quarter[std::min(3, static_cast<int>(k[0] / 0.3))];
  }
  for (const int e : edge) EXPECT_EQ(e, 4);
  for (const int q : quarter) EXPECT_NEAR(q, 12, 2);
  const std::vector<Eigen::Vector2d> held = heldOutPoints(box, 64, 1);
  EXPECT_NE(held[0], a[0]) << "held-out points are another sequence";
}

TEST(Adaptive, ABatchTakesTheWorstCandidatesKeptApart) {
  const Box box{0.0, 1.0, 0.0, 1.0};
  const std::vector<Eigen::Vector2d> cands{{0.5, 0.5}, {0.52, 0.5}, {0.9, 0.9}, {0.1, 0.1}, {0.3, 0.3}};
  const std::vector<double> score{5.0, 4.0, 3.0, NAN, 1.0};
  const std::vector<Eigen::Vector2d> existing{{0.1, 0.12}};
  // The NaN ranks first but sits on an existing point; 0.52 is too close to 0.5.
  EXPECT_EQ(pickSpaced(score, cands, existing, box, 0.1, 3), (std::vector<int>{0, 2, 4}));
  EXPECT_EQ(pickSpaced(score, cands, existing, box, 0.1, 1), (std::vector<int>{0}));
  EXPECT_EQ(pickSpaced(score, cands, {}, box, 0.1, 2), (std::vector<int>{3, 0})) << "a NaN prediction is the worst";
  EXPECT_EQ(pickSpaced(score, cands, {}, box, 0.0, 5).size(), 5u);
  EXPECT_TRUE(pickSpaced(score, cands, {}, box, 2.0, 5).size() == 1u) << "the square holds one point that far apart";
}

TEST(Adaptive, TheSpacingShrinksAsPointsAccumulate) {
  config::Config c = parse(defaultConfig());  // 4 x 3: steps 1/3 and 1/2
  EXPECT_DOUBLE_EQ(spacing(c, 2), 1.0 / 6.0) << "at most half the grid's finer step";
  EXPECT_DOUBLE_EQ(spacing(c, 8), 0.25 / std::sqrt(8.0));
  EXPECT_DOUBLE_EQ(spacing(c, 100), 0.025) << "a quarter of the step of a uniform design of 100 points";
  c.sweep.adaptive.min_spacing = 0.02;
  EXPECT_DOUBLE_EQ(spacing(c, 100), 0.02);
}

/// Smooth outputs on a 4 x 3 grid, with one rough corner (k_s > 0.9, k_t < 0.7) where the
/// outputs jump: both learned criteria must point there.
void roughGrid(Eigen::MatrixXd& K, Eigen::MatrixXd& X) {
  K.resize(12, 2);
  X.resize(12, 3);
  int r = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j, ++r) {
      const double ks = 0.4 * i, kt = 0.5 + 0.29 * j;
      K.row(r) << ks, kt;
      const double jump = ks > 0.9 && kt < 0.7 ? 3.0 : 0.0;
      X.row(r) << ks + kt, ks * kt + jump, std::sin(ks) - jump;
    }
}

/// The rough grid in the paper's box and three candidates: on a training point, between four
/// of them, and between four others.
struct ThreeCandidates {
  Eigen::MatrixXd K, X;
  const Box box{0.0, 1.2, 0.5, 1.08};
  const std::vector<Eigen::Vector2d> cands{{0.4, 0.79}, {0.6, 0.645}, {0.2, 0.935}};
  ThreeCandidates() { roughGrid(K, X); }
};

TEST(Adaptive, VarianceIsLargestFarFromTheTrainingPoints) {
  const ThreeCandidates t;
  const Eigen::MatrixXd& K = t.K;
  const Eigen::MatrixXd& X = t.X;
  const Box& box = t.box;
  const std::vector<Eigen::Vector2d>& cands = t.cands;
  const std::vector<double> v = criterionScores("variance", "gpr", K, X, cands, {0, 0, 0}, box, 1);
  EXPECT_LT(v[0], v[1]) << "on a training point the variance is the nugget's";
  EXPECT_LT(v[0], v[2]);
  EXPECT_EQ(criterionScores("violation", "gpr", K, X, cands, {1, 7, 2}, box, 1), (std::vector<double>{1, 7, 2}));
  EXPECT_THROW(criterionScores("luck", "gpr", K, X, cands, {0, 0, 0}, box, 1), std::invalid_argument);
}

TEST(Adaptive, ViolationTimesDistanceRanksAHoleAboveAPointThatDidNotMendIt) {
  const ThreeCandidates t;
  const std::vector<double> s = criterionScores("violation_distance", "knn", t.K, t.X, t.cands, {7, 1, 2}, t.box, 1);
  const double gap = std::hypot(0.2 / 1.2, 0.145 / 0.58);  // to the nearest corner, in the unit box
  EXPECT_EQ(s[0], 0.0) << "a violation where a point already is ranks last";
  EXPECT_NEAR(s[1], 1.0 * gap, 1e-12);
  EXPECT_NEAR(s[2], 2.0 * gap, 1e-12);
  const std::vector<double> nan = criterionScores("violation_distance", "knn", t.K, t.X, t.cands, {NAN, 1, 2}, t.box, 1);
  EXPECT_TRUE(std::isnan(nan[0])) << "an unscored prediction stays unscored (it ranks first)";
}

TEST(Adaptive, CrossValidationErrorPointsToTheRoughCorner) {
  Eigen::MatrixXd K, X;
  roughGrid(K, X);
  const Box box{0.0, 1.2, 0.5, 1.08};
  const std::vector<Eigen::Vector2d> cands{{1.0, 0.6}, {0.2, 0.95}, {0.6, 0.9}};
  for (const char* learner : {"knn", "gpr"}) {
    const std::vector<double> e = criterionScores("cv_error", learner, K, X, cands, {0, 0, 0}, box, 2);
    EXPECT_GT(e[0], e[1]) << learner;
    EXPECT_GT(e[0], e[2]) << learner;
    EXPECT_EQ(e, criterionScores("cv_error", learner, K, X, cands, {0, 0, 0}, box, 1)) << "threads change nothing";
  }
}

/// The default config with another grid size.
std::string withGrid(std::string text, int ks_points, int kt_points) {
  text.replace(text.find("points = 4 }"), 12, "points = " + std::to_string(ks_points) + " }");
  text.replace(text.find("points = 3 }"), 12, "points = " + std::to_string(kt_points) + " }");
  return text;
}

/// A swept grid (4 x 3 unless told) in a fresh database: every point's best is a synthetic gait, smooth in k.
struct SweptGrid {
  std::string path;
  std::unique_ptr<store::Store> db;
  config::Config config;
  SweptGrid(const std::string& name, const std::string& adaptive_keys, int ks_points = 4, int kt_points = 3)
      : path((std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "-" + name)).string()),
        config(parse(withGrid(withAdaptive(adaptive_keys), ks_points, kt_points))) {
    for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::remove((path + suffix).c_str());
    db = std::make_unique<store::Store>(path);
    const std::string urdf = readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/models/biped6.urdf");
    const auto sweep = db->openSweep({config.text, identity::problemHash(config.text), urdf, identity::hashHex(urdf),
                                      "velocity", "ipopt"},
                                     0.0);
    const config::Definition def = pipeline::sweepDefinition(*db);
    std::vector<store::PlannedPoint> points;
    for (const double ks : config.grid.ks.values())
      for (const double kt : config.grid.kt.values()) points.push_back({ks, kt, {1}});
    db->planTasks(sweep, points);
    const spline::CyclicSubspace& cyclic = def.setup->cyclic;
    std::uint64_t lease_id = 0;
    while (const std::optional<store::Lease> l = db->leaseNext("w", 1.0, 100.0, ++lease_id)) {
      Eigen::VectorXd z(cyclic.dimension());
      for (int c = 0; c < z.size(); ++c) z[c] = 0.05 * std::sin(0.1 * c) * (1.0 + l->ks - 0.5 * l->ks * l->kt);
      store::ResultRecord r;
      r.task_id = l->task_id;
      r.lease_id = l->lease_id;
      r.worker_id = "w";
      r.solver_status = "success";
      r.cost = 1.0 + l->ks;
      const Eigen::VectorXd p = cyclic.toP(z);
      r.p.assign(p.data(), p.data() + p.size());
      r.w = {0.0, 0.0, 0.0, 0.0};
      db->recordResult(r, 2.0);
    }
  }
  ~SweptGrid() {
    db.reset();
    for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::remove((path + suffix).c_str());
  }
};

TEST(AdaptiveRound, PlansSpacedSeededPointsAndStoresTheRound) {
  SweptGrid g("adaptive_plan.db", "rounds = 2\npoints_per_round = 3\ncandidates = 16");
  const RoundOutcome r = planNextRound(*g.db, g.config);
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_EQ(r.row.round, 1);
  EXPECT_EQ(r.row.learner, "knn") << "the default rounds' model";
  EXPECT_EQ(r.row.training_points, 12);
  EXPECT_EQ(r.row.held_out_points, 16);
  ASSERT_TRUE(r.row.held_out_max_violation.has_value());
  EXPECT_GT(*r.row.held_out_max_violation, 0.0) << "a synthetic gait violates the dynamics";
  EXPECT_LE(*r.row.held_out_median_violation, *r.row.held_out_max_violation);
  const std::vector<store::PointRow> points = g.db->points();
  ASSERT_EQ(points.size(), 15u);
  const Box box = gridBox(g.config.grid);
  for (std::size_t i = 12; i < points.size(); ++i) {
    EXPECT_EQ(points[i].origin, "adaptive");
    EXPECT_EQ(points[i].round, 1);
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GE((box.unit({points[i].ks, points[i].kt}) - box.unit({points[j].ks, points[j].kt})).norm(),
                spacing(g.config, 15) - 1e-12);
  }
  // Its tasks: one optimize per start, seeded from the point's index as the grid's are.
  const store::Progress p = g.db->progress();
  EXPECT_EQ(p.tasks_pending, 3 * g.config.sweep.starts_per_point);
  std::optional<store::Lease> l = g.db->leaseNext("w", 3.0, 100.0, 1000);
  ASSERT_TRUE(l);
  EXPECT_EQ(l->seed, gait::startSeed(g.config.sweep.seed, 12, 0) & 0x7fffffffffffffffull);
  // The report's section shows the round and every point by origin.
  const nlohmann::json report = report::collect(*g.db);
  const auto section = std::find_if(report.at("sections").begin(), report.at("sections").end(),
                                    [](const nlohmann::json& x) { return x.at("name") == "adaptive"; });
  ASSERT_NE(section, report.at("sections").end());
  EXPECT_TRUE(section->at("present"));
  EXPECT_EQ(section->at("tables").at(0).at("rows").size(), 1u);
  const nlohmann::json& by_origin = section->at("charts").at(1).at("data");
  ASSERT_EQ(by_origin.size(), 15u);
  EXPECT_EQ(by_origin.at(14).at("c"), "round 01");
  EXPECT_EQ(by_origin.at(0).at("c"), "grid");
  const pipeline::SweepStatus s = pipeline::sweepStatus(*g.db);
  EXPECT_EQ(s.points_grid, 12);
  EXPECT_EQ(s.points_adaptive, 3);
  EXPECT_FALSE(s.adaptive_ended);
  EXPECT_FALSE(s.finished);
}

TEST(AdaptiveRound, TheRoundsFitKnnWithTheirOwnNeighbourCount) {
  // neighbors = 1: the rounds' kNN answers with the nearest optimum (another model than the
  // default n = 5, scored differently), and the round's row names it.
  SweptGrid g("adaptive_knn1.db", "rounds = 1\npoints_per_round = 2\ncandidates = 16\nneighbors = 1");
  const RoundOutcome one = planNextRound(*g.db, g.config);
  EXPECT_EQ(one.row.learner, "knn n=1");
  ASSERT_EQ(one.points.size(), 2u);
  SweptGrid h("adaptive_knn5.db", "rounds = 1\npoints_per_round = 2\ncandidates = 16");
  const RoundOutcome five = planNextRound(*h.db, h.config);
  EXPECT_NE(*one.row.held_out_max_violation, *five.row.held_out_max_violation) << "another model scored";
}

TEST(AdaptiveRound, TheSameDatabaseGivesTheSameRound) {
  SweptGrid a("adaptive_same_a.db", "rounds = 1\npoints_per_round = 2\ncandidates = 12"),
      b("adaptive_same_b.db", "rounds = 1\npoints_per_round = 2\ncandidates = 12");
  RoundOptions two;
  two.threads = 2;
  RoundOptions one;
  one.threads = 1;
  const RoundOutcome ra = planNextRound(*a.db, a.config, two), rb = planNextRound(*b.db, b.config, one);
  ASSERT_EQ(ra.points.size(), 2u);
  EXPECT_EQ(ra.points, rb.points);
  EXPECT_EQ(*ra.row.held_out_max_violation, *rb.row.held_out_max_violation);
}

TEST(AdaptiveRound, TheRoundsEndAtTheirCountBudgetOrTarget) {
  {
    SweptGrid g("adaptive_rounds.db", "rounds = 1\npoints_per_round = 2\ncandidates = 12");
    ASSERT_EQ(planNextRound(*g.db, g.config).points.size(), 2u);
    const RoundOutcome end = planNextRound(*g.db, g.config);
    EXPECT_TRUE(end.points.empty());
    EXPECT_EQ(end.row.stop_reason, "rounds");
    EXPECT_EQ(end.row.round, 2);
    EXPECT_TRUE(end.recomputed) << "the model after the last round is scored once";
    const RoundOutcome again = planNextRound(*g.db, g.config);
    EXPECT_FALSE(again.recomputed) << "a resume of an ended sweep fits nothing";
    EXPECT_EQ(again.row.stop_reason, "rounds");
    EXPECT_EQ(g.db->points().size(), 14u);
    EXPECT_TRUE(pipeline::sweepStatus(*g.db).adaptive_ended);
    // More rounds allowed on resume (the keys are outside the identity): the sweep goes on.
    g.config.sweep.adaptive.rounds = 2;
    EXPECT_EQ(planNextRound(*g.db, g.config).points.size(), 2u);
    EXPECT_EQ(g.db->adaptiveRounds().size(), 2u) << "the ended row was replaced by round 2";
  }
  {
    SweptGrid g("adaptive_budget.db", "rounds = 5\npoints_per_round = 3\nbudget_points = 16\ncandidates = 16");
    EXPECT_EQ(planNextRound(*g.db, g.config).points.size(), 3u);
    EXPECT_EQ(planNextRound(*g.db, g.config).points.size(), 1u) << "the budget leaves room for one";
    const RoundOutcome end = planNextRound(*g.db, g.config);
    EXPECT_EQ(end.row.stop_reason, "budget");
    EXPECT_EQ(g.db->points().size(), 16u);
  }
  {
    SweptGrid g("adaptive_target.db", "rounds = 5\ncandidates = 8\ntarget_violation = 1000");
    const RoundOutcome end = planNextRound(*g.db, g.config);
    EXPECT_TRUE(end.points.empty());
    EXPECT_EQ(end.row.stop_reason, "target");
    EXPECT_EQ(end.row.held_out_points, 8);
  }
}

TEST(AdaptiveRound, ALearnerThatCannotFitTheGridEndsTheRounds) {
  // kNN (5 neighbours) on a 2 x 2 grid: too few points; the rounds end, the sweep goes on.
  SweptGrid g("adaptive_few.db", "rounds = 3\nlearner = \"knn\"\ncandidates = 8", 2, 2);
  const RoundOutcome end = planNextRound(*g.db, g.config);
  EXPECT_TRUE(end.points.empty());
  EXPECT_EQ(end.row.stop_reason, "too_few_points");
  EXPECT_EQ(g.db->points().size(), 4u);
}

TEST(AdaptiveRound, TheDensityStudyKeepsTheGridsLines) {
  SweptGrid g("adaptive_density.db", "rounds = 1\npoints_per_round = 2\ncandidates = 12");
  planNextRound(*g.db, g.config);
  const config::Definition def = pipeline::sweepDefinition(*g.db);
  // The round's points as if solved: give them results like the grid's.
  const spline::CyclicSubspace& cyclic = def.setup->cyclic;
  std::uint64_t lease_id = 500;
  while (const std::optional<store::Lease> l = g.db->leaseNext("w", 5.0, 100.0, ++lease_id)) {
    store::ResultRecord r;
    r.task_id = l->task_id;
    r.lease_id = l->lease_id;
    r.worker_id = "w";
    r.solver_status = "success";
    r.cost = 1.0;
    const Eigen::VectorXd p = cyclic.toP(Eigen::VectorXd::Zero(cyclic.dimension()));
    r.p.assign(p.data(), p.data() + p.size());
    r.w = {0.0, 0.0, 0.0, 0.0};
    g.db->recordResult(r, 6.0);
  }
  const pipeline::Dataset d = pipeline::loadDataset(*g.db, def, false);
  ASSERT_EQ(d.size(), 14);
  ASSERT_EQ(d.round.size(), 14u);
  EXPECT_EQ(std::count(d.round.begin(), d.round.end(), 1), 2);
  const pipeline::CvPlan plan = pipeline::planFolds(d, 7, 0.0, 1);
  learn::LearnerSpec knn;
  knn.neighbors = 2;
  // Every 2nd k_s line of the grid: 2 of its 4 lines, 6 points; the round's points are on none.
  const pipeline::FoldPredictions half = pipeline::predictFolds(d, plan, knn, 0, 2, 1);
  const pipeline::FoldPredictions all = pipeline::predictFolds(d, plan, knn, -1, 1, 1);
  EXPECT_LT(half.train_samples, all.train_samples);
  double expected = 0.0;  // the training rows per used fold: grid rows on lines 0 and 2, outside the fold
  int used = 0;
  for (int f = 0; f < plan.folds; ++f) {
    int train = 0, test = 0;
    for (int i = 0; i < d.size(); ++i) {
      if (plan.fold[static_cast<std::size_t>(i)] == f) {
        test += plan.testable[static_cast<std::size_t>(i)] ? 1 : 0;
        continue;
      }
      const bool line_kept = d.round[static_cast<std::size_t>(i)] == 0 &&
                             (std::abs(d.K(i, 0) - 0.0) < 1e-9 || std::abs(d.K(i, 0) - 0.8) < 1e-9);
      train += line_kept ? 1 : 0;
    }
    if (test == 0 || train < 2) continue;
    expected += train;
    ++used;
  }
  ASSERT_GT(used, 0);
  EXPECT_DOUBLE_EQ(half.train_samples, expected);
}

}  // namespace
}  // namespace gaitsweep::adaptive
