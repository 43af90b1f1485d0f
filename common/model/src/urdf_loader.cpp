// URDF → Model: parsing with urdfdom and validation of the planar-biped structure.

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "gaitsweep/model/model.hpp"

namespace gaitsweep::model {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("URDF: " + what);
}

std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

/// Collects urdfdom's console_bridge messages during one parse, so that a failed parse
/// reports urdfdom's own reason (which names the element) instead of printing it.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() { console_bridge::useOutputHandler(this); }
  ~CapturedLog() override { console_bridge::restorePreviousOutputHandler(); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!errors_.empty()) errors_ += "; ";
      errors_ += text;
    }
  }
  const std::string& errors() const { return errors_; }

 private:
  std::string errors_;
};

/// Pitch of a URDF rotation; fails if it also rolls or yaws.
double pitchOnly(const urdf::Rotation& rot, const std::string& where) {
  double roll = 0, pitch = 0, yaw = 0;
  rot.getRPY(roll, pitch, yaw);
  if (std::abs(roll) > 1e-9 || std::abs(yaw) > 1e-9)
    fail(where + ": origin rpy (" + num(roll) + " " + num(pitch) + " " + num(yaw) +
         ") rotates out of the sagittal plane; only a pitch (y) rotation is allowed");
  return pitch;
}

// Physical ranges of what a URDF may say (a typo such as 1e308 or -1 is refused, naming it).
constexpr double kMaxMass = 1e4;       // kg per link
constexpr double kMaxInertia = 1e4;    // kg m² per entry
constexpr double kMaxLength = 10.0;    // m for origins, centres of mass and boxes
constexpr double kMaxAngle = 6.283185307179586;  // rad for joint limits (2 pi)
constexpr double kMaxVelocity = 1e3;   // rad/s
constexpr double kMaxEffort = 1e5;     // N m

void requireLength(double v, const std::string& what) {
  if (!std::isfinite(v) || std::abs(v) > kMaxLength)
    fail(what + " is " + num(v) + "; it must be a finite length within [-10, 10] m");
}

BodyInertia readInertia(const urdf::Link& link) {
  if (!link.inertial)
    fail("link '" + link.name + "' has no <inertial>: mass and inertia are required");
  const urdf::Inertial& in = *link.inertial;
  if (!(in.mass > 0.0) || !std::isfinite(in.mass))
    fail("link '" + link.name + "' has mass " + num(in.mass) + "; it must be positive");
  if (in.mass > kMaxMass)
    fail("link '" + link.name + "' has mass " + num(in.mass) + " kg; it must be in (0, 10000] kg");
  requireLength(in.origin.position.x, "link '" + link.name + "' inertial origin x");
  requireLength(in.origin.position.z, "link '" + link.name + "' inertial origin z");
  const std::pair<const char*, double> entries[] = {{"ixx", in.ixx}, {"ixy", in.ixy}, {"ixz", in.ixz},
                                                    {"iyy", in.iyy}, {"iyz", in.iyz}, {"izz", in.izz}};
  for (const auto& [name, v] : entries)
    if (!std::isfinite(v) || std::abs(v) > kMaxInertia)
      fail("link '" + link.name + "' has inertia " + name + " " + num(v) +
           "; entries must be finite, within [-10000, 10000] kg m^2");
  for (const auto& [name, v] : {entries[0], entries[3], entries[5]})
    if (v < 0.0) fail("link '" + link.name + "' has inertia " + name + " " + num(v) + "; a moment of inertia is >= 0");
  // I_yy of the inertia tensor rotated from the inertial frame into the link frame.
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  double qx = 0, qy = 0, qz = 0, qw = 1;
  in.origin.rotation.getQuaternion(qx, qy, qz, qw);
  const Eigen::Matrix3d rot = Eigen::Quaterniond(qw, qx, qy, qz).toRotationMatrix();
  const double iyy = (rot * inertia * rot.transpose())(1, 1);
  if (!(iyy > 0.0) || !std::isfinite(iyy))
    fail("link '" + link.name + "' has inertia iyy " + num(iyy) + "; it must be positive");
  const Eigen::Vector3d principal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia).eigenvalues();
  const double tol = 1e-9 * std::max(1.0, principal.cwiseAbs().maxCoeff());
  if (principal.minCoeff() < -tol || principal[0] + principal[1] < principal[2] - tol)
    fail("link '" + link.name + "' has an inertia tensor with principal moments (" + num(principal[0]) + " " +
         num(principal[1]) + " " + num(principal[2]) +
         "); a physical one has none negative and each at most the sum of the other two");
  BodyInertia b;
  b.link = link.name;
  b.mass = in.mass;
  b.com = Vec2(in.origin.position.x, in.origin.position.z);
  b.inertia = iyy;
  return b;
}

