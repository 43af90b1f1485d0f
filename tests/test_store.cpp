// The sweep database: schema, planning, leases, expiry, result intake (counted, stale,
// rejected), the refine hand-off and the views a user queries with sqlite3.

#include <cmath>
#include <filesystem>
#include <random>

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
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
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
  ResultRecord result(const Lease& l, double cost, const std::string& status = "success") {
    ResultRecord r;
    r.task_id = l.task_id;
    r.lease_id = l.lease_id;
    r.worker_id = "w1";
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
  EXPECT_EQ(query("SELECT version FROM schema_version"), "2");
  for (const char* name : {"sweep", "point", "task", "result", "worker", "dataset", "evaluation", "model", "progress",
                           "best_per_point", "training_set"})
    EXPECT_EQ(query(std::string("SELECT COUNT(*) FROM sqlite_master WHERE name = '") + name + "'"), "1")
        << name;
}

TEST_F(StoreTest, SweepResumesOnlyWithTheSameConfig) {
  Store s(path);
  const auto id = s.openSweep("a = 1", "hash-a", "velocity", "ipopt", 1.0);
  EXPECT_EQ(s.openSweep("a = 1", "hash-a", "velocity", "ipopt", 2.0), id);
  EXPECT_THAT([&] { s.openSweep("a = 2", "hash-b", "velocity", "ipopt", 3.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::AllOf(::testing::HasSubstr("hash-a"), ::testing::HasSubstr("hash-b"))));
}

TEST_F(StoreTest, PlanningIsIdempotent) {
  Store s(path);
  const auto id = s.openSweep("x", "h", "velocity", "ipopt", 0.0);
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
  s.planTasks(s.openSweep("x", "h", "velocity", "ipopt", 0.0), {{0.3, 0.7, {11}}});
  s.touchWorker("w1", "host", 42, "test", 0.0);
  const std::optional<Lease> l = s.leaseNext("w1", 0.0, 10.0);
  ASSERT_TRUE(l);
  EXPECT_EQ(l->seed, 11u);
  EXPECT_FALSE(s.leaseNext("w2", 0.0, 10.0)) << "a leased task is not handed out again";
  EXPECT_EQ(s.recordResult(result(*l, 5.0), 1.0), Intake::kCounted);
  EXPECT_EQ(s.recordResult(result(*l, 5.0), 1.1), Intake::kStale) << "a duplicate never counts";
  EXPECT_EQ(s.progress().tasks_done, 1);
  EXPECT_EQ(query("SELECT COUNT(*) FROM result"), "2");
  EXPECT_EQ(query("SELECT SUM(counted) FROM result"), "1");
  EXPECT_EQ(query("SELECT tasks_done FROM worker WHERE id = 'w1'"), "1");
}

TEST_F(StoreTest, UnknownTasksAndRejectedResultsAreRecordedWithAReason) {
  Store s(path);
  s.planTasks(s.openSweep("x", "h", "velocity", "ipopt", 0.0), {{0.3, 0.7, {11}}});
  const Lease l = *s.leaseNext("w1", 0.0, 10.0);
  ResultRecord unknown = result(l, 1.0);
  unknown.task_id = 999;
  EXPECT_EQ(s.recordResult(unknown, 1.0), Intake::kRejected);
  EXPECT_EQ(s.recordResult(result(l, NAN), 1.0, "non-finite cost"), Intake::kRejected);
  EXPECT_EQ(s.progress().tasks_leased, 1) << "a rejected result leaves the task leased";
  EXPECT_EQ(query("SELECT rejected_reason FROM result WHERE task_id = 999"), "unknown task 999");
  EXPECT_EQ(query("SELECT COUNT(*) FROM result WHERE rejected_reason = 'non-finite cost'"), "1");
}

TEST_F(StoreTest, ExpiredLeasesReturnThenFailAfterMaxAttempts) {
  Store s(path);
  s.planTasks(s.openSweep("x", "h", "velocity", "ipopt", 0.0), {{0.3, 0.7, {11}}});
  const Lease first = *s.leaseNext("w1", 0.0, 1.0);
  EXPECT_EQ(s.expireLeases(0.5, 3), 0) << "not yet expired";
  EXPECT_TRUE(s.renewLease(first.task_id, first.lease_id, 2.0));
  EXPECT_EQ(s.expireLeases(2.5, 3), 1);
  EXPECT_EQ(s.progress().tasks_pending, 1);
  EXPECT_FALSE(s.renewLease(first.task_id, first.lease_id, 9.0)) << "the old lease is gone";
  const Lease second = *s.leaseNext("w2", 3.0, 4.0);
  EXPECT_NE(second.lease_id, first.lease_id);
  EXPECT_EQ(s.recordResult(result(first, 1.0), 3.5), Intake::kStale) << "late result of a lost lease";
  EXPECT_EQ(s.progress().tasks_leased, 1);
  EXPECT_EQ(s.expireLeases(5.0, 3), 1);
  s.leaseNext("w3", 5.0, 6.0);
  EXPECT_EQ(s.expireLeases(7.0, 3), 1);
  const Progress p = s.progress();
  EXPECT_EQ(p.tasks_failed, 1);
  EXPECT_EQ(p.tasks_pending, 0);
  EXPECT_THAT(query("SELECT failure_reason FROM task"), ::testing::HasSubstr("lease expired 3"));
  EXPECT_TRUE(s.complete());
}

TEST_F(StoreTest, ARefineTaskFollowsThePointsStartsFromTheBestConvergedOne) {
  Store s(path);
  s.planTasks(s.openSweep("x", "h", "velocity", "ipopt", 0.0), {{0.3, 0.7, {1, 2, 3}}});
  const Lease a = *s.leaseNext("w", 0, 10), b = *s.leaseNext("w", 0, 10), c = *s.leaseNext("w", 0, 10);
  s.recordResult(result(a, 7.0), 1);
  s.recordResult(result(b, 3.0), 1);
  EXPECT_FALSE(s.leaseNext("w", 1, 10)) << "no refine before every start is done";
  s.recordResult(result(c, 1.0, "max_iterations"), 1);  // lowest cost but not converged
  const std::optional<Lease> refine = s.leaseNext("w", 2, 10);
  ASSERT_TRUE(refine);
  EXPECT_EQ(refine->kind, TaskKind::kRefine);
  EXPECT_EQ(refine->warm_p, (std::vector<double>{1.0, 2.0, 3.0})) << "warm start from cost 3";
  EXPECT_EQ(refine->warm_w, (std::vector<double>{0.25, 0.5}));
  EXPECT_EQ(s.recordResult(result(*refine, 2.9), 3), Intake::kCounted);
  EXPECT_TRUE(s.complete());
  const std::vector<BestRow> best = s.bestPerPoint();
  ASSERT_EQ(best.size(), 1u);
  EXPECT_EQ(best[0].kind, "refine");
  EXPECT_DOUBLE_EQ(best[0].cost, 2.9);
  EXPECT_EQ(query("SELECT COUNT(*) FROM best_per_point"), "1");
  EXPECT_EQ(query("SELECT tasks FROM progress WHERE kind = 'refine' AND status = 'done'"), "1");
}

TEST_F(StoreTest, BestPerPointPrefersRefinedAndIgnoresUnconverged) {
  Store s(path);
  s.planTasks(s.openSweep("x", "h", "velocity", "ipopt", 0.0), {{0.0, 0.5, {1}}, {0.6, 0.8, {2}}});
  const Lease a = *s.leaseNext("w", 0, 10), b = *s.leaseNext("w", 0, 10);
  s.recordResult(result(a, 4.0), 1);
  s.recordResult(result(b, 9.0, "infeasible"), 1);
  // Point 1 has a refine task; point 2 has no converged start, so no refine and no best.
  const Lease r = *s.leaseNext("w", 2, 10);
  s.recordResult(result(r, 4.5), 3);  // refined preferred even if its cost is higher
  const std::vector<BestRow> best = s.bestPerPoint();
  ASSERT_EQ(best.size(), 1u);
  EXPECT_DOUBLE_EQ(best[0].ks, 0.0);
  EXPECT_EQ(best[0].kind, "refine");
  EXPECT_TRUE(s.complete());
}

TEST_F(StoreTest, DatasetEvaluationsAndModelsRoundTrip) {
  Store s(path);
  const auto sweep = s.openSweep("x", "h", "velocity", "ipopt", 0.0);
  s.recordRobot(sweep, "<robot/>");
  s.recordRobot(sweep, "<other/>");  // recorded once
  EXPECT_EQ(s.sweep()->urdf_text, "<robot/>");
  s.planTasks(sweep, {{0.1, 0.6, {1, 2}}, {0.5, 0.9, {3}}});
  const Lease a = *s.leaseNext("w", 0, 10), b = *s.leaseNext("w", 0, 10), c = *s.leaseNext("w", 0, 10);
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
    s.openSweep("x", "h", "velocity", "ipopt", 0.0);
  }
  // Back to version 1 as an older build left it.
  query("DROP VIEW training_set");
  query("DROP TABLE dataset");
  query("DROP TABLE evaluation");
  query("DROP TABLE model");
  query("ALTER TABLE sweep DROP COLUMN urdf_text");
  query("UPDATE schema_version SET version = 1");
  ASSERT_EQ(query("SELECT version FROM schema_version"), "1");
  Store s(path);
  EXPECT_EQ(s.schemaVersion(), 2);
  EXPECT_EQ(s.sweep()->urdf_text, "");
  s.recordRobot(s.sweep()->id, "<robot/>");
  EXPECT_EQ(s.sweep()->urdf_text, "<robot/>");
  EXPECT_EQ(query("SELECT COUNT(*) FROM evaluation"), "0");
}

TEST_F(StoreTest, StateSurvivesReopening) {
  {
    Store s(path);
    s.planTasks(s.openSweep("x", "h", "velocity", "ipopt", 0.0), {{0.3, 0.7, {1, 2}}});
    const Lease l = *s.leaseNext("w", 0, 10);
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
  s.planTasks(s.openSweep("x", "h", "velocity", "synthetic", 0.0), points);
  std::vector<Lease> leases;
  for (int i = 0; i < 100; ++i) leases.push_back(*s.leaseNext("w", 0, 10));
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

}  // namespace
}  // namespace gaitsweep::store
