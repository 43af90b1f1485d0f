// Rollout benchmark: the speed of a Simbody rollout (10 steps of one solved gait) at the
// default settings and at candidate faster ones, and a reference check of those candidates.
// Build Release; run on one core:
//   taskset -c 0 build/bench/gaitsweep-rollout-bench --benchmark_enable_random_interleaving=true
//       # Google Benchmark timings: 3 repetitions of 1 rollout per setting, in random order
//   taskset -c 0 build/bench/gaitsweep-rollout-bench --check          # speed/accuracy study
//       [--ref fixed|relative] [--ref-accuracy 1e-4] [--steps 10] [--gaits quick|full]
//       [--candidates all|a,b,...]
//   taskset -c 0 build/bench/gaitsweep-rollout-bench --once SETTING [--steps N] [--repeat R]
//       # one setting's rollout(s) of the timing gait, printed with the integrator's work
//       # (steps and dynamics evaluations per simulated ms; for perf / valgrind)
//
// Timings (BM_Rollout/<setting>; mean, median, stddev of 3 repetitions of one rollout): the
// gait k_s 0.4 m, k_t 0.8 s (velocity cost) for 10 steps (8 simulated seconds); counters `rtf`
// (simulated seconds per wall second of the whole rollout call: model build + integration),
// `rtf_engine` (RolloutMetrics::realtime_factor) and `walked`.
//
// --check: solves a small gait set, walks every gait at the reference settings (the default
// integrator, Runge–Kutta–Merson, at 10x tighter accuracy: 1e-4) and at every candidate, and
// compares each candidate with the reference gait by gait:
//   verdict: walked, fell and cause must be equal (a fall's time is printed, not compared);
//   metrics (gaits the reference walked): for each gated metric
//     |Δ| <= max(10 % of the reference value, absolute floor)
//   with floors of 1 mm for lengths (cop_rms, cop_max, max_slip, max_touchdown_error,
//   max_base_x_error, max_base_height_error) and 1 mrad for max_pitch_error;
//   max_torque_ratio (floor 0.01) and saturated_fraction (floor 0.005) are reported, not gated.
// --ref relative: each candidate against its own physics (contact and controller options)
// under rkm at the candidate's accuracy / 10, which separates integration error from the
// model change of e.g. transition_velocity 0.1. --ref-accuracy 1e-5 --candidates
// rkm_1e-4,default_rkm_1e-3 checks the reference itself.
// A candidate "agrees" when every gait's verdict and gated metrics agree. The table gives per
// candidate its real-time factor (total simulated / total wall seconds over the set, from the
// rollout's own clock; rtf_cpu per CPU second), its verdict agreement and its worst metric
// deviation. By default --check leaves out the reference-grade and intermediate settings
// (rkm_1e-4, rkm_3e-3), those the timings show no faster than a checked setting of the same
// integrator (rkm_3e-2, rk3_1e-3, rkf_1e-2, verlet_1e-2), and the studies of other physics:
// the sole damping (damping_*) and Simbody's regularized friction as the rollouts ran before
// (stribeck_*, c = 1); compare those with --ref relative --candidates a,b or --candidates all.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/sim/options.hpp"
#include "gaitsweep/sim/rollout.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace {

using namespace gaitsweep;

/// This thread's CPU seconds: the rollout's cost without the time it spent descheduled (the
/// wall-clock real-time factor is the goal's; this one is the steadier on a shared machine).
double cpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

const model::Model& robot() {
  static const model::Model m = model::loadModel(GAITSWEEP_SOURCE_DIR "/models/biped6.urdf");
  return m;
}

// ---------------------------------------------------------------------------------------
// Gaits: solved once per program, as tests/test_helpers.hpp's GaitFixture does.

struct GaitSpec {
  double ks, kt;
  gait::Cost cost;
};

std::string gaitName(const GaitSpec& g) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s ks %.1f kt %.1f", gait::costName(g.cost), g.ks, g.kt);
  return buf;
}

struct SolvedGait {
  GaitSpec spec;
  gait::SolveStatus status = gait::SolveStatus::kInternalError;
  double solve_seconds = 0.0;
  sim::PlannedGait plan;
};

