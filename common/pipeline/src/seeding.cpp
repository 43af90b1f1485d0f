#include "gaitsweep/pipeline/seeding.hpp"

#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

#include "neighbours.hpp"

namespace gaitsweep::pipeline {
namespace {

/// A point's best result (best_per_point's order) among the starts that pass `counts`.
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
    if (s.kind == store::TaskKind::kOptimize || s.start_index < round * kSeedSlots) best[s.point_id].offer(s);
  return best;
}

}  // namespace

SeedingRound planSeedingRound(store::Store& db, const config::Config& config) {
  const config::SeedingOptions& options = config.sweep.seeding;
  const std::optional<store::SweepInfo> sweep = db.sweep();
  if (!sweep) throw std::invalid_argument("neighbour seeding: the database holds no sweep");
  if (!db.complete())
    throw std::logic_error("neighbour seeding: the sweep has tasks to do; a round is planned once they are done");
  SeedingRound out;
  const int last = db.maxRefineStart() / kSeedSlots;  // 0: no seeding round yet
  out.round = last;
  const std::vector<store::StartCost> starts = db.convergedStarts();
  const std::map<std::int64_t, Best> now = bestBefore(starts, last + 1);
  // Where the last round lowered a point's best (before round 1: every point is a source).
  std::map<std::int64_t, bool> source;
  if (last > 0) {
    const std::map<std::int64_t, Best> before = bestBefore(starts, last);
    for (const auto& [id, b] : now) {
      const auto was = before.find(id);
      const bool fell = was == before.end() || b.cost < was->second.cost * (1.0 - options.min_gain);
      source[id] = fell;
      out.improved += fell ? 1 : 0;
    }
  } else {
    for (const auto& entry : now) source[entry.first] = true;
  }
  if (last >= options.rounds) {
    out.stop = "rounds";
    return out;
  }
  for (const auto& entry : source) out.sources += entry.second ? 1 : 0;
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
        if (b == now.end() || !source[j]) continue;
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
