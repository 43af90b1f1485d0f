#pragma once
/// \file
/// Neighbour seeding ([sweep.seeding]): rounds of refine tasks that solve every point again from
/// its neighbours' best results, so that a cheaper basin that one point's seeded starts found
/// spreads to the points whose own starts missed it. The grid's global search leaves many
/// points on a dearer local minimum: on the paper's torque grid (8 starts per point), one round
/// lowered the best of 120 of 242 points by more than 0.1 % (77 by more than 1 %, up to 8.6 %).
///
/// A round's tasks are refine tasks (the worker's refine from a warm start, on the warm
/// start's collocation) with start index round × kSeedSlots + slot, slot the neighbour's place
/// in the point's neighbour list; start index 0 stays the refine of the point's own best start.
/// So the rounds are read back from the database alone, and a resumed sweep continues after
/// the last planned round.

#include <string>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {

constexpr int kSeedSlots = 64;  //!< start indexes per round: round r's are [r × 64, r × 64 + 63]

/// The seeding round a refine task's start index belongs to (0: the point's own refine).
constexpr int seedingRoundOf(int start_index) { return start_index / kSeedSlots; }
/// The seeding rounds planned in `db` so far (0: none).
int seedingRoundsPlanned(const store::Store& db);

struct SeedingRound {
  int round = 0;      //!< the round planned, or the last one when the rounds end
  int tasks = 0;      //!< refine tasks planned (0 when the rounds end)
  int sources = 0;    //!< points whose best the round starts from (all points in round 1)
  int improved = 0;   //!< points whose best fell by more than min_gain in the last round
  std::string stop;   //!< why the rounds end: "rounds", "no_gain", "no_neighbour" ("" when planned)
};

/// Plans the next round of neighbour seeding, or tells why the rounds end. Each point gets a
/// refine task from the best result of each neighbour (the 4 nearest in grid steps of the
/// config's grid, so on the grid the points one step away, and the edges that join islands)
/// whose best fell by more than `[sweep.seeding] min_gain` in the last round (in round 1, from
/// every neighbour that has a best); the rounds end after `[sweep.seeding] rounds`. Throws std::logic_error while
/// the sweep has pending or leased tasks (a round is planned once the last one is done).
SeedingRound planSeedingRound(store::Store& db, const config::Config& config);

}  // namespace gaitsweep::pipeline
