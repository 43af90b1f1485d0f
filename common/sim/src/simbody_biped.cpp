#include "gaitsweep/sim/simbody_biped.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "sole_contact.hpp"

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
  build(urdf_text);
  system_.realizeTopology();
}

SimbodyBiped::SimbodyBiped(const std::string& urdf_text, double gravity, const ContactOptions& contact)
    : matter_(system_), forces_(system_), gravity_(forces_, matter_, -SimTK::YAxis, gravity) {
  build(urdf_text);
  addContact(contact);
  system_.realizeTopology();
  if (tracker_) ground_surface_ = tracker_->getContactSurfaceIndex(SimTK::GroundIndex, 0);
}

void SimbodyBiped::build(const std::string& urdf_text) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_text);
  if (!urdf) throw std::invalid_argument("URDF: parse error");
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  base_ = SimTK::MobilizedBody::Planar(matter_.Ground(), Transform(), toSimBody(*root),
                                       Transform());
  links_[root->name] = base_.getMobilizedBodyIndex();
  const auto noteBox = [&](const urdf::Link& link) {
    if (!link.collision || !link.collision->geometry ||
        link.collision->geometry->type != urdf::Geometry::BOX)
      return;
    const auto& box = static_cast<const urdf::Box&>(*link.collision->geometry);
    // Robot (x, y, z) half lengths → Simbody (x, z, y).
    boxes_[link.name] = {toSimTransform(link.collision->origin),
                         Vec3(box.dim.x / 2, box.dim.z / 2, box.dim.y / 2)};
    if (link.child_joints.empty()) feet_.push_back(link.name);
  };
  noteBox(*root);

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
          noteBox(*child);
          add(*child, pin);
        }
      };
  add(*root, base_);
}

namespace {

std::vector<Vec3> boxCorners(const Transform& pose, const Vec3& half) {
  std::vector<Vec3> out;
  for (int c = 0; c < 8; ++c)
    out.push_back(pose * Vec3(c & 1 ? half[0] : -half[0], c & 2 ? half[1] : -half[1], c & 4 ? half[2] : -half[2]));
  return out;
}

}  // namespace

void SimbodyBiped::addContact(const ContactOptions& o) {
  if (feet_.empty())
    throw std::invalid_argument("URDF: no foot (a leaf link with a <collision> box) for the ground contact");
  control_.emplace(forces_, matter_);
  if (o.model == ContactModel::kAnchored) {
    std::vector<ContactFoot> feet;
    for (const std::string& foot : feet_) {
      const auto& [pose, half] = boxes_.at(foot);
      ContactFoot f{links_.at(foot), boxCorners(pose, half)};
      anchored_foot_[foot] = static_cast<int>(feet.size());
      foot_bodies_[foot] = f.body;
      feet.push_back(std::move(f));
    }
    auto* contact = new AnchoredSoleContact(matter_, forces_, std::move(feet), o);
    anchored_ = contact;
    SimTK::Force::Custom(forces_, contact);  // the force owns the implementation
    contact->addAnchorUpdates(system_, o.friction_update_s);
    return;
  }
  tracker_.emplace(system_);
  contact_.emplace(system_, *tracker_);
  contact_->setTransitionVelocity(o.transition_velocity);
  contact_->setTrackDissipatedEnergy(true);
  const SimTK::ContactMaterial material(o.stiffness, o.dissipation, o.mu_static, o.mu_dynamic, o.mu_viscous);
  // HalfSpace fills x > 0 of its frame; turned by −90° about z it fills y < 0 (normal +y).
  matter_.updGround().updBody().addContactSurface(
      Transform(Rotation(-SimTK::Pi / 2, SimTK::ZAxis)),
      SimTK::ContactSurface(SimTK::ContactGeometry::HalfSpace(), material));
  for (const std::string& foot : feet_) {
    const auto& [pose, half] = boxes_.at(foot);
    SimTK::ContactSurface surface(SimTK::ContactGeometry::Brick(half), material);
    surface.joinClique(SimTK::ContactSurface::createNewContactClique());
    const SimTK::MobilizedBodyIndex body = links_.at(foot);
    matter_.updMobilizedBody(body).updBody().addContactSurface(pose, surface);
    foot_bodies_[foot] = body;
  }
}

double SimbodyBiped::dissipatedEnergy(const SimTK::State& state) const {
  if (anchored_) return anchored_->dissipatedEnergy(state);
  if (!contact_) throw std::logic_error("SimbodyBiped::dissipatedEnergy: the model has no contact");
  return contact_->getDissipatedEnergy(state);
}

