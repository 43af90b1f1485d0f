// The sweep database: schema, planning, leases, expiry, result intake (counted, stale,
// rejected), the refine hand-off and the views a user queries with sqlite3.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include "gaitsweep/store/store.hpp"

namespace gaitsweep::store {
namespace {

struct TempDb : ::testing::Test {
  std::string path;
  void SetUp() override {
    path = (std::filesystem::temp_directory_path() /
            ("gaitsweep-store-" + std::to_string(std::random_device{}()) + ".db"))
               .string();
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::filesystem::remove(path + suffix);
  }
  std::uint64_t next_lease = 1000;
  /// leaseNext with a fresh lease id (the coordinator draws them at random).
  std::optional<Lease> lease(Store& s, const std::string& owner, double now, double expiry) {
    return s.leaseNext(owner, now, expiry, ++next_lease);
  }
  static SweepIdentity identity(const std::string& config = "x", const std::string& urdf = "<robot/>") {
    return {config, "hash-" + config, urdf, "urdf-" + urdf, "velocity", "ipopt"};
  }
  /// Runs one SQL query with the plain sqlite3 API and returns the first column of row 1.
  std::string query(const std::string& sql) {
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    sqlite3_stmt* s = nullptr;
    std::string out;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW) {
      const unsigned char* t = sqlite3_column_text(s, 0);
      out = t ? reinterpret_cast<const char*>(t) : "NULL";
    }
    sqlite3_finalize(s);
    sqlite3_close(db);
    return out;
  }
  /// A sweep of one point (0.3 m, 0.8 s), its optimize and refine tasks done; returns the point.
  std::int64_t sweptPoint(Store& s) {
    s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.8, {1}}});
    s.recordResult(result(*lease(s, "w1", 0, 10), 1.0), 1);
    s.recordResult(result(*lease(s, "w1", 1, 10), 1.0), 1);
    return s.bestPerPoint().at(0).point_id;
  }
  ResultRecord result(const Lease& l, double cost, const std::string& status = "success",
                      const std::string& owner = "w1") {
    ResultRecord r;
    r.task_id = l.task_id;
    r.lease_id = l.lease_id;
    r.worker_id = owner;
    r.solver_status = status;
    r.cost = cost;
    r.p = {1.0, 2.0, cost};
    r.w = {0.25, 0.5};
    return r;
  }
};

using StoreTest = TempDb;

TEST_F(StoreTest, NewDatabaseHasTheSchemaInWalMode) {
  {
    Store s(path);
    EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  }
  EXPECT_EQ(query("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(query("SELECT version FROM schema_version"), std::to_string(kSchemaVersion));
  for (const char* name : {"sweep", "point", "task", "result", "worker", "dataset", "evaluation", "model", "progress",
                           "best_per_point", "training_set", "rollout", "rollout_request", "rollout_settings",
                           "rollout_summary"})
    EXPECT_EQ(query(std::string("SELECT COUNT(*) FROM sqlite_master WHERE name = '") + name + "'"), "1")
        << name;
}

TEST_F(StoreTest, SweepResumesOnlyWithTheSameConfigAndRobot) {
  Store s(path);
  const auto id = s.openSweep(identity("a"), 1.0);
  EXPECT_EQ(s.openSweep(identity("a"), 2.0), id);
  EXPECT_THAT([&] { s.openSweep(identity("b"), 3.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::AllOf(::testing::HasSubstr("hash-a"), ::testing::HasSubstr("hash-b"))));
  // The same config with an edited URDF (e.g. heavier thighs) is another sweep.
  EXPECT_THAT([&] { s.openSweep(identity("a", "<robot heavier/>"), 4.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::AllOf(
                  ::testing::HasSubstr("another robot"), ::testing::HasSubstr("urdf-<robot/>"),
                  ::testing::HasSubstr("urdf-<robot heavier/>"))));
  EXPECT_EQ(s.sweep()->urdf_text, "<robot/>");
  EXPECT_EQ(s.sweep()->urdf_hash, "urdf-<robot/>");
}

TEST_F(StoreTest, PlanningIsIdempotent) {
  Store s(path);
  const auto id = s.openSweep(identity(), 0.0);
  const std::vector<PlannedPoint> points{{0.0, 0.5, {1, 2}}, {0.6, 0.8, {3, 4}}};
  s.planTasks(id, points);
  s.planTasks(id, points);
  const Progress p = s.progress();
  EXPECT_EQ(p.points_total, 2);
  EXPECT_EQ(p.tasks_total, 4);
  EXPECT_EQ(p.tasks_pending, 4);
}

TEST_F(StoreTest, ResultsCountOnceAndOnlyWithTheCurrentLease) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {11}}});
  s.touchWorker("w1", "host", 42, "test", 0.0);
  const std::optional<Lease> l = lease(s, "w1", 0.0, 10.0);
  ASSERT_TRUE(l);
  EXPECT_EQ(l->seed, 11u);
  EXPECT_FALSE(lease(s, "w2", 0.0, 10.0)) << "a leased task is not handed out again";
  EXPECT_EQ(s.recordResult(result(*l, 5.0), 1.0).intake, Intake::kCounted);
  const IntakeOutcome again = s.recordResult(result(*l, 5.0), 1.1);
  EXPECT_EQ(again.intake, Intake::kDropped) << "a duplicate never counts and is not stored";
  EXPECT_EQ(again.reason, "duplicate result");
  EXPECT_EQ(s.progress().tasks_done, 1);
  EXPECT_EQ(query("SELECT COUNT(*) FROM result"), "1");
  EXPECT_EQ(query("SELECT SUM(counted) FROM result"), "1");
  EXPECT_EQ(query("SELECT tasks_done FROM worker WHERE id = 'w1'"), "1");
}

