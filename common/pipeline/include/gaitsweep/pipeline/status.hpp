#pragma once
/// \file
/// A sweep's state as people and scripts read it (`gaitsweep status`, later the dashboard):
/// tasks by state, throughput and ETA, failures, dropped messages; and the best result nearest
/// to a task point.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {

struct SweepStatus {
  store::Progress progress;
  int points_with_best = 0;
  double converged_fraction = 0.0;    //!< of all results
  int workers_alive = 0;              //!< seen in the last kAliveSeconds
  double throughput_per_second = 0.0;  //!< results over the last kThroughputSeconds
  double eta_seconds = -1.0;          //!< 0 when nothing is left; −1 unknown (no recent results)
  bool complete = false;              //!< finished without failures
  bool finished = false;              //!< nothing pending or leased, and no adaptive round to come
  int points_grid = 0, points_adaptive = 0;           //!< planned points by origin
  std::vector<store::AdaptiveRoundRow> adaptive_rounds;  //!< [sweep.adaptive]: each round's row
  bool adaptive_ended = false;        //!< the rounds ended (the last row says why), or there are none
  int seeding_rounds = 0;             //!< neighbour seeding rounds planned ([sweep.seeding])
  int points_best_from_seeding = 0;   //!< points whose best result is a seeding round's refine
  std::vector<store::FailedTask> failed_tasks;
  std::vector<store::DroppedCount> dropped_messages;
  std::string config_hash, urdf_hash;
  std::optional<std::pair<double, double>> best_cost_range;
};

constexpr double kAliveSeconds = 10.0;
constexpr double kThroughputSeconds = 60.0;

/// Reads the whole status in one call (read-only: a Store opened with Access::kRead will do).
SweepStatus sweepStatus(const store::Store& db, double now = store::now());

/// The row nearest to (ks, kt) in the task plane (the first on a tie) and its distance;
/// std::nullopt when `rows` is empty.
std::optional<std::pair<std::size_t, double>> nearest(const std::vector<store::BestRow>& rows, double ks, double kt);

}  // namespace gaitsweep::pipeline
