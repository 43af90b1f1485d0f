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

  // Written coefficient by coefficient: with an AD scalar, every expression then lands in its
  // destination, where Eigen's vector operations would evaluate it into a temporary and copy.
  for (int k = 0; k < kNumJoints; ++k) {
    const ChainJoint& j = model.chain[k];
    const int u = k, dn = k + 1;
    const S qk = j.axis_sign * q[j.q_index];
    const S vk = j.axis_sign * v[j.q_index];
    const S ak = j.axis_sign * a[j.q_index];
    // Forwards, the upstream body is the URDF parent; reversed (upstream = URDF child), the
    // joint is walked backwards and its origin lies in the downstream body's frame.
    const double sign = j.reversed ? -1.0 : 1.0;
    d.theta[dn] = d.theta[u] + sign * (j.origin_pitch + qk);
    d.omega[dn] = d.omega[u] + sign * vk;
    d.alpha[dn] = d.alpha[u] + sign * ak;
    d.cos_theta[dn] = cos(d.theta[dn]);
    d.sin_theta[dn] = sin(d.theta[dn]);
    const int frame = j.reversed ? dn : u;
    const S& c = d.cos_theta[frame];
    const S& s = d.sin_theta[frame];
    const S& w = d.omega[frame];
    const S& al = d.alpha[frame];
    const V2 r = rotate(c, s, Eigen::Vector2d(sign * j.origin));
    const S w2 = w * w;
    d.p[dn].x() = d.p[u].x() + r.x();
    d.p[dn].y() = d.p[u].y() + r.y();
    d.v[dn].x() = d.v[u].x() + w * r.y();
    d.v[dn].y() = d.v[u].y() - w * r.x();
    d.a[dn].x() = d.a[u].x() + al * r.y() - w2 * r.x();
    d.a[dn].y() = d.a[u].y() - al * r.x() - w2 * r.y();
  }

  const int f = body::kSwingFoot;
  const auto corner = [&](double x, V2& out) {  // p_f + R(θ_f) (x, sole.z)
    const V2 r = rotate(d.cos_theta[f], d.sin_theta[f], Eigen::Vector2d(x, model.sole.z));
    out.x() = d.p[f].x() + r.x();
    out.y() = d.p[f].y() + r.y();
  };
  corner(model.sole.heel_x, d.swing_heel);
  corner(model.sole.toe_x, d.swing_toe);
  corner(0.0, d.swing_ref);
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
  // Coefficient by coefficient, as in forwardKinematics.
  for (int k = kNumBodies - 1; k >= 0; --k) {
    const BodyInertia& b = model.bodies[k];
    const V2 rc = rotate(d.cos_theta[k], d.sin_theta[k], b.com);
    const S w2 = d.omega[k] * d.omega[k];
    const S fx = b.mass * (d.a[k].x() + d.alpha[k] * rc.y() - w2 * rc.x());  // m (a_c − g), g = (0, −g)
    const S fz = b.mass * (d.a[k].y() - d.alpha[k] * rc.x() - w2 * rc.y() + model.gravity);
    // + I α + (c × f)_y with the centre of mass c = p_k + rc
    const S moment = b.inertia * d.alpha[k] + ((d.p[k].y() + rc.y()) * fx - (d.p[k].x() + rc.x()) * fz);
    WrenchT<S>& sub = d.subtree[k];
    if (k + 1 < kNumBodies) {
      const WrenchT<S>& up = d.subtree[k + 1];
      sub.force.x() = up.force.x() + fx;
      sub.force.y() = up.force.y() + fz;
      sub.moment = up.moment + moment;
    } else {
      sub.force.x() = fx;
      sub.force.y() = fz;
      sub.moment = moment;
    }
  }
  d.wrench_total = d.subtree[0];

  // Contact split. Stance reference point = origin; swing reference point c₁.
  const V2& c1 = d.swing_ref;
  WrenchT<S>& w1 = d.wrench_swing;  // swing foot wrench about c₁
  const WrenchT<S>& w = d.wrench_total;
  if (contact.phase != Phase::kDoubleSupport) {
    w1.force.x() = w1.force.y() = w1.moment = S(0);
  } else if (contact.split == SplitMode::kLeastSquares) {
    w1 = detail::leastSquaresFront(w, c1);
  } else {
    w1.force.x() = contact.force_share * w.force.x();
    w1.force.y() = contact.force_share * w.force.y();
    w1.moment = contact.moment_share * (w.moment - crossMoment(c1, w1.force));
  }
  // The swing wrench's moment about the origin: M₁ + (c₁ × F₁)_y.
  const S m1_origin = w1.moment + crossMoment(c1, w1.force);
  d.wrench_stance.force.x() = w.force.x() - w1.force.x();
  d.wrench_stance.force.y() = w.force.y() - w1.force.y();
  d.wrench_stance.moment = w.moment - m1_origin;

  // Joint torques: moment the upstream body exerts on the downstream subtree about the joint
  // point, less the swing contact's share (it acts on the last body, inside every subtree).
  for (int k = 0; k < kNumJoints; ++k) {
    const ChainJoint& j = model.chain[k];
    const V2& joint_point = j.reversed ? d.p[k] : d.p[k + 1];
    const WrenchT<S>& sub = d.subtree[k + 1];  // less the swing wrench about the origin
    const S fx = sub.force.x() - w1.force.x(), fz = sub.force.y() - w1.force.y();
    d.tau[j.q_index] = (j.reversed ? -j.axis_sign : j.axis_sign) *
                       (sub.moment - m1_origin - (joint_point.y() * fx - joint_point.x() * fz));
  }

  // Centres of pressure: x_p = c_x − M / F_z for a wrench about a ground point c.
  d.zmp_stance = -d.wrench_stance.moment / d.wrench_stance.force.y();
  if (contact.phase == Phase::kDoubleSupport)
    d.zmp_swing = c1.x() - d.wrench_swing.moment / d.wrench_swing.force.y();
  else
    d.zmp_swing = S(0);
  return d.tau;
}

}  // namespace gaitsweep::model