TEST_F(StoreTest, OnlyTheLeaseHolderIsHeardAndRejectedResultsKeepNoPayload) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {11, 12}}});
  const Lease l = *lease(s, "w1", 0.0, 10.0);
  ResultRecord unknown = result(l, 1.0);
  unknown.task_id = 999;
  EXPECT_EQ(s.recordResult(unknown, 1.0).reason, "unknown task");
  ResultRecord forged = result(l, -1e9, "success", "intruder");  // the right lease, another sender
  EXPECT_EQ(s.recordResult(forged, 1.0).intake, Intake::kDropped);
  ResultRecord guessed = result(l, -1e9);  // the right sender, a guessed lease
  guessed.lease_id = l.lease_id + 1;
  EXPECT_EQ(s.recordResult(guessed, 1.0).reason, "not the lease holder");
  EXPECT_EQ(query("SELECT COUNT(*) FROM result"), "0") << "nothing of a non-holder is stored";
  ResultRecord junk = result(l, NAN);
  junk.p.assign(100000, 1.0);  // a big payload
  EXPECT_EQ(s.recordResult(junk, 1.0, "non-finite cost").intake, Intake::kRejected);
  EXPECT_EQ(query("SELECT COUNT(*) FROM result WHERE rejected_reason = 'non-finite cost' AND p IS NULL"), "1");
  EXPECT_EQ(s.progress().tasks_pending, 2) << "a rejected result ends its lease";
  EXPECT_EQ(query("SELECT attempts FROM task WHERE id = " + std::to_string(l.task_id)), "1");
  EXPECT_EQ(s.recordResult(junk, 1.1, "non-finite cost").intake, Intake::kDropped) << "one row per lease";
  EXPECT_EQ(query("SELECT COUNT(*) FROM result"), "1");
}

TEST_F(StoreTest, RenewalsCountOnlyFromTheHolder) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {11}}});
  const Lease l = *lease(s, "w1", 0.0, 1.0);
  EXPECT_EQ(s.renewLeases("intruder", {l.lease_id}, 5.0), std::vector<std::uint64_t>{l.lease_id});
  EXPECT_EQ(s.renewLeases("w1", {l.lease_id + 1}, 5.0), std::vector<std::uint64_t>{l.lease_id + 1});
  EXPECT_EQ(s.expireLeases(2.0, 3).size(), 1u) << "neither renewal held it";
}

TEST_F(StoreTest, ExpiredLeasesReturnThenFailAfterMaxAttempts) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {11}}});
  const Lease first = *lease(s, "w1", 0.0, 1.0);
  EXPECT_EQ(s.expireLeases(0.5, 3).size(), 0u) << "not yet expired";
  EXPECT_TRUE(s.renewLeases("w1", {first.lease_id}, 2.0).empty());
  EXPECT_EQ(s.expireLeases(2.5, 3).size(), 1u);
  EXPECT_EQ(s.progress().tasks_pending, 1);
  EXPECT_EQ(s.renewLeases("w1", {first.lease_id}, 9.0).size(), 1u) << "the old lease is gone";
  const Lease second = *lease(s, "w2", 3.0, 4.0);
  EXPECT_NE(second.lease_id, first.lease_id);
  EXPECT_EQ(s.recordResult(result(first, 1.0), 3.5).intake, Intake::kStale) << "late result of a lost lease";
  EXPECT_EQ(s.recordResult(result(first, 1.0), 3.6).intake, Intake::kDropped) << "stored once";
  EXPECT_EQ(s.progress().tasks_leased, 1);
  EXPECT_EQ(s.expireLeases(5.0, 3).size(), 1u);
  lease(s, "w3", 5.0, 6.0);
  EXPECT_EQ(s.expireLeases(7.0, 3).size(), 1u);
  const Progress p = s.progress();
  EXPECT_EQ(p.tasks_failed, 1);
  EXPECT_EQ(p.tasks_pending, 0);
  EXPECT_THAT(query("SELECT failure_reason FROM task"), ::testing::HasSubstr("lease lapsed 3"));
  EXPECT_TRUE(s.complete());
  ASSERT_EQ(s.failedTasks().size(), 1u);
  EXPECT_EQ(s.failedTasks()[0].attempts, 3);
  EXPECT_THAT(s.failedTasks()[0].reason, ::testing::HasSubstr("lease lapsed 3 time(s)"));
}

TEST_F(StoreTest, OnlyTheOwnersOldestLapsedLeaseCostsAnAttempt) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {1, 2, 3, 4}}});
  const Lease running = *lease(s, "w1", 0.0, 1.0);
  lease(s, "w1", 0.0, 1.0);  // two more, only queued at w1
  lease(s, "w1", 0.0, 1.0);
  const Lease other = *lease(s, "w2", 0.0, 5.0);
  const std::vector<Lapsed> lapsed = s.expireLeases(2.0, 3);  // w1 died with 3 leases
  ASSERT_EQ(lapsed.size(), 3u);
  int charged = 0;
  for (const Lapsed& l : lapsed) {
    EXPECT_EQ(l.owner, "w1");
    charged += l.charged;
    if (l.charged) {
      EXPECT_EQ(l.task_id, running.task_id) << "the one it was running";
    }
  }
  EXPECT_EQ(charged, 1);
  EXPECT_EQ(query("SELECT SUM(attempts) FROM task"), "1");
  EXPECT_EQ(query("SELECT status FROM task WHERE id = " + std::to_string(other.task_id)), "leased");
}

TEST_F(StoreTest, RetryPutsFailedTasksBackAndReopensTheSweep) {
  Store s(path);
  const auto sweep = s.openSweep(identity(), 0.0);
  s.planTasks(sweep, {{0.3, 0.7, {1}}, {0.6, 0.8, {2}}});
  for (double t = 0; t < 6; t += 2) {  // every lease lapses: both tasks fail after 3 attempts
    lease(s, "w1", t, t + 1);
    lease(s, "w2", t, t + 1);
    s.expireLeases(t + 1.5, 3);
  }
  ASSERT_EQ(s.progress().tasks_failed, 2);
  s.markComplete(sweep, 7.0);
  EXPECT_TRUE(s.sweep()->completed);
  EXPECT_THAT([&] { s.retryFailed(12345); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("no task 12345")));
  const std::int64_t first = s.failedTasks()[0].task_id;
  EXPECT_EQ(s.retryFailed(first), 1);
  EXPECT_THAT([&] { s.retryFailed(first); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("is pending, not failed")));
  EXPECT_EQ(s.retryFailed(), 1);
  EXPECT_EQ(s.progress().tasks_pending, 2);
  EXPECT_EQ(query("SELECT MAX(attempts) FROM task"), "0");
  EXPECT_FALSE(s.sweep()->completed);
  EXPECT_FALSE(s.complete());
}

