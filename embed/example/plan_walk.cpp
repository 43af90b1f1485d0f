// Plans a walk from a model file through the installed gaitsweep::planner and prints, per
// step, its timing and stance foot, then the planned torques at every step's touchdown.
//   plan_walk MODEL "ks,kt;ks,kt;..."
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <gaitsweep/plan/planner.hpp>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MODEL \"ks,kt;ks,kt;...\"\n", argv[0]);
    return 2;
  }
  std::vector<gaitsweep::gait::Task> steps;
  std::stringstream seq(argv[2]);
  for (std::string item; std::getline(seq, item, ';');) {
    gaitsweep::gait::Task t;
    if (std::sscanf(item.c_str(), "%lf,%lf", &t.ks_m, &t.kt_s) != 2) {
      std::fprintf(stderr, "not ks,kt: '%s'\n", item.c_str());
      return 2;
    }
    steps.push_back(t);
  }
  try {
    const auto predictor = gaitsweep::learn::Predictor::load(argv[1]);
    gaitsweep::plan::Planner planner(predictor);
    planner.reserve(static_cast<int>(steps.size()), predictor.info().kt_max);
    for (const std::string& w : planner.check(steps, false)) std::fprintf(stderr, "warning: %s\n", w.c_str());
    const gaitsweep::plan::WalkPlan& walk = planner.plan(steps);
    std::printf("%zu steps, %zu samples, %.6f s\n", walk.steps.size(), walk.samples.size(), walk.duration());
    for (const auto& s : walk.steps) {
      const auto& touchdown = walk.samples[s.first + static_cast<int>(s.touchdown_s / walk.dt)];
      std::printf("step at %.4f s for %.4f s, stance x %.3f m, %s, tau %.6g %.6g %.6g %.6g %.6g %.6g\n", s.start_s,
                  s.duration_s, s.x0_m, s.blended ? "blended" : "plain", touchdown.tau[0], touchdown.tau[1],
                  touchdown.tau[2], touchdown.tau[3], touchdown.tau[4], touchdown.tau[5]);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
