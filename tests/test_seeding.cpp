// Neighbour seeding: the rounds' refine tasks start from the neighbours whose best fell in the
// round before, and the rounds end at their count or when no point's best falls.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "gaitsweep/pipeline/seeding.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {
namespace {

struct SeedingTest : ::testing::Test {
  std::string path;
  std::uint64_t next_lease = 1000;
  void SetUp() override {
    path = (std::filesystem::temp_directory_path() /
            ("gaitsweep-seeding-" + std::to_string(std::random_device{}()) + ".db"))
               .string();
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm", ".lock"}) std::filesystem::remove(path + suffix);
  }
  /// Solves every pending task: an optimize start costs its point's `own` cost; a refine at
  /// point index i from a warm start of cost c costs `landscape[{i, c}]` (its own refine: c;
  /// one the landscape does not name: more than both).
  /// Returns the refine tasks solved, as (point index, warm cost).
  std::vector<std::pair<int, double>> drain(store::Store& s, const std::map<std::pair<int, double>, double>& landscape) {
    static const double own[] = {10.0, 20.0, 30.0};
    std::vector<std::pair<int, double>> solved;
    while (const std::optional<store::Lease> l = s.leaseNext("w1", 0.0, 1e9, ++next_lease)) {
      const int i = static_cast<int>(std::lround((l->ks - 0.2) / 0.2));
      double cost = own[i];
      if (l->kind == store::TaskKind::kRefine) {
        const double warm = l->warm_p.at(0);
        const auto found = landscape.find({i, warm});
        const bool own_refine = warm == own[i] && found == landscape.end();
        cost = found != landscape.end() ? found->second : own_refine ? warm : std::max(warm, own[i]) + 1.0;
        if (!own_refine) solved.push_back({i, warm});
      }
      store::ResultRecord r;
      r.task_id = l->task_id;
      r.lease_id = l->lease_id;
      r.worker_id = "w1";
      r.solver_status = "success";
      r.cost = cost;
      r.p = {cost};
      r.w = {0.5};
      s.recordResult(r, 1.0);
    }
    return solved;
  }
};

using Pairs = std::vector<std::pair<int, double>>;

Pairs sorted(Pairs v) {
  std::sort(v.begin(), v.end());
  return v;
}

TEST_F(SeedingTest, RoundsStartFromTheNeighboursWhoseBestFellAndEndWhenNoneFalls) {
  store::Store s(path);
  // Three points on a line, A (0.2) – B (0.4) – C (0.6): each one's neighbours are the others.
  s.planTasks(s.openSweep({"x", "hash-x", "<robot/>", "urdf", "torque", "ipopt"}, 0.0),
              {{0.2, 0.8, {1}}, {0.4, 0.8, {2}}, {0.6, 0.8, {3}}});
  // B's start missed the basin A's found: from A's best, B costs 15; from B's new best C costs
  // 25; nothing else gains.
  const std::map<std::pair<int, double>, double> landscape = {
      {{0, 20.0}, 11.0}, {{0, 30.0}, 12.0}, {{1, 10.0}, 15.0}, {{1, 30.0}, 21.0}, {{2, 20.0}, 30.0},
      {{2, 10.0}, 31.0}, {{0, 15.0}, 10.5}, {{2, 15.0}, 25.0}, {{1, 25.0}, 16.0}};
  EXPECT_TRUE(drain(s, landscape).empty()) << "the grid and its own refines";
  config::Config o;
  o.grid.ks = {0.2, 0.6, 3};
  o.grid.kt = {0.8, 0.8, 1};
  o.sweep.seeding.rounds = 5;

  SeedingRound r = planSeedingRound(s, o);
  EXPECT_EQ(r.round, 1);
  EXPECT_EQ(r.sources, 3);
  EXPECT_EQ(r.tasks, 6) << "every point from each of its two neighbours";
  EXPECT_FALSE(s.complete()) << "the sweep is open again";
  EXPECT_EQ(sorted(drain(s, landscape)), (Pairs{{0, 20.0}, {0, 30.0}, {1, 10.0}, {1, 30.0}, {2, 10.0}, {2, 20.0}}));
  EXPECT_DOUBLE_EQ(s.bestPerPoint().at(1).cost, 15.0);

  r = planSeedingRound(s, o);
  EXPECT_EQ(r.round, 2);
  EXPECT_EQ(r.improved, 1) << "only B's best fell";
  EXPECT_EQ(r.tasks, 2) << "A and C from B's new best";
  EXPECT_EQ(sorted(drain(s, landscape)), (Pairs{{0, 15.0}, {2, 15.0}}));
  EXPECT_DOUBLE_EQ(s.bestPerPoint().at(2).cost, 25.0);

  r = planSeedingRound(s, o);
  EXPECT_EQ(r.round, 3);
  EXPECT_EQ(r.tasks, 2) << "A and B from C's new best";
  drain(s, landscape);

  r = planSeedingRound(s, o);
  EXPECT_EQ(r.tasks, 0);
  EXPECT_EQ(r.round, 3);
  EXPECT_EQ(r.stop, "no_gain");
  EXPECT_TRUE(s.complete());
  // The bests: A's own, B from A's basin, C from B's.
  const std::vector<store::BestRow> best = s.bestPerPoint();
  EXPECT_DOUBLE_EQ(best.at(0).cost, 10.0);
  EXPECT_DOUBLE_EQ(best.at(1).cost, 15.0);
  EXPECT_DOUBLE_EQ(best.at(2).cost, 25.0);
}

TEST_F(SeedingTest, TheRoundsEndAtTheirCountAndAResumeContinuesAfterTheLastPlanned) {
  store::Store s(path);
  s.planTasks(s.openSweep({"x", "hash-x", "<robot/>", "urdf", "torque", "ipopt"}, 0.0),
              {{0.2, 0.8, {1}}, {0.4, 0.8, {2}}, {0.6, 0.8, {3}}});
  const std::map<std::pair<int, double>, double> landscape = {{{1, 10.0}, 15.0}, {{2, 15.0}, 25.0}};
  drain(s, landscape);
  config::Config o;
  o.grid.ks = {0.2, 0.6, 3};
  o.grid.kt = {0.8, 0.8, 1};
  o.sweep.seeding.rounds = 1;
  EXPECT_EQ(planSeedingRound(s, o).round, 1);
  drain(s, landscape);
  SeedingRound r = planSeedingRound(s, o);
  EXPECT_EQ(r.tasks, 0);
  EXPECT_EQ(r.stop, "rounds");
  EXPECT_EQ(r.improved, 1);
  // Allowed one more round, the same database continues with round 2, from B alone.
  o.sweep.seeding.rounds = 2;
  r = planSeedingRound(s, o);
  EXPECT_EQ(r.round, 2);
  EXPECT_EQ(r.tasks, 2);
  EXPECT_THROW(planSeedingRound(s, o), std::logic_error) << "a round whose tasks are pending";
  // A refine task needs a converged result as its warm start and a start index of 1 or more.
  EXPECT_THROW(s.planRefines(1, {{1, 500, 99999}}), std::invalid_argument);
  EXPECT_THROW(s.planRefines(1, {{1, 0, s.bestPerPoint().at(0).result_id}}), std::invalid_argument);
  EXPECT_EQ(s.planRefines(1, {{s.bestPerPoint().at(0).point_id, 2 * kSeedSlots, s.bestPerPoint().at(1).result_id}}), 0)
      << "a planned task is kept as it is";
}

}  // namespace
}  // namespace gaitsweep::pipeline