TEST_F(StoreTest, ARefineTaskFollowsThePointsStartsFromTheBestConvergedOne) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {1, 2, 3}}});
  const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10), c = *lease(s, "w1", 0, 10);
  s.recordResult(result(a, 7.0), 1);
  s.recordResult(result(b, 3.0), 1);
  EXPECT_FALSE(lease(s, "w1", 1, 10)) << "no refine before every start is done";
  s.recordResult(result(c, 1.0, "max_iterations"), 1);  // lowest cost but not converged
  const std::optional<Lease> refine = lease(s, "w1", 2, 10);
  ASSERT_TRUE(refine);
  EXPECT_EQ(refine->kind, TaskKind::kRefine);
  EXPECT_EQ(refine->warm_p, (std::vector<double>{1.0, 2.0, 3.0})) << "warm start from cost 3";
  EXPECT_EQ(refine->warm_w, (std::vector<double>{0.25, 0.5}));
  EXPECT_EQ(s.recordResult(result(*refine, 2.9), 3).intake, Intake::kCounted);
  EXPECT_TRUE(s.complete());
  const std::vector<BestRow> best = s.bestPerPoint();
  ASSERT_EQ(best.size(), 1u);
  EXPECT_EQ(best[0].kind, "refine");
  EXPECT_DOUBLE_EQ(best[0].cost, 2.9);
  EXPECT_EQ(query("SELECT COUNT(*) FROM best_per_point"), "1");
  EXPECT_EQ(query("SELECT tasks FROM progress WHERE kind = 'refine' AND status = 'done'"), "1");
}

TEST_F(StoreTest, APointWithoutAConvergedStartRefinesTheOneClosestToTheDenseBound) {
  const std::vector<PlannedPoint> plan{{0.3, 0.7, {1, 2, 3}}};
  {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), plan);
    const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10), c = *lease(s, "w1", 0, 10);
    ResultRecord ra = result(a, 1.0, "dense_infeasible"), rb = result(b, 3.0, "dense_infeasible"),
                 rc = result(c, 0.5, "max_iterations");
    ra.max_violation_dense = 3e-3;
    rb.max_violation_dense = 1.2e-3;  // dearer, but closest to the bound
    rc.max_violation_dense = 1e-4;    // Ipopt did not converge: not a start to refine
    s.recordResult(ra, 1);
    s.recordResult(rb, 1);
    s.recordResult(rc, 1);
    const std::optional<Lease> refine = lease(s, "w1", 2, 10);
    ASSERT_TRUE(refine);
    EXPECT_EQ(refine->kind, TaskKind::kRefine);
    EXPECT_EQ(refine->warm_p, (std::vector<double>{1.0, 2.0, 3.0})) << "warm start from the 1.2e-3 one";
    EXPECT_TRUE(s.bestPerPoint().empty());
    s.recordResult(result(*refine, 2.9), 3);
    ASSERT_EQ(s.bestPerPoint().size(), 1u);
    EXPECT_EQ(s.bestPerPoint()[0].kind, "refine");
  }
  // A database whose starts all finished without a refine being queued gets it on resume.
  query("DELETE FROM result WHERE task_id IN (SELECT id FROM task WHERE kind = 'refine')");
  query("DELETE FROM task WHERE kind = 'refine'");
  Store s(path);
  s.planTasks(s.openSweep(identity(), 1.0), plan);
  EXPECT_EQ(query("SELECT COUNT(*) FROM task WHERE kind = 'refine' AND status = 'pending'"), "1");
  s.planTasks(s.openSweep(identity(), 2.0), plan);  // and only once
  EXPECT_EQ(query("SELECT COUNT(*) FROM task WHERE kind = 'refine'"), "1");
}

TEST_F(StoreTest, ARefineReplacesItsStartOnlyWhenNotWorse) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.0, 0.5, {1}}, {0.6, 0.8, {2}}, {1.2, 1.0, {3}}});
  const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10), c = *lease(s, "w1", 0, 10);
  s.recordResult(result(a, 4.0), 1);
  s.recordResult(result(b, 9.0, "infeasible"), 1);
  s.recordResult(result(c, 2.0), 1);
  // Point 1 and 3 have a refine task; point 2 has no converged start, so no refine and no best.
  const Lease ra = *lease(s, "w1", 2, 10), rc = *lease(s, "w1", 2, 10);
  s.recordResult(result(ra, 4.5), 3);  // worse than its start: the start stays the best
  s.recordResult(result(rc, 2.0), 3);  // equal: the refined one replaces it
  const std::vector<BestRow> best = s.bestPerPoint();
  ASSERT_EQ(best.size(), 2u);
  EXPECT_DOUBLE_EQ(best[0].ks, 0.0);
  EXPECT_EQ(best[0].kind, "optimize");
  EXPECT_DOUBLE_EQ(best[0].cost, 4.0);
  EXPECT_EQ(best[1].kind, "refine");
  EXPECT_TRUE(s.complete());
}

TEST_F(StoreTest, TheBestPerPointViewFollowsTheOneRule) {
  // Random costs with many ties: the view picks what betterResult() picks, at every point.
  Store s(path);
  std::mt19937_64 rng(7);
  std::vector<PlannedPoint> points;
  for (int i = 0; i < 60; ++i) points.push_back({0.02 * i, 0.8, {1, 2, 3}});
  s.planTasks(s.openSweep(identity(), 0.0), points);
  // Costs on a coarse grid, refines also within and just beyond the slack of their start.
  std::uniform_int_distribution<int> cost(1, 4), near(0, 3);
  const double nudge[] = {0.0, 0.5 * kRefineSlack, 2.0 * kRefineSlack, -0.5 * kRefineSlack};
  for (std::optional<Lease> l = lease(s, "w1", 0, 10); l; l = lease(s, "w1", 0, 10)) {
    const double c = l->kind == TaskKind::kRefine && near(rng) > 0
                         ? (1.0 + nudge[near(rng)]) * 1.0
                         : static_cast<double>(cost(rng));
    s.recordResult(result(*l, c, cost(rng) == 1 ? "infeasible" : "success"), 1);
  }
  std::map<std::int64_t, CandidateRow> expected;
  for (const CandidateRow& c : s.convergedResults()) {
    auto it = expected.find(c.point_id);
    if (it == expected.end() || betterResult(c.cost, c.kind == "refine", c.result_id, it->second.cost,
                                             it->second.kind == "refine", it->second.result_id))
      expected[c.point_id] = c;
  }
  const std::vector<BestRow> best = s.bestPerPoint();
  ASSERT_EQ(best.size(), expected.size());
  int refined = 0;
  for (const BestRow& b : best) {
    EXPECT_EQ(b.result_id, expected.at(b.point_id).result_id) << "point " << b.point_id;
    refined += b.kind == "refine";
  }
  EXPECT_GT(refined, 5);
  EXPECT_LT(refined, static_cast<int>(best.size()));
}