struct LegJoints {
  std::array<const urdf::Joint*, kJointsPerLeg> joints{};  // hip, knee, ankle
  std::array<const urdf::Link*, kJointsPerLeg> links{};    // thigh, shank, foot
};

void checkJoint(const urdf::Joint& j) {
  if (j.type != urdf::Joint::REVOLUTE) {
    static const char* const kTypes[] = {"unknown", "revolute", "continuous", "prismatic",
                                         "floating", "planar", "fixed"};
    const int t = static_cast<int>(j.type);
    fail("joint '" + j.name + "' has type '" + (t >= 0 && t <= 6 ? kTypes[t] : "?") +
         "'; every joint of a planar biped must be revolute about y");
  }
  const urdf::Vector3& ax = j.axis;
  const double norm = std::sqrt(ax.x * ax.x + ax.y * ax.y + ax.z * ax.z);
  if (!(norm > 0.0) || std::abs(ax.x) > 1e-9 * norm || std::abs(ax.z) > 1e-9 * norm)
    fail("joint '" + j.name + "' has axis (" + num(ax.x) + " " + num(ax.y) + " " + num(ax.z) +
         "), not a pitch axis; expected (0 1 0) or (0 -1 0)");
  if (!j.limits) fail("joint '" + j.name + "' has no <limit>");
  const urdf::JointLimits& l = *j.limits;
  for (const auto& [name, v] : {std::pair<const char*, double>{"lower", l.lower}, {"upper", l.upper}})
    if (!std::isfinite(v) || std::abs(v) > kMaxAngle)
      fail("joint '" + j.name + "' has limit " + name + " " + num(v) + "; it must be an angle within [-2 pi, 2 pi] rad");
  if (!std::isfinite(l.velocity) || l.velocity > kMaxVelocity)
    fail("joint '" + j.name + "' has limit velocity " + num(l.velocity) + "; it must be in (0, 1000] rad/s");
  if (!std::isfinite(l.effort) || l.effort > kMaxEffort)
    fail("joint '" + j.name + "' has limit effort " + num(l.effort) + "; it must be in (0, 100000] N m");
  requireLength(j.parent_to_joint_origin_transform.position.x, "joint '" + j.name + "' origin x");
  requireLength(j.parent_to_joint_origin_transform.position.z, "joint '" + j.name + "' origin z");
  if (!(l.lower < l.upper))
    fail("joint '" + j.name + "' has limit lower " + num(l.lower) + " >= upper " + num(l.upper));
  if (!(l.velocity > 0.0))
    fail("joint '" + j.name + "' has limit velocity " + num(l.velocity) + "; it must be positive");
  if (!(l.effort > 0.0))
    fail("joint '" + j.name + "' has limit effort " + num(l.effort) + "; it must be positive");
}

/// Follows one leg from its hip joint: hip → thigh → knee → shank → ankle → foot.
LegJoints followLeg(const urdf::ModelInterface& urdf, const urdf::Joint& hip) {
  static const char* const kSegment[] = {"thigh", "shank", "foot"};
  LegJoints leg;
  const urdf::Joint* joint = &hip;
  for (int i = 0; i < kJointsPerLeg; ++i) {
    const urdf::LinkConstSharedPtr link = urdf.getLink(joint->child_link_name);
    leg.joints[i] = joint;
    leg.links[i] = link.get();
    const std::size_t n = link->child_joints.size();
    const std::size_t expected = i + 1 < kJointsPerLeg ? 1 : 0;
    if (n != expected) {
      std::string names;
      for (const auto& cj : link->child_joints) names += (names.empty() ? "" : ", ") + cj->name;
      fail("link '" + link->name + "' (" + kSegment[i] + " of the leg from joint '" + hip.name +
           "') has " + std::to_string(n) + " child joint(s)" +
           (names.empty() ? "" : " (" + names + ")") + "; a leg is a chain hip-knee-ankle, so " +
           (expected ? "exactly one is expected" : "the foot must have none") +
           (n > expected ? " (a branch where a chain is expected)" : ""));
    }
    if (expected) joint = link->child_joints.front().get();
  }
  return leg;
}