std::vector<SimTK::Vec3> SimbodyBiped::soleCorners(const SimTK::State& state, const std::string& foot) const {
  const auto it = boxes_.find(foot);
  if (it == boxes_.end() || !foot_bodies_.count(foot))
    throw std::invalid_argument("Simbody model has no foot '" + foot + "'");
  std::vector<Vec3> out;
  for (const Vec3& station : boxCorners(it->second.first, it->second.second))
    out.push_back(link(foot).findStationLocationInGround(state, station));
  return out;
}

std::vector<std::string> SimbodyBiped::nonFootLinks() const {
  std::vector<std::string> out;
  for (const auto& [name, index] : links_)
    if (!foot_bodies_.count(name)) out.push_back(name);
  return out;
}

GroundReaction SimbodyBiped::reaction(const SimTK::State& state, const std::string& foot) const {
  if (anchored_) {
    const SimTK::Vec3 load = anchored_->footLoad(state, anchored_foot_.at(foot));
    GroundReaction r;
    r.fx = load[0];
    r.fz = load[1];
    r.moment = -load[2];
    return r;
  }
  const SimTK::MobilizedBodyIndex body = foot_bodies_.at(foot);
  const SimTK::ContactSnapshot& active = tracker_->getActiveContacts(state);
  GroundReaction r;
  double moment_sim = 0.0;  // about the origin, Simbody z
  for (int n = 0; n < contact_->getNumContactForces(state); ++n) {
    const SimTK::ContactForce& f = contact_->getContactForce(state, n);
    const SimTK::Contact& c = active.getContactById(f.getContactId());
    double sign = 0.0;  // +1: surface 2 is this foot, −1: surface 1 is
    if (c.getSurface2() != ground_surface_ && tracker_->getMobilizedBody(c.getSurface2()).getMobilizedBodyIndex() == body)
      sign = 1.0;
    else if (c.getSurface1() != ground_surface_ && tracker_->getMobilizedBody(c.getSurface1()).getMobilizedBodyIndex() == body)
      sign = -1.0;
    if (sign == 0.0) continue;
    const SimTK::Vec3 m = sign * f.getForceOnSurface2()[0];
    const SimTK::Vec3 force = sign * f.getForceOnSurface2()[1];
    const SimTK::Vec3& p = f.getContactPoint();
    moment_sim += m[2] + p[0] * force[1] - p[1] * force[0];
    r.fx += force[0];
    r.fz += force[1];
  }
  r.moment = -moment_sim;
  return r;
}

Eigen::Vector3d SimbodyBiped::basePose(const SimTK::State& state) const {
  const Vec3 q = base_.getQ(state);
  return Eigen::Vector3d(q[1], q[2], -q[0]);
}

Eigen::Vector3d SimbodyBiped::baseRate(const SimTK::State& state) const {
  const Vec3 u = base_.getU(state);
  return Eigen::Vector3d(u[1], u[2], -u[0]);
}

double SimbodyBiped::jointAngle(const SimTK::State& state, const std::string& name) const {
  return pinSign(name) * joint(name).getOneQ(state, 0);
}

double SimbodyBiped::jointRate(const SimTK::State& state, const std::string& name) const {
  return pinSign(name) * joint(name).getOneU(state, 0);
}

Eigen::Vector2d SimbodyBiped::linkOrigin(const SimTK::State& state, const std::string& name) const {
  const Vec3 p = link(name).getBodyOriginLocation(state);
  return Eigen::Vector2d(p[0], p[1]);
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

std::unique_ptr<SimTK::Integrator> makeIntegrator(const SimTK::System& system, const RolloutOptions& options) {
  std::unique_ptr<SimTK::Integrator> integ;
  switch (options.integrator) {
    case Integrator::kRungeKuttaMerson: integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system); break;
    case Integrator::kRungeKutta3: integ = std::make_unique<SimTK::RungeKutta3Integrator>(system); break;
    case Integrator::kRungeKuttaFeldberg: integ = std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(system); break;
    case Integrator::kSemiExplicitEuler2: integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system); break;
    case Integrator::kVerlet: integ = std::make_unique<SimTK::VerletIntegrator>(system); break;
  }
  integ->setAccuracy(options.accuracy);
  const double hold = 1.0 / options.controller.control_rate_hz;
  integ->setMaximumStepSize(options.max_step_s > 0.0 ? options.max_step_s : hold);
  return integ;
}

}  // namespace gaitsweep::sim