SolvedGait solveGait(const GaitSpec& spec) {
  const model::Model& m = robot();
  const spline::SplineTrajectory traj{spline::BSpline(5, 32), 6};
  const spline::CyclicSubspace cyclic{traj, {3, 4, 5, 0, 1, 2}, 3};
  const gait::ProblemOptions options;
  const gait::StartOptions start;
  const gait::GaitProblem problem(m, traj, cyclic, options, gait::Task{spec.ks, spec.kt}, spec.cost);
  const gait::SolveResult r = gait::solve(problem, start, 1);
  SolvedGait g;
  g.spec = spec;
  g.status = r.status;
  g.solve_seconds = r.seconds;
  if (r.x.size() == problem.numVariables()) g.plan = sim::planGait(problem, r.x);
  return g;
}

/// The gait of the timing benchmarks (the one tests/test_rollout.cpp walks).
const SolvedGait& timingGait() {
  static const SolvedGait g = [] {
    SolvedGait s = solveGait({0.4, 0.8, gait::Cost::kVelocity});
    if (s.status != gait::SolveStatus::kSuccess || s.plan.samples.empty()) {
      std::fprintf(stderr, "timing gait did not solve: %s\n", gait::statusName(s.status));
      std::exit(1);
    }
    return s;
  }();
  return g;
}

std::vector<GaitSpec> gaitSet(const std::string& which) {
  std::vector<GaitSpec> set;
  for (double ks : {0.0, 0.4, 1.2})
    for (double kt : {0.5, 0.8}) set.push_back({ks, kt, gait::Cost::kVelocity});
  set.push_back({0.4, 0.8, gait::Cost::kTorque});
  set.push_back({0.8, 0.6, gait::Cost::kTorque});
  if (which == "full") {
    set.push_back({1.2, 1.0, gait::Cost::kTorque});
    set.push_back({0.8, 1.0, gait::Cost::kVelocity});
  }
  return set;
}

// ---------------------------------------------------------------------------------------
// Settings.

struct Setting {
  std::string name;
  sim::RolloutOptions options;
  bool checked = true;  //!< in --check by default (false: no faster than the defaults in the timings)
};

sim::RolloutOptions with(sim::Integrator integrator, double accuracy) {
  sim::RolloutOptions o;
  o.integrator = integrator;
  o.accuracy = accuracy;
  return o;
}

/// Simbody's regularized friction, as the rollouts ran before the anchored soles (c = 1).
sim::RolloutOptions stribeck(sim::Integrator integrator, double accuracy, double transition_velocity = 0.05) {
  sim::RolloutOptions o = with(integrator, accuracy);
  o.contact.model = sim::ContactModel::kStribeck;
  o.contact.dissipation = 1.0;
  o.contact.transition_velocity = transition_velocity;
  return o;
}

/// The default anchored soles with other damping (c_t, c).
sim::RolloutOptions damped(double friction_damping, double dissipation) {
  sim::RolloutOptions o;
  o.contact.friction_damping = friction_damping;
  o.contact.dissipation = dissipation;
  return o;
}

/// The defaults first, then the candidates. max_step_s stays 0 (= the 1 ms hold) throughout:
/// the control tick is a periodic event every 1 ms, so no integrator step can be longer, and
/// [rollout] rejects max_step_s above the hold. The `stribeck_` settings are the old contact
/// model (other physics: compare them with --ref relative).
std::vector<Setting> settings() {
  using I = sim::Integrator;
  return {
      {"default_rkm_1e-3", sim::RolloutOptions{}},
      {"rkm_1e-4", with(I::kRungeKuttaMerson, 1e-4), false},  // the reference, for --ref-accuracy 1e-5
      {"rkm_3e-3", with(I::kRungeKuttaMerson, 3e-3), false},
      {"rkm_1e-2", with(I::kRungeKuttaMerson, 1e-2)},
      {"rkm_3e-2", with(I::kRungeKuttaMerson, 3e-2), false},
      {"rk3_1e-3", with(I::kRungeKutta3, 1e-3), false},
      {"rk3_1e-2", with(I::kRungeKutta3, 1e-2)},
      {"rkf_1e-2", with(I::kRungeKuttaFeldberg, 1e-2), false},
      {"see2_1e-2", with(I::kSemiExplicitEuler2, 1e-2)},
      {"verlet_1e-2", with(I::kVerlet, 1e-2), false},
      {"damping_ct300_c1", damped(300.0, 1.0), false},  // the ankles chatter on some torque gaits
      {"damping_ct1000_c1", damped(1000.0, 1.0), false},
      {"damping_ct300_c3", damped(300.0, 3.0), false},
      {"stribeck_rkm_1e-3", stribeck(I::kRungeKuttaMerson, 1e-3), false},
      {"stribeck_rkm_1e-2", stribeck(I::kRungeKuttaMerson, 1e-2), false},
      {"stribeck_rk3_1e-2", stribeck(I::kRungeKutta3, 1e-2), false},
      {"stribeck_see2_1e-2", stribeck(I::kSemiExplicitEuler2, 1e-2), false},
      {"stribeck_rkm_1e-3_vt0.1", stribeck(I::kRungeKuttaMerson, 1e-3, 0.1), false},
  };
}

