#pragma once
/// \file
/// The task point and the phase timing of one step.

#include <cmath>
#include <limits>

namespace gaitsweep::gait {

/// A task point k = (k_s, k_t): the swing foot moves from −k_s/2 to +k_s/2 relative to the
/// stance foot (paper eq. 2) within the step time k_t.
struct Task {
  double ks_m = 0.0;  //!< stride length k_s, m
  double kt_s = 1.0;  //!< step time k_t, s
  /// Where the front foot is planted in double support, m from the stance foot; NaN: +k_s/2.
  /// A transition step (spline::CyclicSubspace::withFixedEnds) sets it to where the gait it
  /// ends in puts that foot, since its end state is that gait's.
  double front_x_m = std::numeric_limits<double>::quiet_NaN();

  double frontX() const { return std::isnan(front_x_m) ? 0.5 * ks_m : front_x_m; }
};

/// The task space every command accepts: k_s in [kKsMin, kKsMax] m, k_t in [kKtMin, kKtMax] s.
constexpr double kKsMin = 0.0, kKsMax = 1.5;
constexpr double kKtMin = 0.3, kKtMax = 2.0;

/// Smooth double-support load share: 0 at touchdown (s = r_p), 1 at the end of the step,
/// with zero slope at both ends (C¹ smoothstep 3u² − 2u³). Zero in single support.
inline double smoothLoadShare(double s, double single_support_ratio) {
  if (s <= single_support_ratio) return 0.0;
  const double u = (s - single_support_ratio) / (1.0 - single_support_ratio);
  const double c = u >= 1.0 ? 1.0 : u;
  return c * c * (3.0 - 2.0 * c);
}

/// b_BC(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] (0 before, 1 after): the C² blending weight of the
/// paper's eq. 10, zero first and second derivatives at both ends.
inline double blendWeight(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

}  // namespace gaitsweep::gait