TEST_F(StoreTest, DatasetEvaluationsAndModelsRoundTrip) {
  Store s(path);
  const auto sweep = s.openSweep(identity(), 0.0);
  EXPECT_EQ(s.sweep()->urdf_text, "<robot/>");
  s.planTasks(sweep, {{0.1, 0.6, {1, 2}}, {0.5, 0.9, {3}}});
  const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10), c = *lease(s, "w1", 0, 10);
  s.recordResult(result(a, 4.0), 1);
  s.recordResult(result(b, 3.0), 1);
  s.recordResult(result(c, 5.0, "infeasible"), 1);
  const std::vector<CandidateRow> cands = s.convergedResults();
  ASSERT_EQ(cands.size(), 2u);  // the infeasible one is not a candidate
  EXPECT_EQ(cands[1].p, (std::vector<double>{1.0, 2.0, 3.0}));
  DatasetRow keep;
  keep.point_id = cands[0].point_id;
  keep.result_id = cands[0].result_id;
  keep.reason = "continuity";
  s.replaceDataset({keep}, 5.0);
  const std::vector<DatasetRow> d = s.dataset();
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].reason, "continuity");
  EXPECT_DOUBLE_EQ(d[0].cost, 4.0);
  EXPECT_DOUBLE_EQ(d[0].ks, 0.1);
  EXPECT_EQ(query("SELECT COUNT(*) FROM training_set"), "1");
  EvaluationRow e;
  e.study = "density";
  e.learner = "knn";
  e.spec = "knn neighbors=5 weights=distance";
  e.axis = "ks";
  e.density = 0.5;
  e.mse = 1e-4;
  e.optimality_loss = std::nan("");
  e.selected = true;
  s.replaceEvaluations({e, e}, 6.0);
  s.replaceEvaluations({e}, 7.0);  // replaces
  const std::vector<EvaluationRow> ev = s.evaluations();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].axis, "ks");
  EXPECT_DOUBLE_EQ(ev[0].mse, 1e-4);
  EXPECT_TRUE(std::isnan(ev[0].optimality_loss));
  EXPECT_TRUE(ev[0].selected);
  EXPECT_FALSE(s.latestModel());
  const std::string bytes("\0\1binary\0model", 15);
  s.saveModel({0, "poly", "poly degree=3", 2e-4, 12, bytes}, 8.0);
  s.saveModel({0, "knn", "knn neighbors=5", 3e-4, 12, bytes + "x"}, 9.0);
  const std::optional<ModelRow> m = s.latestModel();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->learner, "knn");
  EXPECT_EQ(m->bytes, bytes + "x");
}

TEST_F(StoreTest, HeartbeatsKeepAWorkerAlive) {
  Store s(path);
  s.touchWorker("w1", "host", 1, "v", 10.0);
  s.touchWorker("w2", "host", 2, "v", 10.0);
  EXPECT_EQ(s.workersSeenSince(15.0), 0);
  s.workerSeen("w1", 20.0);
  s.workerSeen("unknown", 20.0);  // no row is made
  EXPECT_EQ(s.workersSeenSince(15.0), 1);
  EXPECT_EQ(query("SELECT COUNT(*) FROM worker"), "2");
}

TEST_F(StoreTest, SchemaVersion1IsMigrated) {
  {
    Store s(path);
    s.openSweep(identity(), 0.0);
  }
  // Back to version 1 as an older build left it.
  query("DROP VIEW training_set");
  query("DROP TABLE dataset");
  query("DROP TABLE evaluation");
  query("DROP TABLE model");
  query("DROP TABLE lapsed_lease");
  query("DROP TABLE dropped_message");
  query("DROP INDEX task_by_owner");
  query("ALTER TABLE sweep DROP COLUMN urdf_text");
  query("ALTER TABLE sweep DROP COLUMN urdf_hash");
  query("ALTER TABLE task DROP COLUMN lease_seq");
  query("ALTER TABLE result DROP COLUMN collocation");
  query("UPDATE schema_version SET version = 1");
  ASSERT_EQ(query("SELECT version FROM schema_version"), "1");
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(s.sweep()->urdf_text, "");
  s.openSweep(identity(), 1.0);  // records the robot of a sweep that had none
  EXPECT_EQ(s.sweep()->urdf_text, "<robot/>");
  EXPECT_EQ(s.sweep()->urdf_hash, "urdf-<robot/>");
  EXPECT_EQ(query("SELECT COUNT(*) FROM evaluation"), "0");
  EXPECT_EQ(query("SELECT COUNT(*) FROM lapsed_lease"), "0");
}

TEST_F(StoreTest, SchemaVersion2IsMigratedKeepingItsLeases) {
  {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {1, 2}}});
    lease(s, "w1", 0.0, 10.0);
  }
  query("DROP TABLE lapsed_lease");
  query("DROP TABLE dropped_message");
  query("DROP INDEX task_by_owner");
  query("ALTER TABLE sweep DROP COLUMN urdf_hash");
  query("ALTER TABLE task DROP COLUMN lease_seq");
  query("ALTER TABLE result DROP COLUMN collocation");
  query("UPDATE schema_version SET version = 2");
  EXPECT_THAT([&] { Store r(path, Access::kRead); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("migrates it")));
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(query("SELECT COUNT(*) FROM task WHERE status = 'leased' AND lease_seq IS NOT NULL"), "1");
  EXPECT_EQ(s.sweep()->urdf_hash, "");
  EXPECT_EQ(s.expireLeases(20.0, 3).size(), 1u);
}

TEST_F(StoreTest, ARefineStartsFromTheCollocationItsStartWasSolvedOn) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {1, 2}}});
  const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10);
  ResultRecord ra = result(a, 2.0), rb = result(b, 5.0);
  ra.collocation = {0.125, 0.5, 0.875};
  s.recordResult(ra, 1);
  s.recordResult(rb, 1);  // no added times: stored as an empty blob, not NULL
  const Lease refine = *lease(s, "w1", 2, 10);
  ASSERT_EQ(refine.kind, TaskKind::kRefine);
  EXPECT_EQ(refine.warm_collocation, (std::vector<double>{0.125, 0.5, 0.875}));
  EXPECT_EQ(query("SELECT COUNT(*) FROM result WHERE collocation IS NULL"), "0");
  EXPECT_EQ(query("SELECT length(collocation) FROM result WHERE cost = 5.0"), "0");
}

