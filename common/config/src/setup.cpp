#include "gaitsweep/config/setup.hpp"

namespace gaitsweep::config {

std::unique_ptr<const Setup> makeSetup(const Config& config, const std::string* urdf_text) {
  model::Model m = urdf_text ? model::parseModel(*urdf_text, config.robot.gravity)
                             : model::loadModel(config.robot.urdf, config.robot.gravity);
  spline::SplineTrajectory traj(spline::BSpline(config.spline.degree, config.spline.control_points),
                                model::kNumJoints);
  spline::CyclicSubspace cyclic(traj, std::vector<int>(m.leg_swap.begin(), m.leg_swap.end()),
                                config.spline.cyclic_orders);
  return std::make_unique<const Setup>(Setup{std::move(m), std::move(traj), std::move(cyclic)});
}

Definition fromTexts(const std::string& config_text, const std::string& urdf_text, const std::string& source) {
  Definition d;
  d.config = parseConfig(config_text, ".", source);
  d.urdf_text = urdf_text;
  d.setup = makeSetup(d.config, &d.urdf_text);
  return d;
}

}  // namespace gaitsweep::config
