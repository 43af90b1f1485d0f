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

const SolveResult* PointSearch::result() const {
  if (best < 0) return nullptr;
  return refined_ok() && refined.score.cost <= starts[best].score.cost * (1 + 1e-6)
             ? &refined
             : &starts[best];
}

PointSearch searchPoint(const GaitProblem& problem, const StartOptions& start,
                        const std::vector<std::uint64_t>& seeds) {
  PointSearch s;
  s.seeds = seeds;
  for (const std::uint64_t seed : seeds) {
    s.starts.push_back(solve(problem, start, seed));
    const SolveResult& r = s.starts.back();
    if (r.converged() && (s.best < 0 || r.score.cost < s.starts[s.best].score.cost))
      s.best = static_cast<int>(s.starts.size()) - 1;
  }
  if (s.best >= 0) s.refined = refine(problem, s.starts[s.best].x);
  return s;
}

}  // namespace gaitsweep::gait
