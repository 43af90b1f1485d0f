#include "gaitsweep/pipeline/walk.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "gaitsweep/plan/planner.hpp"

namespace gaitsweep::pipeline {
namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

/// "ks,kt" → a task, or "" as the error.
bool parsePair(const std::string& text, gait::Task& out) {
  const auto comma = text.find(',');
  if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos) return false;
  const std::string a = trim(text.substr(0, comma)), b = trim(text.substr(comma + 1));
  if (a.empty() || b.empty()) return false;
  std::size_t ia = 0, ib = 0;
  try {
    out.ks_m = std::stod(a, &ia);
    out.kt_s = std::stod(b, &ib);
  } catch (const std::exception&) {
    return false;
  }
  return ia == a.size() && ib == b.size();
}

/// Replaces the blend of every step that switches gaits by its optimized transition (each
/// distinct switch solved once); one that does not converge at its collocation keeps the blend.
void optimizeTransitions(const polish::Polisher& polisher, plan::Planner& planner, WalkOutcome& out) {
  using Key = std::array<double, 4>;
  std::map<Key, polish::PolishResult> done;
  out.transitions.resize(static_cast<std::size_t>(planner.steps()));
  for (int n = 1; n < planner.steps(); ++n) {
    const plan::StepGait& from = planner.gait(n - 1);
    plan::StepGait& to = planner.gait(n);
    if (plan::sameGait(from, to)) continue;  // no switch
    const Key key{from.task.ks_m, from.task.kt_s, to.task.ks_m, to.task.kt_s};
    auto it = done.find(key);
    if (it == done.end())
      it = done.emplace(key, polisher.transition({key[0], key[1]}, from.p, {key[2], key[3]}, to.p, to.w)).first;
    const polish::PolishResult& r = it->second;
    out.transitions[static_cast<std::size_t>(n)] = r;
    if (r.success || r.status == "dense_infeasible") {
      to.transition_p = r.p;
      to.transition_w = r.x.tail(to.w.size());
    } else {
      char note[240];
      std::snprintf(note, sizeof note,
                    "step %d (ks %g m, kt %g s): the transition from ks %g m, kt %g s did not converge (%s); blending it",
                    n, key[2], key[3], key[0], key[1], r.status.c_str());
      out.warnings.push_back(note);
    }
  }
}

}  // namespace

std::vector<gait::Task> parseSequence(const std::string& text) {
  std::vector<gait::Task> steps;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = text.find(';', start);
    const std::string item = trim(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (!item.empty() || end != std::string::npos) {
      gait::Task t;
      if (!parsePair(item, t))
        throw std::invalid_argument("--sequence: step " + std::to_string(steps.size()) + " is '" + item +
                                    "', not 'ks,kt' (two numbers; steps separated by ';')");
      steps.push_back(t);
    }
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (steps.empty()) throw std::invalid_argument("--sequence: no step (expected \"ks,kt;ks,kt;...\")");
  return steps;
}

std::vector<gait::Task> readSequenceFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("sequence file '" + path + "': cannot open");
  std::vector<gait::Task> steps;
  std::string line;
  int number = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++number;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (!header) {
      std::string h;
      for (const char c : t)
        if (c != ' ' && c != '\t') h += c;
      if (h != "ks,kt")
        throw std::invalid_argument("sequence file '" + path + "': line " + std::to_string(number) +
                                    " must be the header 'ks,kt', not '" + t + "'");
      header = true;
      continue;
    }
    gait::Task task;
    if (!parsePair(t, task))
      throw std::invalid_argument("sequence file '" + path + "': line " + std::to_string(number) + " (step " +
                                  std::to_string(steps.size()) + ") is '" + t + "', not 'ks,kt' (two numbers)");
    steps.push_back(task);
  }
  if (!header) throw std::invalid_argument("sequence file '" + path + "': empty (expected the header 'ks,kt')");
  if (steps.empty()) throw std::invalid_argument("sequence file '" + path + "': no step after the header");
  return steps;
}

WalkOutcome walkSequence(const learn::Predictor& predictor, const std::vector<gait::Task>& steps,
                         const sim::RolloutOptions& rollout, const WalkOptions& o) {
  plan::Planner planner(predictor, {o.dt, o.blend});
  WalkOutcome out;
  out.warnings = planner.check(steps, o.strict);
  const auto start = std::chrono::steady_clock::now();
  planner.predict(steps);
  std::optional<polish::Polisher> polisher;
  if (o.polish || o.optimize_transitions) polisher.emplace(predictor, o.polish_options);
  if (o.polish) {
    std::map<std::pair<double, double>, polish::PolishResult> done;  // each distinct point once
    out.polished.resize(steps.size());
    for (std::size_t n = 0; n < steps.size(); ++n) {
      const auto key = std::make_pair(steps[n].ks_m, steps[n].kt_s);
      auto it = done.find(key);
      if (it == done.end()) it = done.emplace(key, polisher->polish(Eigen::Vector2d(key.first, key.second))).first;
      const polish::PolishResult& r = it->second;
      out.polished[n] = r;
      if (r.success) {
        plan::StepGait& g = planner.gait(static_cast<int>(n));
        g.p = r.p;
        g.w = r.x.tail(predictor.wDim());
      } else {
        char note[200];
        std::snprintf(note, sizeof note, "step %zu (ks %g m, kt %g s): the polish failed (%s); walking the prediction",
                      n, key.first, key.second, r.status.c_str());
        out.warnings.push_back(note);
      }
    }
  }
  if (o.optimize_transitions) optimizeTransitions(*polisher, planner, out);
  out.plan = planner.blend();
  out.plan_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  sim::RolloutRequest request;
  request.log = o.log;
  out.robot = planner.model();
  out.rollout = sim::rollout(out.robot, out.plan, rollout, request);
  return out;
}

}  // namespace gaitsweep::pipeline
