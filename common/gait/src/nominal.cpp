#include "gaitsweep/gait/nominal.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/QR>

namespace gaitsweep::gait {
namespace {

using model::Vec2;

/// Direction angle φ of a vector (−sin φ, −cos φ)·L: 0 points straight down, positive
/// backwards, so that dir(R(θ) r) = θ + dir(r).
double dir(const Vec2& v) { return std::atan2(-v.x(), -v.y()); }

struct LegGeometry {
  Vec2 hip;    // hip joint origin in the base frame
  Vec2 knee;   // knee origin in the thigh frame
  Vec2 ankle;  // ankle origin in the shank frame
  double length() const { return knee.norm() + ankle.norm(); }
};

LegGeometry legGeometry(const model::Model& m) {
  return {m.chain[3].origin, m.chain[4].origin, m.chain[5].origin};
}

/// Planar two-link inverse kinematics of one leg with the knee bending forward (q_knee > 0
/// for the default robot). Writes hip, knee, ankle angles for chain joints `hip_k`, ...
void legIK(const model::Model& m, const LegGeometry& g, const Vec2& base, const Vec2& ankle,
           int hip_chain, int knee_chain, int ankle_chain, double ankle_softness,
           Eigen::Matrix<double, 6, 1>& q) {
  const Vec2 hip = base + g.hip;  // base upright
  const Vec2 d = ankle - hip;
  const double D = d.norm();
  const double l1 = g.knee.norm(), l2 = g.ankle.norm();
  if (D >= l1 + l2 || D <= std::abs(l1 - l2)) {
    std::ostringstream s;
    s << "nominal step: hip-ankle distance " << D << " m is outside the leg's reach ("
      << std::abs(l1 - l2) << ", " << l1 + l2 << ") m; lower the stride or set [start] base_height";
    throw std::invalid_argument(s.str());
  }
  const double interior = std::acos((l1 * l1 + l2 * l2 - D * D) / (2 * l1 * l2));
  const double bend = M_PI - interior;
  const double alpha = std::acos((l1 * l1 + D * D - l2 * l2) / (2 * l1 * D));
  const double thigh = dir(d) - alpha - dir(g.knee);
  const double shank = dir(d) - alpha + bend - dir(g.ankle);
  const double foot = 0.0;
  // θ_child = θ_parent + β + s q  ⇒  q = s (θ_child − θ_parent − β).
  const auto angle = [&](int k, double child, double parent) {
    const model::ChainJoint& j = m.chain[k];
    q[j.q_index] = j.axis_sign * (child - parent - j.origin_pitch);
  };
  angle(hip_chain, thigh, 0.0);
  angle(knee_chain, shank, thigh);
  angle(ankle_chain, foot, shank);
  if (ankle_softness > 0.0) {
    // A swinging foot may pitch rather than leave the ankle's range: blend towards a smooth
    // saturation c + h tanh((q − c) / h) inside the range's central 90 %, with weight
    // ankle_softness (zero at lift-off and touchdown, so the foot is flat there).
    const int i = m.chain[ankle_chain].q_index;
    const model::JointLimits& l = m.limits[i];
    const double c = 0.5 * (l.upper + l.lower), h = 0.45 * (l.upper - l.lower);
    const double saturated = c + h * std::tanh((q[i] - c) / h);
    q[i] += ankle_softness * (saturated - q[i]);
  }
}

double minimumJerk(double x) { return x * x * x * (10.0 + x * (-15.0 + 6.0 * x)); }

}  // namespace

double nominalBaseHeight(const model::Model& model, const Task& task,
                         double single_support_ratio, const StartOptions& options) {
  if (options.base_height > 0.0) return options.base_height;
  const double r = single_support_ratio;
  const double dx = 0.5 * task.ks_m * (1.0 - 0.5 * r);
  const double reach = 0.93 * legGeometry(model).length();
  if (dx >= reach) {
    std::ostringstream s;
    s << "nominal step: stride " << task.ks_m << " m needs a hip-ankle reach of " << dx
      << " m; the leg reaches " << reach << " m";
    throw std::invalid_argument(s.str());
  }
  return -model.sole.z + std::sqrt(reach * reach - dx * dx);
}

Eigen::Matrix<double, 6, 1> nominalJointAngles(const model::Model& model, const Task& task,
                                               double single_support_ratio,
                                               const StartOptions& options, double s) {
  const double r = single_support_ratio;
  const double ks = task.ks_m;
  const LegGeometry g = legGeometry(model);
  const double hip_z = nominalBaseHeight(model, task, r, options);
  const Vec2 base(0.5 * ks * (s - 0.5 * r) - g.hip.x(), hip_z - g.hip.y());

  Vec2 swing_ref(0.5 * ks, 0.0);
  if (s < r) {
    const double sigma = s / r;
    const double bump = sigma * (1.0 - sigma);
    swing_ref = Vec2(-0.5 * ks + ks * minimumJerk(sigma), options.swing_apex * 64.0 * bump * bump * bump);
  }
  const Vec2 ankle_offset(0.0, -model.sole.z);  // foot frame origin above its sole point
  Eigen::Matrix<double, 6, 1> q;
  const double bump = s < r ? std::pow(std::sin(M_PI * s / r), 2) : 0.0;
  legIK(model, g, base, ankle_offset, 2, 1, 0, 0.0, q);
  legIK(model, g, base, swing_ref + ankle_offset, 3, 4, 5, bump, q);
  return q;
}

Eigen::VectorXd fitNominalStep(const model::Model& model, const spline::SplineTrajectory& traj,
                               const spline::CyclicSubspace& cyclic, const Task& task,
                               double single_support_ratio, const StartOptions& options) {
  const int J = traj.numJoints();
  const int n = traj.spline().size();
  const int samples = options.fit_samples;
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(samples * J, traj.numParams());
  Eigen::VectorXd target(samples * J);
  spline::BasisRow row;
  for (int i = 0; i < samples; ++i) {
    const double s = static_cast<double>(i) / (samples - 1);
    traj.spline().basis(s, 0, row);
    const Eigen::Matrix<double, 6, 1> q =
        nominalJointAngles(model, task, single_support_ratio, options, s);
    for (int j = 0; j < J; ++j) {
      for (int b = 0; b < row.count; ++b) basis(i * J + j, j * n + row.first + b) = row.value[0][b];
      target[i * J + j] = q[j];
    }
  }
  const Eigen::MatrixXd design = basis * cyclic.P();
  const Eigen::VectorXd rhs = target - basis * cyclic.p0();
  return design.colPivHouseholderQr().solve(rhs);
}

}  // namespace gaitsweep::gait