TEST_F(StoreTest, SchemaVersion3IsMigratedAndOldResultsMeetDenseTolOrStopCounting) {
  {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {1, 2}}});
    const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10);
    ResultRecord ra = result(a, 2.0), rb = result(b, 5.0);
    ra.max_violation_dense = 0.4;  // today's optimum between the knots
    rb.max_violation_dense = 2e-4;
    s.recordResult(ra, 1);
    s.recordResult(rb, 1);
  }
  query("ALTER TABLE result DROP COLUMN collocation");
  query("UPDATE schema_version SET version = 3");
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(query("SELECT COUNT(*) FROM result WHERE collocation IS NULL"), "2");
  EXPECT_EQ(s.bestPerPoint().at(0).cost, 2.0);
  EXPECT_EQ(s.requireDense(1e-3), 1);  // the 0.4 one stops counting as converged
  EXPECT_EQ(s.bestPerPoint().at(0).cost, 5.0);
  EXPECT_EQ(s.requireDense(1e-3), 0);
  // A result with a recorded collocation is judged by its own solver status, not again here.
  const Lease refine = *lease(s, "w1", 2, 10);
  ResultRecord rr = result(refine, 4.0);
  rr.max_violation_dense = 0.5;
  s.recordResult(rr, 3);
  EXPECT_EQ(s.requireDense(1e-3), 0);
}

RolloutPlan rolloutPlan(const std::string& key, double ks, std::optional<std::int64_t> point,
                        const std::string& source = "optimal") {
  RolloutPlan r;
  r.key = key;
  r.ks = ks;
  r.kt = 0.8;
  r.point_id = point;
  r.source = source;
  if (source == "predicted") r.learner = "gpr", r.spec = "gpr nugget=0.01";
  r.steps = 10;
  r.p = {1.0, 2.0, 3.0};
  r.w = {0.5};
  return r;
}

ResultRecord rolloutResult(const Lease& l, bool walked, const std::string& owner = "w1") {
  ResultRecord r;
  r.task_id = l.task_id;
  r.lease_id = l.lease_id;
  r.worker_id = owner;
  r.solver_status = "rollout";
  r.seconds = 2.5;
  RolloutRecord o;
  o.walked = walked;
  if (!walked) o.fell_at_s = 3.25, o.cause = "pitch";
  o.cop_rms = 0.004;
  o.max_torque_ratio = 1.01;
  o.realtime_factor = 3.6;
  r.rollout = o;
  return r;
}

TEST_F(StoreTest, RolloutsArePlannedOncePerSettingsLeasedWithTheirGaitAndStoredOnce) {
  Store s(path);
  const auto sweep = s.openSweep(identity(), 0.0);
  s.planTasks(sweep, {{0.3, 0.8, {1}}});
  const Lease solve = *lease(s, "w1", 0, 10);
  s.recordResult(result(solve, 1.0), 1);  // the point's optimize task: then its refine
  const Lease refine = *lease(s, "w1", 1, 10);
  s.recordResult(result(refine, 1.0), 1);
  ASSERT_TRUE(s.complete());
  const std::int64_t point = s.bestPerPoint().at(0).point_id;
  const std::vector<RolloutPlan> plans{rolloutPlan("optimal point", 0.3, point),
                                       rolloutPlan("off-grid 0", 0.45, std::nullopt, "predicted")};
  EXPECT_EQ(s.planRollouts("h1", "[rollout]\nsteps = 10\n", plans, 2.0), 2);
  EXPECT_EQ(s.planRollouts("h1", "[rollout]\nsteps = 10\n", plans, 3.0), 0) << "a resume adds nothing twice";
  EXPECT_FALSE(s.complete());
  Progress p = s.progress();
  EXPECT_EQ(p.tasks_total, 2) << "the sweep's counters leave rollouts out";
  EXPECT_EQ(p.rollouts_total, 2);
  EXPECT_EQ(p.rollouts_pending, 2);

  const Lease a = *lease(s, "w2", 4, 10);
  EXPECT_EQ(a.kind, TaskKind::kRollout);
  EXPECT_EQ(a.ks, 0.3);
  EXPECT_EQ(a.steps, 10);
  EXPECT_EQ(a.gait_p, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(a.gait_w, (std::vector<double>{0.5}));
  EXPECT_EQ(a.settings_toml, "[rollout]\nsteps = 10\n");
  const Lease b = *lease(s, "w2", 4, 10);
  EXPECT_EQ(b.ks, 0.45) << "a point off the grid has its own task point";

  // A rollout task's result needs a rollout outcome; a solve task's must not carry one.
  ResultRecord bare = rolloutResult(a, true, "w2");
  bare.rollout.reset();
  EXPECT_EQ(s.recordResult(bare, 5).intake, Intake::kRejected);
  EXPECT_EQ(s.progress().rollouts_pending, 1) << "the rejected result ends its lease";
  const Lease a2 = *lease(s, "w2", 5, 10);
  EXPECT_EQ(a2.task_id, a.task_id);
  EXPECT_EQ(s.recordResult(rolloutResult(a2, true, "w3"), 6).intake, Intake::kDropped) << "not the holder";
  EXPECT_EQ(s.recordResult(rolloutResult(a2, true, "w2"), 6).intake, Intake::kCounted);
  EXPECT_EQ(s.recordResult(rolloutResult(a2, true, "w2"), 6).intake, Intake::kDropped) << "a duplicate";
  EXPECT_EQ(s.recordResult(rolloutResult(b, false, "w2"), 7).intake, Intake::kCounted);
  EXPECT_TRUE(s.complete());

  const std::vector<RolloutRow> rows = s.rollouts();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].point_id, point);
  EXPECT_EQ(rows[0].source, "optimal");
  EXPECT_TRUE(rows[0].outcome.walked);
  EXPECT_FALSE(rows[1].point_id.has_value());
  EXPECT_EQ(rows[1].learner, "gpr");
  EXPECT_EQ(rows[1].outcome.cause, "pitch");
  EXPECT_EQ(rows[1].outcome.fell_at_s, 3.25);
  EXPECT_EQ(rows[1].settings_hash, "h1");
  EXPECT_EQ(rows[1].worker_id, "w2");
  EXPECT_EQ(query("SELECT COUNT(*) FROM rollout WHERE walked = 1 AND cause IS NULL AND fell_at_s IS NULL"), "1");
  p = s.progress();
  EXPECT_EQ(p.rollouts_done, 2);
  EXPECT_EQ(p.rollouts_walked, 1);
  const std::vector<RolloutSummaryRow> summary = s.rolloutSummary();
  ASSERT_EQ(summary.size(), 2u);
  EXPECT_EQ(query("SELECT success_rate FROM rollout_summary WHERE source = 'optimal'"), "1.0");

  // Other settings: a new set of rollouts; the old rows stay, with their settings hash.
  EXPECT_EQ(s.planRollouts("h2", "[rollout]\nsteps = 5\n", plans, 8.0), 2);
  EXPECT_EQ(query("SELECT COUNT(*) FROM rollout_request"), "4");
  // And back again before they ran: h2's pending ones are withdrawn, h1's are done already.
  EXPECT_EQ(s.planRollouts("h1", "[rollout]\nsteps = 10\n", plans, 9.0), 0);
  EXPECT_EQ(s.progress().rollouts_pending, 0);
  EXPECT_TRUE(s.complete());
}

