#include "gaitsweep/pipeline/seeding.hpp"

#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include "neighbours.hpp"

namespace gaitsweep::pipeline {
namespace {

/// A point's best result (best_per_point's order) among the starts offered to it.
struct Best {
  std::int64_t result_id = 0;
  double cost = std::numeric_limits<double>::infinity();
  bool refine = false;
  bool found() const { return result_id != 0; }
  void offer(const store::StartCost& s) {
    const bool r = s.kind == store::TaskKind::kRefine;
    if (!found() || store::betterResult(s.cost, r, s.result_id, cost, refine, result_id))
      result_id = s.result_id, cost = s.cost, refine = r;
  }
};

/// Each point's best over the optimize results and the refine results of rounds before `round`
/// (start index below round × kSeedSlots; round 0: the optimize results alone).
std::map<std::int64_t, Best> bestBefore(const std::vector<store::StartCost>& starts, int round) {
  std::map<std::int64_t, Best> best;
  for (const store::StartCost& s : starts)
    if (s.kind == store::TaskKind::kOptimize || seedingRoundOf(s.start_index) < round) best[s.point_id].offer(s);
  return best;
}

}  // namespace

int seedingRoundsPlanned(const store::Store& db) { return seedingRoundOf(db.maxRefineStart()); }

SeedingRound planSeedingRound(store::Store& db, const config::Config& config) {
  const config::SeedingOptions& options = config.sweep.seeding;
  const std::optional<store::SweepInfo> sweep = db.sweep();
  if (!sweep) throw std::invalid_argument("neighbour seeding: the database holds no sweep");
  if (!db.complete())
    throw std::logic_error("neighbour seeding: the sweep has tasks to do; a round is planned once they are done");
  SeedingRound out;
  const int last = seedingRoundsPlanned(db);  // 0: no seeding round yet
  out.round = last;
  const std::vector<store::StartCost> starts = db.convergedStarts();
  const std::map<std::int64_t, Best> now = bestBefore(starts, last + 1);
  // The points the next round starts from: where the last round lowered the best (before
  // round 1, every point with a best).
  std::set<std::int64_t> sources;
  const std::map<std::int64_t, Best> before = bestBefore(starts, last);
  for (const auto& [id, b] : now) {
    const auto was = before.find(id);
    if (last == 0 || was == before.end() || b.cost < was->second.cost * (1.0 - options.min_gain)) sources.insert(id);
  }
  if (last > 0) out.improved = static_cast<int>(sources.size());
  if (last >= options.rounds) {
    out.stop = "rounds";
    return out;
  }
  out.sources = static_cast<int>(sources.size());
  if (out.sources == 0) {
    out.stop = "no_gain";
    return out;
  }
  const std::vector<store::PointRow> points = db.points();
  Eigen::MatrixXd K(static_cast<Eigen::Index>(points.size()), 2);
  for (std::size_t i = 0; i < points.size(); ++i) K.row(static_cast<Eigen::Index>(i)) << points[i].ks, points[i].kt;
  std::vector<store::PlannedRefine> tasks;
  if (points.size() >= 2) {
    // Distances in grid steps: on the grid, a point's neighbours are the points one step away.
    learn::InputScaler steps;
    const auto step = [](const config::GridAxis& a) {
      return a.points > 1 && a.max > a.min ? (a.max - a.min) / (a.points - 1) : 1.0;
    };
    steps.scale << step(config.grid.ks), step(config.grid.kt);
    const Neighbours nb = nearestNeighbours(K, 4, &steps);
    const int round = last + 1;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::vector<int>& of = nb.linked[i];
      for (std::size_t slot = 0; slot < of.size() && slot < static_cast<std::size_t>(kSeedSlots); ++slot) {
        const std::int64_t j = points[static_cast<std::size_t>(of[slot])].id;
        const auto b = now.find(j);
        if (b == now.end() || sources.count(j) == 0) continue;
        tasks.push_back({points[i].id, round * kSeedSlots + static_cast<int>(slot), b->second.result_id});
      }
    }
  }
  if (tasks.empty()) {
    out.stop = "no_neighbour";
    return out;
  }
  out.round = last + 1;
  out.tasks = db.planRefines(sweep->id, tasks);
  return out;
}

}  // namespace gaitsweep::pipeline