Sole readSole(const urdf::Link& foot) {
  if (!foot.collision || !foot.collision->geometry ||
      foot.collision->geometry->type != urdf::Geometry::BOX)
    fail("link '" + foot.name + "' (foot) needs a <collision> box; its bottom face is the sole");
  const auto& box = static_cast<const urdf::Box&>(*foot.collision->geometry);
  const urdf::Pose& o = foot.collision->origin;
  for (const double d : {box.dim.x, box.dim.y, box.dim.z})
    if (!std::isfinite(d) || !(d > 0.0) || d > kMaxLength)
      fail("link '" + foot.name + "' collision box size " + num(d) + "; each side must be in (0, 10] m");
  requireLength(o.position.x, "link '" + foot.name + "' collision origin x");
  requireLength(o.position.z, "link '" + foot.name + "' collision origin z");
  double qx = 0, qy = 0, qz = 0, qw = 1;
  o.rotation.getQuaternion(qx, qy, qz, qw);
  if (std::abs(qx) > 1e-9 || std::abs(qy) > 1e-9 || std::abs(qz) > 1e-9)
    fail("link '" + foot.name + "' collision box is rotated; the sole box must be axis-aligned");
  Sole s;
  s.heel_x = o.position.x - 0.5 * box.dim.x;
  s.toe_x = o.position.x + 0.5 * box.dim.x;
  s.z = o.position.z - 0.5 * box.dim.z;
  if (!(s.z < 0.0))
    fail("link '" + foot.name + "' sole at z = " + num(s.z) + " is not below the ankle");
  if (!(s.heel_x < 0.0 && s.toe_x > 0.0))
    fail("link '" + foot.name + "' sole spans x in [" + num(s.heel_x) + ", " + num(s.toe_x) +
         "]; it must extend behind and ahead of the ankle");
  return s;
}

bool close(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

void requireSame(const std::string& what, double a, double b, const std::string& left,
                 const std::string& right) {
  if (!close(a, b))
    fail("legs differ: " + what + " is " + num(a) + " at '" + left + "' but " + num(b) + " at '" +
         right + "'; the leg-swapped cyclic gait needs identical legs");
}


/// The leg-swapped cyclic gait needs identical legs: every joint, link and sole the same.
void requireSymmetricLegs(const std::array<LegJoints, 2>& legs) {
  for (int i = 0; i < kJointsPerLeg; ++i) {
    const urdf::Joint& a = *legs[0].joints[i];
    const urdf::Joint& b = *legs[1].joints[i];
    const BodyInertia ia = readInertia(*legs[0].links[i]);
    const BodyInertia ib = readInertia(*legs[1].links[i]);
    const std::string& la = ia.link;
    const std::string& lb = ib.link;
    requireSame("mass", ia.mass, ib.mass, la, lb);
    requireSame("com x", ia.com.x(), ib.com.x(), la, lb);
    requireSame("com z", ia.com.y(), ib.com.y(), la, lb);
    requireSame("iyy", ia.inertia, ib.inertia, la, lb);
    requireSame("origin x", a.parent_to_joint_origin_transform.position.x,
                b.parent_to_joint_origin_transform.position.x, a.name, b.name);
    requireSame("origin z", a.parent_to_joint_origin_transform.position.z,
                b.parent_to_joint_origin_transform.position.z, a.name, b.name);
    requireSame("origin pitch", pitchOnly(a.parent_to_joint_origin_transform.rotation, "joint '" + a.name + "'"),
                pitchOnly(b.parent_to_joint_origin_transform.rotation, "joint '" + b.name + "'"), a.name, b.name);
    requireSame("axis y", a.axis.y, b.axis.y, a.name, b.name);
    requireSame("lower limit", a.limits->lower, b.limits->lower, a.name, b.name);
    requireSame("upper limit", a.limits->upper, b.limits->upper, a.name, b.name);
    requireSame("velocity limit", a.limits->velocity, b.limits->velocity, a.name, b.name);
    requireSame("effort limit", a.limits->effort, b.limits->effort, a.name, b.name);
  }
  const Sole sole0 = readSole(*legs[0].links[2]);
  const Sole sole1 = readSole(*legs[1].links[2]);
  const std::string& f0 = legs[0].links[2]->name;
  const std::string& f1 = legs[1].links[2]->name;
  requireSame("sole heel", sole0.heel_x, sole1.heel_x, f0, f1);
  requireSame("sole toe", sole0.toe_x, sole1.toe_x, f0, f1);
  requireSame("sole z", sole0.z, sole1.z, f0, f1);
}

/// The chain: stance leg reversed (joints 2 hip, 1 knee, 0 ankle), swing leg forward (3, 4, 5).
void buildChain(const std::array<LegJoints, 2>& legs, Model& m) {
  for (int leg = 0; leg < 2; ++leg) {
    for (int i = 0; i < kJointsPerLeg; ++i) {
      const urdf::Joint& j = *legs[leg].joints[i];
      const int qi = leg * kJointsPerLeg + i;
      m.joint_names[qi] = j.name;
      m.limits[qi] = {j.limits->lower, j.limits->upper, j.limits->velocity, j.limits->effort};
      m.leg_swap[qi] = (1 - leg) * kJointsPerLeg + i;
      ChainJoint cj;
      const urdf::Pose& o = j.parent_to_joint_origin_transform;
      cj.origin = Vec2(o.position.x, o.position.z);
      cj.origin_pitch = pitchOnly(o.rotation, "joint '" + j.name + "'");
      cj.axis_sign = j.axis.y > 0 ? 1.0 : -1.0;
      cj.q_index = qi;
      cj.reversed = leg == 0;
      const int k = leg == 0 ? kJointsPerLeg - 1 - i : kJointsPerLeg + i;
      m.chain[k] = cj;
      m.bodies[leg == 0 ? kJointsPerLeg - 1 - i : kJointsPerLeg + 1 + i] = readInertia(*legs[leg].links[i]);
    }
  }
}

}  // namespace