// ---------------------------------------------------------------------------------------
// Google Benchmark timings.

void BM_Rollout(benchmark::State& state, sim::RolloutOptions options) {
  const SolvedGait& g = timingGait();  // solved outside the timed loop
  const model::Model& m = robot();
  options.steps = 10;
  double simulated = 0.0, wall = 0.0, cpu = 0.0, walked = 0.0, engine_rtf = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpuSeconds();
    const sim::RolloutResult r = sim::rollout(m, g.plan, options);
    cpu += cpuSeconds() - c0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    simulated += r.simulated_s;
    walked += r.walked ? 1.0 : 0.0;
    engine_rtf += r.metrics.realtime_factor;
    benchmark::DoNotOptimize(r.metrics.cop_rms);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["rtf"] = wall > 0.0 ? simulated / wall : 0.0;
  state.counters["rtf_cpu"] = cpu > 0.0 ? simulated / cpu : 0.0;
  state.counters["rtf_engine"] = engine_rtf / n;
  state.counters["sim_s"] = simulated / n;
  state.counters["walked"] = walked / n;
}

void registerTimings() {
  for (const Setting& s : settings())
    benchmark::RegisterBenchmark(("BM_Rollout/" + s.name).c_str(), BM_Rollout, s.options)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1)
        ->Repetitions(3)
        ->DisplayAggregatesOnly(true);
}

// ---------------------------------------------------------------------------------------
// The reference check.

struct MetricSpec {
  const char* name;
  double sim::RolloutMetrics::*field;
  double floor;  //!< absolute tolerance floor
  bool gated;
};

const std::vector<MetricSpec>& metricSpecs() {
  static const std::vector<MetricSpec> specs = {
      {"cop_rms", &sim::RolloutMetrics::cop_rms, 1e-3, true},
      {"cop_max", &sim::RolloutMetrics::cop_max, 1e-3, true},
      {"max_pitch_error", &sim::RolloutMetrics::max_pitch_error, 1e-3, true},
      {"max_touchdown_error", &sim::RolloutMetrics::max_touchdown_error, 1e-3, true},
      {"max_slip", &sim::RolloutMetrics::max_slip, 1e-3, true},
      {"max_base_x_error", &sim::RolloutMetrics::max_base_x_error, 1e-3, true},
      {"max_base_height_error", &sim::RolloutMetrics::max_base_height_error, 1e-3, true},
      {"max_torque_ratio", &sim::RolloutMetrics::max_torque_ratio, 1e-2, false},
      {"saturated_fraction", &sim::RolloutMetrics::saturated_fraction, 5e-3, false},
  };
  return specs;
}

constexpr double kRelTol = 0.10;

std::string verdict(const sim::RolloutResult& r) {
  std::ostringstream s;
  if (r.walked) s << "walked";
  else if (r.fell) s << "fell:" << sim::causeName(r.cause) << "@" << r.fell_at_s;
  else s << "failed:" << sim::causeName(r.cause);
  return s.str();
}

/// The verdict: walked, fell and the cause (a fall's time is printed, not compared).
bool sameVerdict(const sim::RolloutResult& a, const sim::RolloutResult& b) {
  return a.walked == b.walked && a.fell == b.fell && a.cause == b.cause;
}

/// |Δ| / max(rel · |ref|, floor): <= 1 agrees.
double deviation(double candidate, double reference, double floor) {
  return std::abs(candidate - reference) / std::max(kRelTol * std::abs(reference), floor);
}

struct Tally {
  int gaits = 0, verdicts_agree = 0, metrics_agree = 0, metrics_compared = 0;
  double simulated = 0.0, wall = 0.0, cpu = 0.0;
  double worst = 0.0;        //!< worst gated deviation (<= 1 agrees)
  std::string worst_where;   //!< metric and gait of it
  double worst_info = 0.0;   //!< worst non-gated deviation
  std::string worst_info_where;
};

void printMetrics(const char* label, const sim::RolloutResult& r) {
  const sim::RolloutMetrics& m = r.metrics;
  std::printf("    %-18s %-22s cop_rms %7.4f cop_max %7.4f pitch %7.4f td %7.4f slip %7.4f x %7.4f z %7.4f "
              "tau %6.3f sat %6.4f rtf %6.2f\n",
              label, verdict(r).c_str(), m.cop_rms, m.cop_max, m.max_pitch_error, m.max_touchdown_error, m.max_slip,
              m.max_base_x_error, m.max_base_height_error, m.max_torque_ratio, m.saturated_fraction,
              m.realtime_factor);
}

