#pragma once
/// \file
/// Seeds of the global search (paper Sec. V): every grid point is solved from several
/// seeded starts; the sweep coordinator plans them and refines each point's best one.

#include <cstdint>
#include <vector>

namespace gaitsweep::gait {

/// The seed of start `start_index` at grid point `point_index` of a sweep: a SplitMix64 mix
/// of the three, so that seeds are deterministic, distinct and independent of the order in
/// which points are solved.
std::uint64_t startSeed(std::uint64_t sweep_seed, std::uint64_t point_index,
                        std::uint64_t start_index);

/// The seeds of the `starts` starts of point `point_index`: startSeed() of each, kept to 63
/// bits so that they store as SQLite integers. The grid's points and the adaptive rounds'
/// are seeded alike.
std::vector<std::uint64_t> pointSeeds(std::uint64_t sweep_seed, std::uint64_t point_index, int starts);

}  // namespace gaitsweep::gait
