#pragma once
/// \file
/// Planar (sagittal x–z) rigid-body helpers, templated on the scalar.
/// Angular quantities are about +y; see model.hpp for the sign convention.

#include <cmath>

#include <Eigen/Core>

namespace gaitsweep::model {

template <typename S>
using Vec2T = Eigen::Matrix<S, 2, 1>;

/// R(θ) r: rotates a constant body-frame vector into the world frame. r stays double: with an
/// AD scalar the products are with doubles, not with zero-derivative AD values, and the
/// result is filled coefficient by coefficient, so each AD expression lands in place.
template <typename S>
Vec2T<S> rotate(const S& c, const S& s, const Eigen::Vector2d& r) {
  Vec2T<S> out;
  out.x() = c * r.x() + s * r.y();
  out.y() = c * r.y() - s * r.x();
  return out;
}

/// ω × r for an angular rate ω about +y and an in-plane vector r.
template <typename S>
Vec2T<S> crossAngular(const S& w, const Vec2T<S>& r) {
  return Vec2T<S>(w * r.y(), -w * r.x());
}

/// (r × F)_y: the pitch moment of force F applied at r (relative to the moment point).
template <typename S>
S crossMoment(const Vec2T<S>& r, const Vec2T<S>& f) {
  return r.y() * f.x() - r.x() * f.y();
}

/// A planar wrench: force (x, z) in N and pitch moment in N·m about a stated point.
template <typename S>
struct WrenchT {
  Vec2T<S> force = Vec2T<S>::Zero();  //!< N, world axes
  S moment = S(0);                    //!< N·m about +y at the stated point

  /// The same wrench with its moment taken about a point displaced by d from the old one.
  WrenchT shifted(const Vec2T<S>& d) const { return {force, moment - crossMoment(d, force)}; }
  WrenchT operator+(const WrenchT& o) const { return {force + o.force, moment + o.moment}; }
  WrenchT operator-(const WrenchT& o) const { return {force - o.force, moment - o.moment}; }
};

}  // namespace gaitsweep::model
