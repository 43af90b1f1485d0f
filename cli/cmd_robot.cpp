// `gaitsweep robot`: load a URDF, validate it and describe the model.

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::cli {

namespace {

nlohmann::json robotJson(const config::Config& cfg, const config::Setup& setup, const std::string& urdf) {
  const model::Model& m = setup.model;
  nlohmann::json j;
  j["name"] = m.name;
  j["urdf"] = urdf;
  j["urdf_hash"] = model::hashHex(m.urdf_text);
  j["total_mass_kg"] = m.total_mass;
  j["gravity"] = m.gravity;
  j["sole"] = {{"heel_x_m", m.sole.heel_x}, {"toe_x_m", m.sole.toe_x}, {"z_m", m.sole.z}};
  for (int i = 0; i < model::kNumJoints; ++i) {
    const model::JointLimits& l = m.limits[i];
    j["joints"].push_back({{"name", m.joint_names[i]}, {"lower_rad", l.lower}, {"upper_rad", l.upper},
                           {"velocity_rad_s", l.velocity}, {"effort_Nm", l.effort}});
  }
  for (const model::BodyInertia& b : m.bodies)
    j["bodies"].push_back({{"link", b.link}, {"mass_kg", b.mass}, {"com_x_m", b.com.x()}, {"com_z_m", b.com.y()},
                           {"iyy_kgm2", b.inertia}});
  j["spline"] = {{"degree", cfg.spline.degree}, {"control_points", cfg.spline.control_points},
                 {"n_spline", setup.trajectory.numParams()}, {"cyclic_orders", cfg.spline.cyclic_orders},
                 {"n_cyclic", setup.cyclic.dimension()}};
  return j;
}

void printRobot(const config::Config& cfg, const config::Setup& setup, const std::string& urdf) {
  const model::Model& m = setup.model;
  std::printf("robot %s  (%s, hash %s)\n", m.name.c_str(), urdf.c_str(), model::hashHex(m.urdf_text).c_str());
  std::printf("  total mass %.2f kg, gravity %.3f m/s^2\n", m.total_mass, m.gravity);
  std::printf("  sole: x in [%.3f, %.3f] m, %.3f m below the ankle\n", m.sole.heel_x, m.sole.toe_x, -m.sole.z);
  std::printf("  %-3s %-14s %9s %9s %9s %9s\n", "q", "joint", "lower", "upper", "vel", "effort");
  for (int i = 0; i < model::kNumJoints; ++i) {
    const model::JointLimits& l = m.limits[i];
    std::printf("  %-3d %-14s %9.3f %9.3f %9.2f %9.1f\n", i, m.joint_names[i].c_str(), l.lower, l.upper, l.velocity,
                l.effort);
  }
  std::printf("  spline: degree %d, %d control points per joint -> N_SPLINE = %d, N_CYCLIC = %d (orders %d)\n",
              cfg.spline.degree, cfg.spline.control_points, setup.trajectory.numParams(), setup.cyclic.dimension(),
              cfg.spline.cyclic_orders);
}

}  // namespace

void addRobotCommand(CLI::App& app) {
  struct Args {
    std::string urdf, config;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "robot", "Validate a robot URDF and describe it (joints in q order, limits, masses, sole)");
  cmd->add_option("--urdf", args->urdf, "URDF file (default: the [robot] urdf of --config)");
  cmd->add_option("--config", args->config, "Config file")->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->callback([args] {
    config::Config cfg;
    if (!args->config.empty()) cfg = config::loadConfig(args->config);
    std::string urdf = args->urdf;
    if (urdf.empty()) urdf = args->config.empty() ? dataFile("models/biped6.urdf") : cfg.robot.urdf;
    cfg.robot.urdf = urdf;
    const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);
    if (args->json) std::cout << robotJson(cfg, *setup, urdf).dump(2) << "\n";
    else printRobot(cfg, *setup, urdf);
  });
}

}  // namespace gaitsweep::cli
