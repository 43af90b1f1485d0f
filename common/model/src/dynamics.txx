#pragma once
// Template definitions for dynamics.hpp; included only by dynamics.cpp, which instantiates
// them for the scalars in use.

#include "gaitsweep/model/dynamics.hpp"

namespace gaitsweep::model {

template <typename S>
void forwardKinematics(const Model& model, DataTpl<S>& d, const Vec6T<S>& q, const Vec6T<S>& v,
                       const Vec6T<S>& a) {
  using std::cos;
  using std::sin;
  using V2 = Vec2T<S>;

  // Stance foot: flat, its sole reference point (0, sole.z) at the world origin.
  d.theta[0] = S(0);
  d.omega[0] = S(0);
  d.alpha[0] = S(0);
  d.cos_theta[0] = S(1);
  d.sin_theta[0] = S(0);
  d.p[0] = V2(S(0), S(-model.sole.z));
  d.v[0].setZero();
  d.a[0].setZero();

  for (int k = 0; k < kNumJoints; ++k) {
    const ChainJoint& j = model.chain[k];
    const int u = k, dn = k + 1;
    const S qk = j.axis_sign * q[j.q_index];
    const S vk = j.axis_sign * v[j.q_index];
    const S ak = j.axis_sign * a[j.q_index];
    const V2 o = j.origin.template cast<S>();
    if (!j.reversed) {  // upstream body is the URDF parent
      d.theta[dn] = d.theta[u] + j.origin_pitch + qk;
      d.omega[dn] = d.omega[u] + vk;
      d.alpha[dn] = d.alpha[u] + ak;
      d.cos_theta[dn] = cos(d.theta[dn]);
      d.sin_theta[dn] = sin(d.theta[dn]);
      const V2 r = rotate(d.cos_theta[u], d.sin_theta[u], o);
      d.p[dn] = d.p[u] + r;
      d.v[dn] = d.v[u] + crossAngular(d.omega[u], r);
      d.a[dn] = d.a[u] + crossAngular(d.alpha[u], r) - d.omega[u] * d.omega[u] * r;
    } else {  // upstream body is the URDF child: walk the joint backwards
      d.theta[dn] = d.theta[u] - j.origin_pitch - qk;
      d.omega[dn] = d.omega[u] - vk;
      d.alpha[dn] = d.alpha[u] - ak;
      d.cos_theta[dn] = cos(d.theta[dn]);
      d.sin_theta[dn] = sin(d.theta[dn]);
      const V2 r = -rotate(d.cos_theta[dn], d.sin_theta[dn], o);
      d.p[dn] = d.p[u] + r;
      d.v[dn] = d.v[u] + crossAngular(d.omega[dn], r);
      d.a[dn] = d.a[u] + crossAngular(d.alpha[dn], r) - d.omega[dn] * d.omega[dn] * r;
    }
  }

  const int f = body::kSwingFoot;
  const auto corner = [&](double x) {
    return V2(d.p[f] + rotate(d.cos_theta[f], d.sin_theta[f], V2(S(x), S(model.sole.z))));
  };
  d.swing_heel = corner(model.sole.heel_x);
  d.swing_toe = corner(model.sole.toe_x);
  d.swing_ref = corner(0.0);
}

namespace detail {

/// Minimum-norm split: minimise |W₀|² + |W₁|² subject to W₀ + A W₁ = W, where A moves a
/// wrench from the front reference point c₁ to the origin. Normal equations (AᵀA + I) W₁ =
/// Aᵀ W, a 3×3 SPD system solved by cofactors.
template <typename S>
WrenchT<S> leastSquaresFront(const WrenchT<S>& total, const Vec2T<S>& c1) {
  const S ca = c1.y(), cb = -c1.x();  // M_O = M₁ + ca·F_x + cb·F_z
  const S m00 = S(2) + ca * ca, m01 = ca * cb, m02 = ca;
  const S m11 = S(2) + cb * cb, m12 = cb, m22 = S(2);
  const S r0 = total.force.x() + ca * total.moment;
  const S r1 = total.force.y() + cb * total.moment;
  const S r2 = total.moment;
  const S c00 = m11 * m22 - m12 * m12, c01 = m02 * m12 - m01 * m22, c02 = m01 * m12 - m02 * m11;
  const S c11 = m00 * m22 - m02 * m02, c12 = m01 * m02 - m00 * m12, c22 = m00 * m11 - m01 * m01;
  const S det = m00 * c00 + m01 * c01 + m02 * c02;
  WrenchT<S> w1;
  w1.force.x() = (c00 * r0 + c01 * r1 + c02 * r2) / det;
  w1.force.y() = (c01 * r0 + c11 * r1 + c12 * r2) / det;
  w1.moment = (c02 * r0 + c12 * r1 + c22 * r2) / det;
  return w1;
}

}  // namespace detail

template <typename S>
const Vec6T<S>& inverseDynamics(const Model& model, DataTpl<S>& d, const Vec6T<S>& q,
                                const Vec6T<S>& v, const Vec6T<S>& a, const ContactT<S>& contact) {
  using V2 = Vec2T<S>;
  forwardKinematics(model, d, q, v, a);

  // Backward pass: inertial wrench (m(a_c − g), I α) of each subtree k..6 about the origin.
  const V2 gravity(S(0), S(-model.gravity));
  WrenchT<S> acc;
  for (int k = kNumBodies - 1; k >= 0; --k) {
    const BodyInertia& b = model.bodies[k];
    const V2 rc = rotate(d.cos_theta[k], d.sin_theta[k], V2(b.com.template cast<S>()));
    const V2 c = d.p[k] + rc;
    const V2 ac = d.a[k] + crossAngular(d.alpha[k], rc) - d.omega[k] * d.omega[k] * rc;
    const V2 f = b.mass * (ac - gravity);
    acc.force += f;
    acc.moment += b.inertia * d.alpha[k] + crossMoment(c, f);
    d.subtree[k] = acc;
  }
  d.wrench_total = d.subtree[0];

  // Contact split. Stance reference point = origin; swing reference point c₁.
  const V2 c1 = d.swing_ref;
  WrenchT<S> w1;  // swing foot wrench about c₁
  if (contact.phase == Phase::kDoubleSupport) {
    const WrenchT<S>& w = d.wrench_total;
    if (contact.split == SplitMode::kLeastSquares) {
      w1 = detail::leastSquaresFront(w, c1);
    } else {
      w1.force = contact.force_share * w.force;
      const S m_rest = w.moment - crossMoment(c1, w1.force);
      w1.moment = contact.moment_share * m_rest;
    }
  }
  const WrenchT<S> w1_origin{w1.force, w1.moment + crossMoment(c1, w1.force)};
  d.wrench_swing = w1;
  d.wrench_stance = d.wrench_total - w1_origin;

  // Joint torques: moment the upstream body exerts on the downstream subtree about the joint
  // point, less the swing contact's share (it acts on the last body, inside every subtree).
  for (int k = 0; k < kNumJoints; ++k) {
    const ChainJoint& j = model.chain[k];
    const V2& joint_point = j.reversed ? d.p[k] : d.p[k + 1];
    const WrenchT<S> sub = d.subtree[k + 1] - w1_origin;
    const S n = sub.moment - crossMoment(joint_point, sub.force);
    d.tau[j.q_index] = (j.reversed ? -j.axis_sign : j.axis_sign) * n;
  }

  // Centres of pressure: x_p = c_x − M / F_z for a wrench about a ground point c.
  d.zmp_stance = -d.wrench_stance.moment / d.wrench_stance.force.y();
  d.zmp_swing = contact.phase == Phase::kDoubleSupport
                    ? S(c1.x() - d.wrench_swing.moment / d.wrench_swing.force.y())
                    : S(0);
  return d.tau;
}

}  // namespace gaitsweep::model