Model parseModel(const std::string& urdf_text, double gravity) {
  if (!(gravity > 0.0) || !std::isfinite(gravity))
    throw std::invalid_argument("gravity " + num(gravity) + " must be positive and finite");
  urdf::ModelInterfaceSharedPtr urdf;
  {
    CapturedLog log;
    urdf = urdf::parseURDF(urdf_text);
    if (!urdf) fail("parse error: " + (log.errors().empty() ? "not a URDF" : log.errors()));
  }
  if (urdf->joints_.size() != kNumJoints)
    fail("found " + std::to_string(urdf->joints_.size()) +
         " joints; a planar biped needs exactly 6 revolute joints (hip, knee, ankle per leg)");
  for (const auto& [name, joint] : urdf->joints_) checkJoint(*joint);

  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  if (root->child_joints.size() != 2)
    fail("root link '" + root->name + "' has " + std::to_string(root->child_joints.size()) +
         " child joint(s); the base of a biped has exactly two, one hip per leg");
  std::vector<const urdf::Joint*> hips{root->child_joints[0].get(), root->child_joints[1].get()};
  std::sort(hips.begin(), hips.end(),
            [](const urdf::Joint* a, const urdf::Joint* b) { return a->name < b->name; });
  const std::array<LegJoints, 2> legs{followLeg(*urdf, *hips[0]), followLeg(*urdf, *hips[1])};

  Model m;
  m.name = urdf->getName();
  m.gravity = gravity;
  m.urdf_text = urdf_text;
  m.urdf_hash = fnv1a64(urdf_text);
  const BodyInertia base = readInertia(*root);
  requireSymmetricLegs(legs);
  m.sole = readSole(*legs[0].links[2]);
  buildChain(legs, m);
  m.bodies[body::kBase] = base;
  for (const BodyInertia& b : m.bodies) m.total_mass += b.mass;
  return m;
}

Model loadModel(const std::string& path, double gravity) {
  const std::string subject = "URDF '" + path + "'";
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw std::invalid_argument(subject + " is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(subject + ": cannot read file: " + std::strerror(errno));
  std::ostringstream read;
  read << in.rdbuf();
  const std::string text = read.str();
  if (text.empty()) throw std::invalid_argument(subject + ": the file is empty");
  if (text.find('\0') != std::string::npos)
    throw std::invalid_argument(subject + ": the file is binary, not URDF (XML) text");
  try {
    return parseModel(text, gravity);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind("URDF: ", 0) == 0) throw std::invalid_argument(subject + ": " + what.substr(6));
    throw;
  }
}

}  // namespace gaitsweep::model
