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

}  // namespace gaitsweep::config
