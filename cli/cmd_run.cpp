// `gaitsweep run`: the main job. So far it runs the stages that exist: load and validate
// the config and robot, build the spline and its cyclic subspace, the nominal scan (nominal
// step per grid point, fitted, sampled with inverse dynamics, summarized), then the global
// search (seeded starts per grid point, the best converged one refined).

#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/gait/global_search.hpp"
#include "gaitsweep/gait/nominal_scan.hpp"
#include "gaitsweep/model/model.hpp"
#include "progress.hpp"

namespace gaitsweep::cli {
namespace {

nlohmann::json toJson(const gait::ScanRow& r) {
  nlohmann::json j{{"ks", r.task.ks_m}, {"kt", r.task.kt_s}, {"ok", r.ok}};
  if (!r.ok) {
    j["error"] = r.error;
    return j;
  }
  const gait::TrajectorySummary& s = r.summary;
  j.update({{"fit_rms_rad", r.fit_rms},
            {"cyclic_error", r.cyclic_error},
            {"max_torque_ratio", s.max_torque_ratio},
            {"max_velocity_ratio", s.max_velocity_ratio},
            {"max_position_excess_rad", s.max_position_excess},
            {"min_normal_force_N", s.min_normal_force},
            {"min_zmp_margin_m", s.min_zmp_margin},
            {"max_friction_ratio", s.max_friction_ratio},
            {"min_swing_clearance_m", s.min_swing_clearance},
            {"max_placement_error_m", s.max_placement_error}});
  return j;
}

/// Global search over the grid: starts_per_point seeded solves per point, best refined.
nlohmann::json globalSearch(const config::Config& cfg, const model::Model& m,
                            const spline::SplineTrajectory& traj,
                            const spline::CyclicSubspace& cyclic, bool quiet) {
  const std::vector<double> ks = cfg.grid.ks.values(), kt = cfg.grid.kt.values();
  const int total = static_cast<int>(ks.size() * kt.size());
  Progress progress("global search");
  nlohmann::json out = nlohmann::json::array();
  if (!quiet)
    std::printf("\nglobal search: %s cost, %d start(s) per point, sweep seed %llu\n"
                "%6s %6s %-12s %12s %10s %10s %6s %8s\n",
                gait::costName(cfg.sweep.cost), cfg.sweep.starts_per_point,
                static_cast<unsigned long long>(cfg.sweep.seed), "ks_m", "kt_s", "status", "cost",
                "max_viol", "dense", "conv", "seconds");
  int index = 0, solved = 0;
  for (const double s : ks)
    for (const double t : kt) {
      const gait::GaitProblem problem(m, traj, cyclic, cfg.problem, {s, t}, cfg.sweep.cost);
      std::vector<std::uint64_t> seeds;
      for (int k = 0; k < cfg.sweep.starts_per_point; ++k)
        seeds.push_back(gait::startSeed(cfg.sweep.seed, index, k));
      const gait::PointSearch search = gait::searchPoint(problem, cfg.start, seeds);
      int converged = 0;
      double seconds = search.refined.seconds;
      for (const gait::SolveResult& r : search.starts) {
        converged += r.converged();
        seconds += r.seconds;
      }
      const gait::SolveResult* best = search.result();
      nlohmann::json j{{"ks", s}, {"kt", t}, {"starts", search.starts.size()},
                       {"converged_starts", converged}, {"seconds", seconds}};
      if (best) {
        ++solved;
        j.update({{"status", gait::statusName(best->status)},
                  {"refined", best == &search.refined},
                  {"cost", best->score.cost},
                  {"max_violation", best->score.max_violation},
                  {"max_violation_dense", best->score.max_violation_dense},
                  {"p", std::vector<double>(best->p.data(), best->p.data() + best->p.size())},
                  {"w", std::vector<double>(best->w.data(), best->w.data() + best->w.size())}});
      } else {
        j["status"] = "no_converged_start";
      }
      out.push_back(j);
      if (!quiet) {
        if (best)
          std::printf("%6.3f %6.3f %-12s %12.6g %10.2e %10.2e %3d/%-2zu %8.2f\n", s, t,
                      gait::statusName(best->status), best->score.cost,
                      best->score.max_violation, best->score.max_violation_dense, converged,
                      search.starts.size(), seconds);
        else
          std::printf("%6.3f %6.3f %-12s %12s %10s %10s %3d/%-2zu %8.2f\n", s, t, "none", "-",
                      "-", "-", converged, search.starts.size(), seconds);
      }
      progress.update(++index, total);
    }
  if (!quiet) std::printf("%d of %d grid points have an optimal step\n", solved, total);
  return out;
}

}  // namespace

void addRunCommand(CLI::App& app) {
  struct Args {
    std::string config = "configs/default.toml";
    std::string out;
    double dt = 0.001;
    bool json = false;
    bool scan_only = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run the pipeline on a config (so far: robot and spline set-up, the nominal scan "
             "of every grid point, then the global search: seeded solves per point, the best "
             "refined)");
  cmd->add_option("--config", args->config, "Config file")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "Write the scan as CSV to this file");
  cmd->add_option("--dt", args->dt, "Sampling step of the dense evaluation, s")
      ->capture_default_str()
      ->check(CLI::Range(1e-5, 0.1));
  cmd->add_flag("--json", args->json,
                "Print one JSON object: {\"nominal_scan\": [...], \"optimal\": [...]}");
  cmd->add_flag("--scan-only", args->scan_only, "Stop after the nominal scan");
  cmd->callback([args] {
    const config::Config cfg = config::loadConfig(args->config);
    const model::Model m = model::loadModel(cfg.robot.urdf, cfg.robot.gravity);
    const spline::SplineTrajectory traj(
        spline::BSpline(cfg.spline.degree, cfg.spline.control_points), model::kNumJoints);
    const spline::CyclicSubspace cyclic(
        traj, std::vector<int>(m.leg_swap.begin(), m.leg_swap.end()), cfg.spline.cyclic_orders);
    const double rp = cfg.problem.single_support_ratio;

    if (!args->json)
      std::printf("gaitsweep run: robot '%s' (%.1f kg), spline %d x %d (N_SPLINE %d, N_CYCLIC "
                  "%d), grid %d x %d, r_p %.2f\n",
                  m.name.c_str(), m.total_mass, model::kNumJoints, cfg.spline.control_points,
                  traj.numParams(), cyclic.dimension(), cfg.grid.ks.points, cfg.grid.kt.points,
                  rp);
    Progress progress("nominal scan");
    const std::vector<gait::ScanRow> rows = gait::scanNominal(
        m, traj, cyclic, cfg.grid.ks.values(), cfg.grid.kt.values(), rp, cfg.start, args->dt,
        [&](int done, int total) { progress.update(done, total); });

    nlohmann::json all = nlohmann::json::array();
    for (const gait::ScanRow& r : rows) all.push_back(toJson(r));
    if (!args->out.empty()) {
      std::ofstream csv(args->out);
      if (!csv) throw std::invalid_argument("--out: cannot write '" + args->out + "'");
      const char* keys[] = {"ks", "kt", "ok", "fit_rms_rad", "cyclic_error", "max_torque_ratio",
                            "max_velocity_ratio", "max_position_excess_rad",
                            "min_normal_force_N", "min_zmp_margin_m", "max_friction_ratio",
                            "min_swing_clearance_m", "max_placement_error_m"};
      for (std::size_t i = 0; i < std::size(keys); ++i) csv << (i ? "," : "") << keys[i];
      csv << "\n";
      for (const nlohmann::json& r : all) {
        for (std::size_t i = 0; i < std::size(keys); ++i)
          csv << (i ? "," : "") << (r.contains(keys[i]) ? r[keys[i]].dump() : "");
        csv << "\n";
      }
    }
    if (args->json) {
      nlohmann::json optimal = nlohmann::json::array();
      if (!args->scan_only) optimal = globalSearch(cfg, m, traj, cyclic, true);
      std::cout << nlohmann::json{{"nominal_scan", all}, {"optimal", optimal}}.dump(2) << "\n";
      return;
    }
    std::printf("%6s %6s %9s %7s %7s %8s %8s %7s %8s  %s\n", "ks_m", "kt_s", "fit_rad", "tau/max",
                "qd/max", "minFz_N", "zmp_m", "|Fx/Fz|", "clear_m", "within limits");
    int within = 0;
    for (const gait::ScanRow& r : rows) {
      if (!r.ok) {
        std::printf("%6.3f %6.3f  %s\n", r.task.ks_m, r.task.kt_s, r.error.c_str());
        continue;
      }
      const gait::TrajectorySummary& s = r.summary;
      const bool ok = s.max_torque_ratio <= 1 && s.max_velocity_ratio <= 1 &&
                      s.max_position_excess <= 0 && s.min_normal_force > 0 &&
                      s.min_zmp_margin >= 0;
      within += ok;
      std::printf("%6.3f %6.3f %9.2e %7.3f %7.3f %8.1f %8.4f %7.3f %8.4f  %s\n", r.task.ks_m,
                  r.task.kt_s, r.fit_rms, s.max_torque_ratio, s.max_velocity_ratio,
                  s.min_normal_force, s.min_zmp_margin, s.max_friction_ratio,
                  s.min_swing_clearance, ok ? "yes" : "no");
    }
    std::printf("%d of %zu nominal steps are within the torque, velocity, position, contact "
                "and ZMP limits%s\n",
                within, rows.size(),
                args->out.empty() ? "" : (", scan written to " + args->out).c_str());
    if (!args->scan_only) globalSearch(cfg, m, traj, cyclic, false);
  });
}

}  // namespace gaitsweep::cli