/// The reference of a candidate. Fixed: the defaults (rkm, default contact) at `ref_accuracy`.
/// Relative: the candidate's own physics (contact, controller) under rkm at a 10x tighter
/// accuracy than the candidate's, which tells integration error apart from a model change.
sim::RolloutOptions referenceFor(const sim::RolloutOptions& candidate, bool relative, double ref_accuracy) {
  sim::RolloutOptions r;
  if (relative) {
    r = candidate;
    r.integrator = sim::Integrator::kRungeKuttaMerson;
    r.accuracy = candidate.accuracy / 10.0;
    r.max_step_s = 0.0;
  } else {
    r.accuracy = ref_accuracy;
  }
  r.steps = candidate.steps;
  return r;
}

std::string referenceName(const sim::RolloutOptions& r) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "ref_%s_%s_%g", sim::contactModelName(r.contact.model), sim::integratorName(r.integrator),
                r.accuracy);
  return buf;
}

int runCheck(double ref_accuracy, bool relative, int steps, const std::string& which,
             const std::vector<std::string>& only) {
  std::vector<Setting> candidates = settings();
  const bool all = only.size() == 1 && only[0] == "all";
  candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                  [&](const Setting& s) {
                                    if (all) return false;
                                    if (only.empty()) return !s.checked;
                                    return std::find(only.begin(), only.end(), s.name) == only.end();
                                  }),
                   candidates.end());
  for (Setting& s : candidates) s.options.steps = steps;

  if (relative)
    std::printf("reference: each candidate's own contact/controller settings under rkm at its accuracy / 10");
  else
    std::printf("reference: rkm at accuracy %g, defaults otherwise", ref_accuracy);
  std::printf("; %d steps; tolerance |d| <= max(%.0f %% of ref, floor: 1 mm lengths, 1 mrad pitch)\n\n", steps,
              100 * kRelTol);
  const model::Model& m = robot();
  std::map<std::string, Tally> tallies;
  std::map<std::string, std::pair<double, double>> ref_time;  // reference name -> (simulated, wall)
  const auto t_start = std::chrono::steady_clock::now();
  for (const GaitSpec& spec : gaitSet(which)) {
    const SolvedGait g = solveGait(spec);
    std::printf("%s: solve %s (%.2f s)\n", gaitName(spec).c_str(), gait::statusName(g.status), g.solve_seconds);
    if (g.status != gait::SolveStatus::kSuccess || g.plan.samples.empty()) {
      std::printf("    skipped (not converged)\n");
      continue;
    }
    std::map<std::string, sim::RolloutResult> refs;  // this gait's references, by name
    const auto referenceOf = [&](const sim::RolloutOptions& candidate) -> const sim::RolloutResult& {
      const sim::RolloutOptions ro = referenceFor(candidate, relative, ref_accuracy);
      const std::string name = referenceName(ro);
      auto it = refs.find(name);
      if (it != refs.end()) return it->second;
      const sim::RolloutResult r = sim::rollout(m, g.plan, ro);
      ref_time[name].first += r.simulated_s;
      ref_time[name].second += r.seconds;
      printMetrics(name.c_str(), r);
      return refs.emplace(name, r).first->second;
    };
    for (const Setting& s : candidates) {
      const sim::RolloutResult& ref = referenceOf(s.options);
      const double c0 = cpuSeconds();
      const sim::RolloutResult r = sim::rollout(m, g.plan, s.options);
      const double cpu = cpuSeconds() - c0;
      Tally& t = tallies[s.name];
      ++t.gaits;
      t.simulated += r.simulated_s;
      t.wall += r.seconds;
      t.cpu += cpu;
      const bool v = sameVerdict(r, ref);
      t.verdicts_agree += v;
      bool metrics_ok = true;
      std::string flags;
      if (ref.walked) {
        ++t.metrics_compared;
        for (const MetricSpec& ms : metricSpecs()) {
          const double d = deviation(r.metrics.*ms.field, ref.metrics.*ms.field, ms.floor);
          if (ms.gated) {
            if (d > 1.0) {
              metrics_ok = false;
              flags += std::string(" ") + ms.name;
            }
            if (d > t.worst) {
              t.worst = d;
              t.worst_where = std::string(ms.name) + " @ " + gaitName(spec);
            }
          } else if (d > t.worst_info) {
            t.worst_info = d;
            t.worst_info_where = std::string(ms.name) + " @ " + gaitName(spec);
          }
        }
        t.metrics_agree += metrics_ok;
      }
      printMetrics(s.name.c_str(), r);
      if (!v || !metrics_ok) std::printf("      ^ disagrees:%s%s\n", v ? "" : " verdict", flags.c_str());
    }
    std::fflush(stdout);
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  std::printf("\n");
  for (const auto& [name, time] : ref_time)
    std::printf("%s: rtf %.2f\n", name.c_str(), time.second > 0 ? time.first / time.second : 0.0);
  std::printf("\n%-18s %7s %7s %9s %9s %8s  %-6s  %s\n", "setting", "rtf", "rtf_cpu", "verdicts", "metrics", "worst_d", "agrees",
              "worst gated metric (d = |delta| / tolerance)  | worst ungated");
  for (const Setting& s : candidates) {
    const Tally& t = tallies[s.name];
    const bool agrees = t.verdicts_agree == t.gaits && t.metrics_agree == t.metrics_compared;
    std::printf("%-18s %7.2f %7.2f %4d/%-4d %4d/%-4d %8.3f  %-6s  %s | %s %.2f\n", s.name.c_str(),
                t.wall > 0 ? t.simulated / t.wall : 0.0, t.cpu > 0 ? t.simulated / t.cpu : 0.0, t.verdicts_agree, t.gaits, t.metrics_agree,
                t.metrics_compared, t.worst, agrees ? "yes" : "NO", t.worst_where.c_str(),
                t.worst_info_where.c_str(), t.worst_info);
  }
  std::printf("\nrtf: total simulated / total wall seconds over the gaits (the rollout's own clock); rtf_cpu:\n"
              "the same per CPU second of the rollout call (without time spent descheduled)\n");
  std::printf("check took %.1f s (solves included)\n", total);
  return 0;
}