TEST_F(StoreTest, ARolloutLogIsKeptOnlyWhereItsRequestAskedForIt) {
  Store s(path);
  const std::int64_t point = sweptPoint(s);
  std::vector<RolloutPlan> plans{rolloutPlan("optimal point", 0.3, point), rolloutPlan("off-grid 0", 0.45, std::nullopt)};
  plans[0].log = true;
  ASSERT_EQ(s.planRollouts("h1", "[rollout]\nsteps = 10\n", plans, 2.0), 2);
  const Lease logged = *lease(s, "w2", 3, 10);
  const Lease plain = *lease(s, "w2", 3, 10);
  EXPECT_TRUE(logged.want_log);
  EXPECT_FALSE(plain.want_log);
  const auto withLog = [&](const Lease& l) {
    ResultRecord r = rolloutResult(l, true, "w2");
    r.rollout->log = {0.0, 0.1, 0.09, 0.002, 0.1, std::nan("")};
    r.rollout->log_dt_s = 0.002;
    r.rollout->sole_heel_x = -0.07;
    r.rollout->sole_toe_x = 0.15;
    return r;
  };
  ASSERT_EQ(s.recordResult(withLog(logged), 4).intake, Intake::kCounted);
  ASSERT_EQ(s.recordResult(withLog(plain), 4).intake, Intake::kCounted);  // a log nobody asked for: not kept
  const std::vector<RolloutLogRow> logs = s.rolloutLogs();
  ASSERT_EQ(logs.size(), 1u);
  EXPECT_EQ(logs[0].ks, 0.3);
  EXPECT_EQ(logs[0].source, "optimal");
  EXPECT_EQ(logs[0].dt_s, 0.002);
  EXPECT_EQ(logs[0].sole_toe_x, 0.15);
  ASSERT_EQ(logs[0].data.size(), 6u);
  EXPECT_EQ(logs[0].data[4], 0.1);
  EXPECT_TRUE(std::isnan(logs[0].data[5]));
  EXPECT_EQ(query("SELECT columns FROM rollout_log"), kRolloutLogColumns);
}

TEST_F(StoreTest, AnAdaptiveRoundAddsItsPointsOnceAndReopensTheSweep) {
  Store s(path);
  const std::int64_t sweep = s.openSweep(identity(), 0.0);
  s.planTasks(sweep, {{0.0, 0.5, {1}}, {1.2, 1.08, {2}}});
  while (const std::optional<Lease> l = lease(s, "w1", 0, 10))  // the starts, then their refines
    ASSERT_EQ(s.recordResult(result(*l, 1.0), 1).intake, Intake::kCounted);
  s.markComplete(sweep, 2.0);
  ASSERT_TRUE(s.complete());
  AdaptiveRoundRow row;
  row.round = 1;
  row.criterion = "violation";
  row.learner = "gpr";
  row.training_points = 2;
  row.held_out_points = 20;
  row.held_out_max_violation = 0.5;
  row.points = 2;
  EXPECT_EQ(s.planRound(sweep, row, {{0.3, 0.7, {11, 12}}, {0.9, 0.9, {13, 14}}}), 2) << "indexes follow the grid's";
  EXPECT_FALSE(s.complete());
  EXPECT_EQ(query("SELECT COUNT(*) FROM sweep WHERE completed_at IS NULL"), "1") << "the sweep is open again";
  const std::vector<PointRow> points = s.points();
  ASSERT_EQ(points.size(), 4u);
  EXPECT_EQ(points[2].origin, "adaptive");
  EXPECT_EQ(points[2].round, 1);
  EXPECT_EQ(points[2].idx, 2);
  EXPECT_EQ(points[3].ks, 0.9);
  EXPECT_EQ(points[0].origin, "grid");
  EXPECT_EQ(query("SELECT COUNT(*) FROM task WHERE status = 'pending' AND kind = 'optimize'"), "4");
  EXPECT_EQ(query("SELECT group_concat(seed) FROM task t JOIN point p ON p.id = t.point_id WHERE p.idx = 3"), "13,14");
  // The same round again is refused, whatever its points: a resume never plans it twice.
  EXPECT_THROW(s.planRound(sweep, row, {{0.5, 0.6, {15}}}), std::logic_error);
  EXPECT_EQ(s.points().size(), 4u);
  // A round that ends the rounds adds no point; a later plan of that round replaces it.
  AdaptiveRoundRow end = row;
  end.round = 2;
  end.points = 0;
  end.stop_reason = "rounds";
  s.planRound(sweep, end, {});
  EXPECT_EQ(s.adaptiveRounds().back().stop_reason, "rounds");
  AdaptiveRoundRow more = row;
  more.round = 2;
  more.points = 1;
  s.planRound(sweep, more, {{0.6, 0.6, {16}}});
  const std::vector<AdaptiveRoundRow> rounds = s.adaptiveRounds();
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_EQ(rounds[1].points, 1);
  EXPECT_EQ(rounds[1].stop_reason, "");
  EXPECT_EQ(*rounds[0].held_out_max_violation, 0.5);
  EXPECT_FALSE(rounds[0].held_out_median_violation.has_value());
  EXPECT_THROW(s.planRound(sweep, [&] { AdaptiveRoundRow r = row; r.points = 3; return r; }(), {}), std::logic_error)
      << "a row must count the points it plans";
  const std::vector<PointSummary> summaries = s.pointSummaries();
  EXPECT_EQ(summaries.back().origin, "adaptive");
  EXPECT_EQ(summaries.back().round, 2);
}

