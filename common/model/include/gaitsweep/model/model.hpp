#pragma once
/// \file
/// The planar biped: an immutable description read once from a URDF.
///
/// Conventions (used by every module):
///  - The sagittal plane is the URDF x–z plane; all joints rotate about the URDF y axis
///    (pitch). Lateral (y) offsets in the URDF do not affect planar motion and are ignored.
///  - A planar pose is (p, θ): p = (x, z) in metres, θ the pitch angle about +y in radians.
///    Rotation R(θ) maps a body vector r = (x, z) to (c·x + s·z, −s·x + c·z).
///  - q ∈ R^6 is ordered per leg, hip, knee, ankle: q = [hip₀ knee₀ ankle₀ hip₁ knee₁ ankle₁].
///    Leg 0 is the stance leg of a step and leg 1 the swing leg; the legs are the two chains
///    below the root link, ordered by the name of their hip joint. After a step the roles
///    swap: q(k_t) = S q(0) with S the leg-swap permutation.
///  - The kinematic chain used by the dynamics is rooted at the stance foot:
///    body 0 = stance foot, 1 stance shank, 2 stance thigh, 3 base (pelvis), 4 swing thigh,
///    5 swing shank, 6 swing foot. Chain joint k connects body k (upstream) to k + 1.

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "gaitsweep/identity/identity.hpp"

namespace gaitsweep::model {

constexpr int kNumJoints = 6;           //!< actuated joints
constexpr int kNumBodies = 7;           //!< bodies in the stance-rooted chain
constexpr int kJointsPerLeg = 3;        //!< hip, knee, ankle

using Vec2 = Eigen::Vector2d;

/// Joint position, velocity and effort limits read from the URDF `<limit>` element.
struct JointLimits {
  double lower = 0.0;     //!< rad
  double upper = 0.0;     //!< rad
  double velocity = 0.0;  //!< rad/s (symmetric bound)
  double effort = 0.0;    //!< N·m (symmetric bound)
};

/// Mass properties of one body in its own (URDF link) frame.
struct BodyInertia {
  std::string link;       //!< URDF link name
  double mass = 0.0;      //!< kg
  Vec2 com = Vec2::Zero();//!< centre of mass in the link frame, (x, z) m
  double inertia = 0.0;   //!< I_yy about the centre of mass, kg·m²
};

/// One joint of the stance-rooted chain, between chain body k (upstream) and k + 1.
struct ChainJoint {
  Vec2 origin = Vec2::Zero();  //!< URDF joint origin (x, z) in the URDF parent link frame, m
  double origin_pitch = 0.0;   //!< URDF joint origin pitch, rad
  double axis_sign = 1.0;      //!< +1 for axis (0 1 0), −1 for (0 −1 0)
  bool reversed = false;       //!< true when the URDF parent is the downstream body
  int q_index = 0;             //!< index of this joint in q
};

/// The sole of a foot, from the bottom face of the foot's `<collision>` box, in the foot
/// (ankle) frame. The foot's reference point is the sole point below the ankle, (0, z).
struct Sole {
  double heel_x = 0.0;  //!< rear edge, m (negative: behind the ankle)
  double toe_x = 0.0;   //!< front edge, m
  double z = 0.0;       //!< sole height in the foot frame, m (negative: below the ankle)
};

/// The immutable robot description. Build it with loadModel() or parseModel().
struct Model {
  std::string name;                                   //!< URDF robot name
  std::array<std::string, kNumJoints> joint_names;    //!< in q order
  std::array<JointLimits, kNumJoints> limits;         //!< in q order
  std::array<BodyInertia, kNumBodies> bodies;         //!< in chain order
  std::array<ChainJoint, kNumJoints> chain;           //!< chain joint k: body k → k + 1
  std::array<int, kNumJoints> leg_swap;               //!< S: (S q)_j = q_{leg_swap[j]}
  Sole sole;                                          //!< identical for both feet
  double gravity = 9.81;                              //!< m/s², along −z
  double total_mass = 0.0;                            //!< kg
  std::string urdf_text;                              //!< the source, for hashing and workers
  std::uint64_t urdf_hash = 0;                        //!< FNV-1a 64 of urdf_text

  /// Leg-swapped joint vector S q.
  template <typename Vec>
  Vec swapLegs(const Vec& q) const {
    Vec out = q;
    for (int j = 0; j < kNumJoints; ++j) out[j] = q[leg_swap[j]];
    return out;
  }
};

/// Parses and validates a URDF text. Throws std::invalid_argument naming the link or joint
/// and the defect when the text is not a planar biped with two 3-joint pitch legs, limits,
/// inertias and box feet.
Model parseModel(const std::string& urdf_text, double gravity = 9.81);

/// Reads a URDF file and calls parseModel(); throws std::invalid_argument when unreadable.
Model loadModel(const std::string& path, double gravity = 9.81);

// The identity hashes, under the names the rest of the project has always used.
using identity::fnv1a64;
using identity::hashHex;
using identity::problemHash;
using identity::solveDefinitionText;

/// Chain body indices, for readability.
namespace body {
constexpr int kStanceFoot = 0;
constexpr int kBase = 3;
constexpr int kSwingFoot = 6;
}  // namespace body

}  // namespace gaitsweep::model
