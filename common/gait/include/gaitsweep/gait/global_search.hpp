#pragma once
/// \file
/// Global search at one task point (paper Sec. V): solves from several seeded starts, keeps
/// the best converged one and re-solves it with the refinement tolerance.

#include <cstdint>
#include <vector>

#include "gaitsweep/gait/solver.hpp"

namespace gaitsweep::gait {

/// The seed of start `start_index` at grid point `point_index` of a sweep: a SplitMix64 mix
/// of the three, so that seeds are deterministic, distinct and independent of the order in
/// which points are solved.
std::uint64_t startSeed(std::uint64_t sweep_seed, std::uint64_t point_index,
                        std::uint64_t start_index);

struct PointSearch {
  std::vector<std::uint64_t> seeds;
  std::vector<SolveResult> starts;  //!< one per seed
  int best = -1;                    //!< index of the lowest-cost converged start, -1 if none
  SolveResult refined;              //!< refine() of the best start (when best ≥ 0)
  bool refined_ok() const {
    return best >= 0 && (refined.status == SolveStatus::kSuccess ||
                         refined.status == SolveStatus::kAcceptable);
  }
  /// The result to keep: the refined one when it converged, else the best start.
  const SolveResult* result() const;
};

/// Solves from every seed, then refines the best converged start.
PointSearch searchPoint(const GaitProblem& problem, const StartOptions& start,
                        const std::vector<std::uint64_t>& seeds);

}  // namespace gaitsweep::gait