/// One rollout of the timing gait at one setting, repeated `repeat` times (for profilers).
int runOnce(const std::string& name, int steps, int repeat) {
  for (Setting& s : settings()) {
    if (s.name != name) continue;
    s.options.steps = steps;
    const SolvedGait& g = timingGait();
    for (int i = 0; i < repeat; ++i) {
      const sim::RolloutResult r = sim::rollout(robot(), g.plan, s.options);
      printMetrics(s.name.c_str(), r);
      const double ms = 1e3 * r.simulated_s;
      std::printf("    integrator: %ld steps (%.2f per ms), %ld attempted, %ld dynamics evaluations (%.1f per ms, "
                  "%.1f us each)\n",
                  r.integrator_steps, r.integrator_steps / ms, r.integrator_attempts, r.dynamics_evaluations,
                  r.dynamics_evaluations / ms, 1e6 * r.seconds / static_cast<double>(std::max(1L, r.dynamics_evaluations)));
    }
    return 0;
  }
  std::fprintf(stderr, "unknown setting %s\n", name.c_str());
  return 2;
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool check = false;
  std::string once;
  int repeat = 1;
  double ref_accuracy = 1e-4;
  bool relative = false;
  int steps = 10;
  std::string which = "quick";
  std::vector<std::string> only;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--check") check = true;
    else if (a == "--ref-accuracy" && has_value) ref_accuracy = std::atof(argv[++i]);
    else if (a == "--ref" && has_value) {
      const std::string v = argv[++i];
      if (v != "fixed" && v != "relative") ref_accuracy = -1.0;  // rejected below
      relative = v == "relative";
    }
    else if (a == "--once" && has_value) once = argv[++i];
    else if (a == "--repeat" && has_value) repeat = std::atoi(argv[++i]);
    else if (a == "--steps" && has_value) steps = std::atoi(argv[++i]);
    else if (a == "--gaits" && has_value) which = argv[++i];
    else if (a == "--candidates" && has_value) only = splitList(argv[++i]);
    else rest.push_back(argv[i]);
  }
  if (!once.empty()) return runOnce(once, steps, std::max(repeat, 1));
  if (check) {
    if (!(ref_accuracy > 0.0) || steps < 1 || (which != "quick" && which != "full")) {
      std::fprintf(stderr, "usage: %s --check [--ref fixed|relative] [--ref-accuracy A] [--steps N] "
                           "[--gaits quick|full] [--candidates all|a,b]\n", argv[0]);
      return 2;
    }
    return runCheck(ref_accuracy, relative, steps, which, only);
  }
  registerTimings();
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
