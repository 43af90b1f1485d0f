#include "gaitsweep/gait/global_search.hpp"

namespace gaitsweep::gait {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

std::uint64_t startSeed(std::uint64_t sweep_seed, std::uint64_t point_index,
                        std::uint64_t start_index) {
  return splitmix64(splitmix64(splitmix64(sweep_seed) ^ point_index) ^ start_index);
}

std::vector<std::uint64_t> pointSeeds(std::uint64_t sweep_seed, std::uint64_t point_index, int starts) {
  std::vector<std::uint64_t> seeds;
  for (int k = 0; k < starts; ++k)
    seeds.push_back(startSeed(sweep_seed, point_index, static_cast<std::uint64_t>(k)) & 0x7fffffffffffffffull);
  return seeds;
}

}  // namespace gaitsweep::gait