TEST_F(StoreTest, SchemaVersion6IsMigratedAndItsPointsAreTheGrid) {
  {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.8, {1}}, {0.6, 0.8, {2}}});
  }
  for (const char* sql : {"DROP TABLE adaptive_round", "ALTER TABLE point DROP COLUMN origin",
                          "ALTER TABLE point DROP COLUMN round", "UPDATE schema_version SET version = 6"})
    query(sql);
  ASSERT_EQ(query("SELECT COUNT(*) FROM pragma_table_info('point') WHERE name = 'origin'"), "0");
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  const std::vector<PointRow> points = s.points();
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1].origin, "grid");
  EXPECT_EQ(points[1].round, 0);
  EXPECT_TRUE(s.adaptiveRounds().empty());
  query("UPDATE point SET origin = 'elsewhere'");
  EXPECT_EQ(query("SELECT COUNT(*) FROM point WHERE origin = 'grid'"), "2") << "origin is checked";
}

TEST_F(StoreTest, SchemaVersion5IsMigratedWithRolloutLogs) {
  {
    Store s(path);
    const std::int64_t point = sweptPoint(s);
    ASSERT_EQ(s.planRollouts("h1", "[rollout]\nsteps = 10\n", {rolloutPlan("optimal point", 0.3, point)}, 2.0), 1);
  }
  // Version 5: no rollout_request.log, no rollout_log.
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  ASSERT_EQ(sqlite3_exec(db,
                         "ALTER TABLE rollout_request DROP COLUMN log; DROP TABLE rollout_log; "
                         "UPDATE schema_version SET version = 5",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  EXPECT_THROW(Store(path, Access::kRead), std::invalid_argument) << "a reader asks for the migration";
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(query("SELECT COUNT(*) FROM rollout_request WHERE log = 0"), "1") << "old requests keep no log";
  EXPECT_EQ(query("SELECT COUNT(*) FROM rollout_log"), "0");
  const Lease l = *lease(s, "w2", 3, 10);
  EXPECT_EQ(l.kind, TaskKind::kRollout);
  EXPECT_FALSE(l.want_log);
}

TEST_F(StoreTest, ARolloutOutcomeForASolveTaskIsRejected) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.8, {1}}});
  const Lease l = *lease(s, "w1", 0, 10);
  ResultRecord r = result(l, 1.0);
  r.rollout = RolloutRecord{};
  EXPECT_EQ(s.recordResult(r, 1).intake, Intake::kRejected);
}

TEST_F(StoreTest, SchemaVersion4IsMigratedKeepingTasksAndLeases) {
  {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.8, {1, 2}}});
    lease(s, "w1", 0, 100);
  }
  // The version-4 task table: two kinds, every task on a grid point; no rollout tables.
  for (const char* sql :
       {"DROP VIEW progress", "DROP VIEW best_per_point", "DROP VIEW training_set", "DROP VIEW rollout_summary",
        "DROP TABLE rollout", "DROP TABLE rollout_request", "DROP TABLE rollout_settings",
        "CREATE TABLE task4 (id INTEGER PRIMARY KEY, point_id INTEGER NOT NULL REFERENCES point(id), kind TEXT NOT "
        "NULL CHECK (kind IN ('optimize', 'refine')), start_index INTEGER NOT NULL, seed INTEGER NOT NULL, status "
        "TEXT NOT NULL CHECK (status IN ('pending', 'leased', 'done', 'failed')), attempts INTEGER NOT NULL DEFAULT "
        "0, lease_id INTEGER, lease_owner TEXT, lease_expiry REAL, warm_start_result INTEGER, result_id INTEGER, "
        "failure_reason TEXT, lease_seq INTEGER, UNIQUE (point_id, kind, start_index))",
        "INSERT INTO task4 SELECT * FROM task", "DROP TABLE task", "ALTER TABLE task4 RENAME TO task",
        "UPDATE schema_version SET version = 4"})
    query(sql);
  ASSERT_EQ(query("SELECT version FROM schema_version"), "4");
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  const Progress p = s.progress();
  EXPECT_EQ(p.tasks_total, 2);
  EXPECT_EQ(p.tasks_leased, 1) << "the lease survives the rebuild";
  EXPECT_EQ(query("SELECT COUNT(*) FROM progress"), "2");
  EXPECT_EQ(s.planRollouts("h", "[rollout]\n", {rolloutPlan("off-grid 0", 0.4, std::nullopt, "predicted")}, 1.0), 1);
  EXPECT_EQ(s.progress().rollouts_total, 1);
}

TEST_F(StoreTest, StateSurvivesReopening) {
  {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), {{0.3, 0.7, {1, 2}}});
    const Lease l = *lease(s, "w1", 0, 10);
    s.recordResult(result(l, 1.0), 1);
  }
  Store again(path);
  const Progress p = again.progress();
  EXPECT_EQ(p.tasks_done, 1);
  EXPECT_EQ(p.tasks_pending, 1);
  EXPECT_EQ(p.results_total, 1);
}

TEST_F(StoreTest, BatchedCommitsHoldManyResults) {
  Store s(path);
  std::vector<PlannedPoint> points;
  for (int i = 0; i < 100; ++i) points.push_back({0.01 * i, 0.8, {static_cast<std::uint64_t>(i)}});
  s.planTasks(s.openSweep(identity(), 0.0), points);
  std::vector<Lease> leases;
  for (int i = 0; i < 100; ++i) leases.push_back(*lease(s, "w1", 0, 10));
  s.begin();
  for (const Lease& l : leases) s.recordResult(result(l, 1.0, "max_iterations"), 1);
  s.commit();
  EXPECT_EQ(s.progress().tasks_done, 100);
  EXPECT_THROW(s.commit(), std::logic_error);
}

TEST_F(StoreTest, ForeignAndFutureDatabasesAreRefused) {
  query("CREATE TABLE something (x)");
  query("INSERT INTO something VALUES (1)");
  EXPECT_THAT([&] { Store s(path); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("not a gaitsweep database")));
  TearDown();
  { Store s(path); }
  query("UPDATE schema_version SET version = 99");
  EXPECT_THAT([&] { Store s(path); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("schema version 99")));
  EXPECT_THAT([&] { Store s("/nonexistent-dir/x.db"); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("/nonexistent-dir/x.db")));
}

/// The bytes of a file, to show that nothing wrote to it.
std::string bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

