#include "gaitsweep/sim/simbody_biped.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

namespace gaitsweep::sim {
namespace {

using SimTK::Mat33;
using SimTK::Rotation;
using SimTK::Transform;
using SimTK::Vec3;

/// C: robot coordinates → Simbody coordinates.
const Mat33& robotToSim() {
  static const Mat33 c(1, 0, 0,  //
                       0, 0, 1,  //
                       0, -1, 0);
  return c;
}

Transform toSimTransform(const urdf::Pose& pose) {
  double qx = 0, qy = 0, qz = 0, qw = 1;
  pose.rotation.getQuaternion(qx, qy, qz, qw);
  const Rotation r_robot(SimTK::Quaternion(qw, qx, qy, qz));
  const Mat33 r_sim = robotToSim() * r_robot.asMat33() * robotToSim().transpose();
  return Transform(Rotation(r_sim),
                   Vec3(pose.position.x, pose.position.z, -pose.position.y));
}

SimTK::Body::Rigid toSimBody(const urdf::Link& link) {
  if (!link.inertial)
    throw std::invalid_argument("URDF: link '" + link.name + "' has no <inertial>");
  const urdf::Inertial& in = *link.inertial;
  const Transform x_com = toSimTransform(in.origin);
  // Central inertia in the inertial frame → link frame → Simbody axes, then about the origin.
  const Mat33 i_inertial(in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz);
  double qx = 0, qy = 0, qz = 0, qw = 1;
  in.origin.rotation.getQuaternion(qx, qy, qz, qw);
  const Mat33 r_robot = Rotation(SimTK::Quaternion(qw, qx, qy, qz)).asMat33();
  const Mat33 i_link_robot = r_robot * i_inertial * r_robot.transpose();
  const Mat33 i_sim = robotToSim() * i_link_robot * robotToSim().transpose();
  const SimTK::Inertia central(SimTK::SymMat33(i_sim(0, 0), i_sim(1, 0), i_sim(1, 1), i_sim(2, 0),
                                               i_sim(2, 1), i_sim(2, 2)));
  const Vec3 com = x_com.p();
  return SimTK::Body::Rigid(
      SimTK::MassProperties(in.mass, com, central.shiftFromMassCenter(com, in.mass)));
}

}  // namespace

SimbodyBiped::SimbodyBiped(const std::string& urdf_text, double gravity)
    : matter_(system_), forces_(system_), gravity_(forces_, matter_, -SimTK::YAxis, gravity) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_text);
  if (!urdf) throw std::invalid_argument("URDF: parse error");
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  base_ = SimTK::MobilizedBody::Planar(matter_.Ground(), Transform(), toSimBody(*root),
                                       Transform());
  links_[root->name] = base_.getMobilizedBodyIndex();

  const std::function<void(const urdf::Link&, SimTK::MobilizedBody&)> add =
      [&](const urdf::Link& parent, SimTK::MobilizedBody& parent_body) {
        for (const auto& joint : parent.child_joints) {
          if (joint->type != urdf::Joint::REVOLUTE || std::abs(joint->axis.x) > 1e-12 ||
              std::abs(joint->axis.z) > 1e-12)
            throw std::invalid_argument("URDF: joint '" + joint->name +
                                        "' is not a revolute joint about ±y");
          const urdf::LinkConstSharedPtr child = urdf->getLink(joint->child_link_name);
          // Pin rotates about z_sim; robot axis ±y is ∓z_sim.
          SimTK::MobilizedBody::Pin pin(parent_body,
                                        toSimTransform(joint->parent_to_joint_origin_transform),
                                        toSimBody(*child), Transform());
          links_[child->name] = pin.getMobilizedBodyIndex();
          joints_[joint->name] = pin.getMobilizedBodyIndex();
          pin_sign_[joint->name] = joint->axis.y > 0 ? -1.0 : 1.0;
          add(*child, pin);
        }
      };
  add(*root, base_);
  system_.realizeTopology();
}

const SimTK::MobilizedBody& SimbodyBiped::link(const std::string& name) const {
  const auto it = links_.find(name);
  if (it == links_.end()) throw std::invalid_argument("Simbody model has no link '" + name + "'");
  return matter_.getMobilizedBody(it->second);
}

const SimTK::MobilizedBody& SimbodyBiped::joint(const std::string& name) const {
  const auto it = joints_.find(name);
  if (it == joints_.end())
    throw std::invalid_argument("Simbody model has no joint '" + name + "'");
  return matter_.getMobilizedBody(it->second);
}

double SimbodyBiped::pinSign(const std::string& joint_name) const {
  const auto it = pin_sign_.find(joint_name);
  if (it == pin_sign_.end())
    throw std::invalid_argument("Simbody model has no joint '" + joint_name + "'");
  return it->second;
}

void SimbodyBiped::setBase(SimTK::State& state, const Eigen::Vector3d& pose,
                           const Eigen::Vector3d& rate) const {
  base_.setQ(state, Vec3(-pose[2], pose[0], pose[1]));
  base_.setU(state, Vec3(-rate[2], rate[0], rate[1]));
}

void SimbodyBiped::setJoint(SimTK::State& state, const std::string& name, double q,
                            double qd) const {
  const double s = pinSign(name);
  const SimTK::MobilizedBody& pin = joint(name);
  pin.setOneQ(state, 0, s * q);
  pin.setOneU(state, 0, s * qd);
}

}  // namespace gaitsweep::sim
