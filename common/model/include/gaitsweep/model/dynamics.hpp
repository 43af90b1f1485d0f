#pragma once
/// \file
/// Kinematics and inverse dynamics of the planar biped with its stance foot flat at the
/// origin (paper eq. 3–4): given q, q̇, q̈ the base state follows from the stance leg, and
/// the joint torques τ and contact wrenches W_i follow from recursive Newton–Euler on the
/// serial chain stance foot → base → swing foot.
///
/// Templated on the scalar and explicitly instantiated for `double` and for `AD18`
/// (forward-mode derivatives with respect to the 18 inputs q, q̇, q̈). No heap allocation.

#include <array>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "gaitsweep/model/model.hpp"
#include "gaitsweep/model/planar.hpp"

namespace gaitsweep::model {

/// Forward-mode AD scalar over the local inputs [q; q̇; q̈] (18 directions).
using AD18 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 18, 1>>;
/// AD over [q; q̇; q̈; λ] (19 directions): the gait NLP also differentiates the load share.
using AD19 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 19, 1>>;

template <typename S>
using Vec6T = Eigen::Matrix<S, kNumJoints, 1>;

/// Contact phase of the step.
enum class Phase {
  kSingleSupport,  //!< stance foot only; the wrench is unique
  kDoubleSupport,  //!< both feet; the redundant wrench is split by ContactSplit
};

/// How the total ground wrench is split between the feet in double support.
enum class SplitMode {
  kLeastSquares,  //!< paper: minimum-norm (|W₀|² + |W₁|²), each at its sole reference point
  kLoadShare,     //!< front foot carries share λ of the force and ρ of the remaining moment
};

/// Contact description for one inverse-dynamics call.
///
/// Load share: F₁ = λ F, F₀ = (1 − λ) F, and with M_r = M − c₁ × F₁ the pitch moment left
/// after the front force's lever arm (moments about each foot's reference point c_i),
/// M₁ = ρ M_r and M₀ = (1 − ρ) M_r. λ = ρ gives both feet the same centre-of-pressure offset
/// from their reference points; λ = 0 puts everything on the rear (stance) foot, λ = 1 on the
/// front (swing) foot.
template <typename S>
struct ContactT {
  Phase phase = Phase::kSingleSupport;
  SplitMode split = SplitMode::kLoadShare;
  S force_share = S(0);   //!< λ ∈ [0, 1], double support with kLoadShare
  S moment_share = S(0);  //!< ρ ∈ [0, 1], double support with kLoadShare

  static ContactT single() { return {}; }
  static ContactT leastSquares() { return {Phase::kDoubleSupport, SplitMode::kLeastSquares}; }
  static ContactT loadShare(const S& lambda, const S& rho) {
    return {Phase::kDoubleSupport, SplitMode::kLoadShare, lambda, rho};
  }
};

/// Per-evaluation scratch and results; build one per thread from the Model.
template <typename S>
struct DataTpl {
  using Vec2S = Vec2T<S>;
  using Wrench = WrenchT<S>;

  explicit DataTpl(const Model& /*model*/) {}

  // Kinematics of the chain bodies (chain order, see model.hpp), frame origins in world.
  std::array<Vec2S, kNumBodies> p;      //!< frame origin position, m
  std::array<Vec2S, kNumBodies> v;      //!< frame origin velocity, m/s
  std::array<Vec2S, kNumBodies> a;      //!< frame origin acceleration, m/s²
  std::array<S, kNumBodies> theta;      //!< pitch, rad
  std::array<S, kNumBodies> omega;      //!< pitch rate, rad/s
  std::array<S, kNumBodies> alpha;      //!< pitch acceleration, rad/s²
  std::array<S, kNumBodies> cos_theta;  //!< cached cos θ
  std::array<S, kNumBodies> sin_theta;  //!< cached sin θ

  Vec2S swing_heel;   //!< swing sole rear corner in world, m
  Vec2S swing_toe;    //!< swing sole front corner in world, m
  Vec2S swing_ref;    //!< swing sole reference point (below the ankle) in world, m

  // Dynamics.
  std::array<Wrench, kNumBodies> subtree;  //!< inertial wrench of bodies k..6 about the origin
  Vec6T<S> tau;                            //!< joint torques in q order, N·m
  Wrench wrench_stance;  //!< ground wrench on the stance foot about its reference point (origin)
  Wrench wrench_swing;   //!< ground wrench on the swing foot about its reference point
  Wrench wrench_total;   //!< total ground wrench about the origin
  S zmp_stance = S(0);   //!< x of the stance foot's centre of pressure, m (needs F_z > 0)
  S zmp_swing = S(0);    //!< x of the swing foot's centre of pressure, m (double support)
};

using Data = DataTpl<double>;
using DataAD = DataTpl<AD18>;

/// Position, velocity and acceleration of every chain body, the base and the swing sole
/// corners, from joint q, q̇, q̈ (q order) with the stance foot flat on the ground and its
/// sole reference point at the origin.
template <typename S>
void forwardKinematics(const Model& model, DataTpl<S>& data, const Vec6T<S>& q,
                       const Vec6T<S>& v, const Vec6T<S>& a);

/// Inverse dynamics (calls forwardKinematics). Returns τ (q order); fills the contact
/// wrenches and centres of pressure. In single support the swing wrench is zero.
template <typename S>
const Vec6T<S>& inverseDynamics(const Model& model, DataTpl<S>& data, const Vec6T<S>& q,
                                const Vec6T<S>& v, const Vec6T<S>& a,
                                const ContactT<S>& contact);

/// AD18 inputs seeded with unit derivative directions: q → 0..5, q̇ → 6..11, q̈ → 12..17.
void seedAD(const Vec6T<double>& q, const Vec6T<double>& v, const Vec6T<double>& a,
            Vec6T<AD18>& q_ad, Vec6T<AD18>& v_ad, Vec6T<AD18>& a_ad);

}  // namespace gaitsweep::model