TEST_F(StoreTest, ATransactionWhoseBodyThrowsRollsBack) {
  Store s(path);
  const auto sweep = s.openSweep(identity(), 0.0);
  s.planTasks(sweep, {{0.1, 0.6, {1}}});
  const Lease l = *lease(s, "w1", 0, 10);
  s.recordResult(result(l, 4.0), 1);
  DatasetRow good;
  good.point_id = s.convergedResults()[0].point_id;
  good.result_id = s.convergedResults()[0].result_id;
  good.reason = "kept";
  s.replaceDataset({good}, 2.0);
  DatasetRow bad = good;
  bad.point_id = 999;  // no such point: the insert fails after the DELETE and a first insert
  EXPECT_THROW(s.replaceDataset({good, bad}, 3.0), StoreError);
  ASSERT_EQ(s.dataset().size(), 1u) << "the DELETE and the first insert were rolled back";
  EXPECT_EQ(query("SELECT curated_at FROM dataset"), "2.0");
}

TEST_F(StoreTest, AFailureInsideABatchRollsBackTheWholeBatch) {
  Store s(path);
  s.planTasks(s.openSweep(identity(), 0.0), {{0.1, 0.6, {1, 2}}});
  const Lease a = *lease(s, "w1", 0, 10), b = *lease(s, "w1", 0, 10);
  s.begin();
  EXPECT_EQ(s.recordResult(result(a, 1.0), 1).intake, Intake::kCounted);
  DatasetRow bad;
  bad.point_id = 999;
  bad.result_id = 999;
  EXPECT_THROW(s.replaceDataset({bad}, 1.0), StoreError);
  EXPECT_THROW(s.recordResult(result(b, 1.0), 1), StoreError) << "no write after the rollback";
  EXPECT_THROW(s.commit(), StoreError) << "the batch says it was rolled back";
  EXPECT_EQ(query("SELECT COUNT(*) FROM result"), "0") << "the counted result went with the batch";
  EXPECT_EQ(s.progress().tasks_leased, 2);
  s.begin();  // a new batch works again
  EXPECT_EQ(s.recordResult(result(a, 1.0), 2).intake, Intake::kCounted);
  s.commit();
  EXPECT_EQ(query("SELECT COUNT(*) FROM result"), "1");
}

TEST_F(StoreTest, ReadOnlyOpeningNeverWritesAFile) {
  // A foreign SQLite file in rollback-journal mode: its bytes must not change.
  query("CREATE TABLE something (x)");
  query("INSERT INTO something VALUES (1)");
  const std::string before = bytesOf(path);
  EXPECT_THAT([&] { Store r(path, Access::kRead); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("not a gaitsweep database")));
  EXPECT_THAT([&] { Store w(path); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("not a gaitsweep database")));
  EXPECT_EQ(bytesOf(path), before) << "neither reader nor writer converted it to WAL";
  EXPECT_FALSE(std::filesystem::exists(path + ".lock")) << "nor left a lock file beside it";
  TearDown();
  // An empty file (say an empty .urdf given as --db) gets no schema.
  std::ofstream(path).close();
  EXPECT_THAT([&] { Store r(path, Access::kRead); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("empty file")));
  EXPECT_THAT([&] { Store w(path); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("empty file")));
  EXPECT_EQ(std::filesystem::file_size(path), 0u);
  TearDown();
  EXPECT_THAT([&] { Store r(path, Access::kRead); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("does not exist")));
  EXPECT_FALSE(std::filesystem::exists(path)) << "reading does not create";
  // A text file.
  std::ofstream(path) << "<robot name=\"x\"/>\n";
  EXPECT_THAT([&] { Store r(path, Access::kRead); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("not a SQLite database")));
  TearDown();
  // A gaitsweep database: readable, and not one byte of it changes.
  {
    Store w(path);
    w.planTasks(w.openSweep(identity(), 0.0), {{0.1, 0.6, {1}}});
  }
  const std::string db_before = bytesOf(path);
  {
    Store r(path, Access::kRead);
    EXPECT_EQ(r.progress().tasks_total, 1);
    EXPECT_EQ(r.bestPerPoint().size(), 0u);
    EXPECT_THROW(r.markComplete(1, 1.0), std::logic_error);
  }
  EXPECT_EQ(bytesOf(path), db_before);
}

TEST_F(StoreTest, OneWriterPerDatabaseNamingTheHolder) {
  Store first(path);
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  EXPECT_THAT([&] { Store second(path); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::AllOf(
                  ::testing::HasSubstr("in use by another writer"), ::testing::HasSubstr(host),
                  ::testing::HasSubstr("pid " + std::to_string(getpid())))));
  Store reader(path, Access::kRead);  // readers are welcome while it writes
  EXPECT_EQ(reader.schemaVersion(), kSchemaVersion);
}

TEST_F(StoreTest, AKilledWritersLockIsReleased) {
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  if (child == 0) {
    Store s(path);
    s.planTasks(s.openSweep(identity(), 0.0), {{0.1, 0.6, {1, 2, 3}}});  // in the WAL, not checkpointed
    const char c = 'y';
    if (write(ready[1], &c, 1) != 1) _exit(1);
    pause();  // holds the lock until killed
    _exit(0);
  }
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1) << "the child holds the lock";
  EXPECT_THROW(Store s(path), std::invalid_argument) << "held by the child";
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  close(ready[0]);
  close(ready[1]);
  {
    Store reader(path, Access::kRead);  // reads what the killed writer left in its WAL
    EXPECT_EQ(reader.progress().tasks_total, 3);
  }
  Store s(path);  // the kernel released the lock with the process
  EXPECT_EQ(s.progress().tasks_total, 3);
}

TEST_F(StoreTest, ADeletedDatabaseIsNoticed) {
  Store s(path);
  s.openSweep(identity(), 0.0);
  EXPECT_NO_THROW(s.checkFile());
  std::filesystem::remove(path);
  EXPECT_THAT([&] { s.checkFile(); },
              ::testing::ThrowsMessage<StoreError>(::testing::AllOf(::testing::HasSubstr(path),
                                                                    ::testing::HasSubstr("deleted or moved"))));
}

TEST_F(StoreTest, DroppedMessagesAreABoundedSummary) {
  Store s(path);
  for (int i = 0; i < 1000; ++i) s.addDropped("not the lease holder", 3, "peer-" + std::to_string(i), i);
  s.addDropped("ready without handshake", 1, "x", 5.0);
  const std::vector<DroppedCount> d = s.dropped();
  ASSERT_EQ(d.size(), 2u) << "one row per reason";
  EXPECT_EQ(d[0].reason, "not the lease holder");
  EXPECT_EQ(d[0].count, 3000);
  EXPECT_EQ(d[0].last_peer, "peer-999");
}

}  // namespace
}  // namespace gaitsweep::store
