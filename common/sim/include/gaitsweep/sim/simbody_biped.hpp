#pragma once
/// \file
/// A Simbody multibody model built directly from a URDF (independently of gaitsweep::model),
/// used to check our dynamics and, later, to simulate rollouts.
///
/// Frames: the robot's sagittal x–z plane maps onto Simbody's x–y plane, gravity along −y.
/// The map C: (x, y, z)_robot → (x, z, −y)_simbody is a proper rotation, so a pitch θ about
/// robot +y is a rotation −θ about Simbody +z. The root link is mobilized by
/// MobilizedBody::Planar (q = rotZ, x, y) relative to Ground; every URDF joint is a Pin.

#include <map>
#include <string>

#include <Eigen/Core>
#include <Simbody.h>

namespace gaitsweep::sim {

class SimbodyBiped {
 public:
  /// Throws std::invalid_argument when the URDF does not parse or a joint is not a
  /// revolute joint about ±y.
  SimbodyBiped(const std::string& urdf_text, double gravity);

  SimbodyBiped(const SimbodyBiped&) = delete;
  SimbodyBiped& operator=(const SimbodyBiped&) = delete;

  const SimTK::MultibodySystem& system() const { return system_; }
  SimTK::MultibodySystem& system() { return system_; }
  const SimTK::SimbodyMatterSubsystem& matter() const { return matter_; }
  const SimTK::Force::Gravity& gravity() const { return gravity_; }

  /// The mobilized body of a URDF link.
  const SimTK::MobilizedBody& link(const std::string& name) const;
  /// The root (base) link's Planar mobilizer.
  const SimTK::MobilizedBody::Planar& base() const { return base_; }
  /// The Pin mobilizer of a URDF joint (its child link's body).
  const SimTK::MobilizedBody& joint(const std::string& name) const;
  /// Factor from the robot's joint coordinate to the Pin angle (−1 for axis +y, +1 for −y).
  double pinSign(const std::string& joint_name) const;

  /// Robot-frame vector (x, z) in the sagittal plane as a Simbody vector.
  static SimTK::Vec3 toSim(double x, double z) { return SimTK::Vec3(x, z, 0.0); }
  /// Robot (x, y, z) as a Simbody vector.
  static SimTK::Vec3 toSim3(double x, double y, double z) { return SimTK::Vec3(x, z, -y); }

  /// Sets the base pose and rate: origin (x, z), pitch θ about robot +y, and their rates.
  void setBase(SimTK::State& state, const Eigen::Vector3d& pose_xztheta,
               const Eigen::Vector3d& rate_xztheta) const;
  /// Sets one joint's robot-convention angle and rate.
  void setJoint(SimTK::State& state, const std::string& name, double q, double qd) const;

 private:
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::Gravity gravity_;
  SimTK::MobilizedBody::Planar base_;
  std::map<std::string, SimTK::MobilizedBodyIndex> links_;
  std::map<std::string, SimTK::MobilizedBodyIndex> joints_;
  std::map<std::string, double> pin_sign_;
};

}  // namespace gaitsweep::sim
