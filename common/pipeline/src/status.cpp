#include "gaitsweep/pipeline/status.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/pipeline/seeding.hpp"

namespace gaitsweep::pipeline {
namespace {

/// Whether the sweep's recorded config asks for adaptive rounds (a coordinator plans the first
/// once the grid is done).
bool adaptiveConfigured(const store::Store& db) {
  const std::optional<store::SweepInfo> sweep = db.sweep();
  if (!sweep) return false;
  try {
    return config::parseConfig(sweep->config_text, ".", "the database's config").sweep.adaptive.enabled();
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

SweepStatus sweepStatus(const store::Store& db, double now) {
  SweepStatus s;
  s.progress = db.progress();
  const store::Progress& p = s.progress;
  const std::vector<store::BestRow> best = db.bestPerPoint();
  s.points_with_best = static_cast<int>(best.size());
  s.converged_fraction = p.results_total ? double(p.results_converged) / p.results_total : 0.0;
  s.workers_alive = db.workersSeenSince(now - kAliveSeconds);
  s.throughput_per_second = db.resultsSince(now - kThroughputSeconds) / kThroughputSeconds;
  const int remaining = p.tasks_pending + p.tasks_leased;
  s.eta_seconds = remaining == 0 ? 0.0 : s.throughput_per_second > 0.0 ? remaining / s.throughput_per_second : -1.0;
  for (const store::PointRow& pt : db.points()) ++(pt.origin == "adaptive" ? s.points_adaptive : s.points_grid);
  s.adaptive_rounds = db.adaptiveRounds();
  s.adaptive_ended = s.adaptive_rounds.empty() ? !adaptiveConfigured(db) : !s.adaptive_rounds.back().stop_reason.empty();
  s.seeding_rounds = seedingRoundsPlanned(db);
  if (s.seeding_rounds > 0) {
    std::map<std::int64_t, int> start_of;  // result → its task's start index
    for (const store::StartCost& c : db.convergedStarts())
      if (c.kind == store::TaskKind::kRefine) start_of[c.result_id] = c.start_index;
    for (const store::BestRow& b : best) {
      const auto it = start_of.find(b.result_id);
      s.points_best_from_seeding += it != start_of.end() && seedingRoundOf(it->second) > 0 ? 1 : 0;
    }
  }
  s.finished = db.complete() && s.adaptive_ended;
  s.complete = s.finished && p.tasks_failed == 0;
  s.failed_tasks = db.failedTasks();
  s.dropped_messages = db.dropped();
  if (const std::optional<store::SweepInfo> sweep = db.sweep()) {
    s.config_hash = sweep->config_hash;
    s.urdf_hash = sweep->urdf_hash;
  }
  if (!best.empty()) {
    const auto [lo, hi] = std::minmax_element(best.begin(), best.end(), [](const store::BestRow& a, const store::BestRow& b) {
      return a.cost < b.cost;
    });
    s.best_cost_range = std::make_pair(lo->cost, hi->cost);
  }
  return s;
}

std::optional<std::pair<std::size_t, double>> nearest(const std::vector<store::BestRow>& rows, double ks, double kt) {
  if (rows.empty()) return std::nullopt;
  std::size_t k = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double d = std::hypot(rows[i].ks - ks, rows[i].kt - kt);
    if (d < best) best = d, k = i;
  }
  return std::make_pair(k, best);
}

}  // namespace gaitsweep::pipeline
