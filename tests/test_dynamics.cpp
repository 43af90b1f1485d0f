// Kinematics and inverse dynamics: AD derivatives against central finite differences,
// kinematic consistency (velocity = d/dt position), static equilibrium and the properties
// of each double-support split.

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "gaitsweep/model/dynamics.hpp"
#include "test_helpers.hpp"

namespace gaitsweep {
namespace {

using model::AD18;
using model::ContactT;
using model::Data;
using model::DataAD;
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Every output the optimizer will differentiate, flattened.
template <typename S>
std::vector<S> outputs(const model::DataTpl<S>& d) {
  std::vector<S> out(d.tau.data(), d.tau.data() + 6);
  for (const auto* w : {&d.wrench_stance, &d.wrench_swing}) {
    out.push_back(w->force.x());
    out.push_back(w->force.y());
    out.push_back(w->moment);
  }
  const int b = model::body::kBase, f = model::body::kSwingFoot;
  for (const S& x : {d.p[b].x(), d.p[b].y(), d.theta[b], d.v[b].x(), d.a[b].y(), d.alpha[b],
                     d.swing_ref.x(), d.swing_ref.y(), d.theta[f], d.swing_heel.y(),
                     d.swing_toe.y(), d.v[f].x(), d.a[f].y()})
    out.push_back(x);
  return out;
}

std::vector<double> evaluate(const model::Model& m, const Vec6& q, const Vec6& v, const Vec6& a,
                             const ContactT<double>& c) {
  Data d(m);
  model::inverseDynamics(m, d, q, v, a, c);
  return outputs(d);
}

class ADAgainstFiniteDifferences : public ::testing::TestWithParam<int> {};

TEST_P(ADAgainstFiniteDifferences, AllOutputsAllDirections) {
  const model::Model& m = testing::defaultRobot();
  std::mt19937_64 rng(42 + GetParam());
  const ContactT<double> contacts[] = {ContactT<double>::single(), ContactT<double>::leastSquares(),
                                       ContactT<double>::loadShare(0.35, 0.7)};
  for (int trial = 0; trial < 10; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    const ContactT<double>& c = contacts[GetParam()];
    Eigen::Matrix<AD18, 6, 1> q, v, a;
    model::seedAD(x.q, x.v, x.a, q, v, a);
    DataAD d(m);
    model::inverseDynamics(m, d, q, v, a,
                           ContactT<AD18>{c.phase, c.split, AD18(c.force_share),
                                          AD18(c.moment_share)});
    const std::vector<AD18> ad = outputs(d);
    const std::vector<double> value = evaluate(m, x.q, x.v, x.a, c);
    for (int i = 0; i < 18; ++i) {
      const double h = 1e-5;
      Vec6 dq = Vec6::Zero(), dv = Vec6::Zero(), da = Vec6::Zero();
      (i < 6 ? dq : i < 12 ? dv : da)[i % 6] = h;
      const std::vector<double> plus = evaluate(m, x.q + dq, x.v + dv, x.a + da, c);
      const std::vector<double> minus = evaluate(m, x.q - dq, x.v - dv, x.a - da, c);
      for (std::size_t o = 0; o < ad.size(); ++o) {
        // The same arithmetic, to rounding (the compiler may fuse its multiply-adds differently).
        ASSERT_NEAR(ad[o].value(), value[o], 1e-13 * (1.0 + std::abs(value[o]))) << "output " << o;
        const double fd = (plus[o] - minus[o]) / (2 * h);
        ASSERT_NEAR(ad[o].derivatives()[i], fd, 1e-6 * (1.0 + std::abs(fd)))
            << "output " << o << " direction " << i << " trial " << trial;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Contacts, ADAgainstFiniteDifferences, ::testing::Values(0, 1, 2));

TEST(Kinematics, VelocitiesAndAccelerationsAreTimeDerivativesOfPoses) {
  const model::Model& m = testing::defaultRobot();
  std::mt19937_64 rng(3);
  Data d(m);
  for (int trial = 0; trial < 20; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    const double h = 1e-5;
    // Along q(t) = q + v t + a t²/2 the poses at ±h give velocity and acceleration.
    const auto at = [&](double t) {
      const Vec6 q = x.q + x.v * t + 0.5 * x.a * t * t;
      const Vec6 v = x.v + x.a * t;
      model::forwardKinematics(m, d, q, v, x.a);
      return d;
    };
    const Data minus = at(-h), mid = at(0.0), plus = at(h);
    for (int k = 0; k < model::kNumBodies; ++k) {
      const Eigen::Vector2d v_fd = (plus.p[k] - minus.p[k]) / (2 * h);
      const Eigen::Vector2d a_fd = (plus.p[k] - 2 * mid.p[k] + minus.p[k]) / (h * h);
      EXPECT_LT((v_fd - mid.v[k]).norm(), 1e-7) << "body " << k;
      EXPECT_LT((a_fd - mid.a[k]).norm(), 1e-3 * (1 + mid.a[k].norm())) << "body " << k;
      EXPECT_NEAR((plus.theta[k] - minus.theta[k]) / (2 * h), mid.omega[k], 1e-7);
      EXPECT_NEAR((plus.omega[k] - minus.omega[k]) / (2 * h), mid.alpha[k], 1e-6);
    }
  }
}

TEST(Kinematics, ZeroPostureStandsStraightWithFeetTogether) {
  const model::Model& m = testing::defaultRobot();
  Data d(m);
  const Vec6 zero = Vec6::Zero();
  model::forwardKinematics(m, d, zero, zero, zero);
  EXPECT_NEAR(d.p[model::body::kBase].x(), 0.0, 1e-15);
  EXPECT_NEAR(d.p[model::body::kBase].y(), 0.88, 1e-12);  // 0.08 + 0.40 + 0.40
  EXPECT_NEAR(d.swing_ref.norm(), 0.0, 1e-12);
  EXPECT_NEAR(d.swing_heel.x(), -0.07, 1e-12);
  EXPECT_NEAR(d.swing_toe.x(), 0.15, 1e-12);
  // A negative swing hip angle (flexion) moves the swing foot forward.
  Vec6 q = zero;
  q[3] = -0.3;
  model::forwardKinematics(m, d, q, zero, zero);
  EXPECT_GT(d.swing_ref.x(), 0.2);
}

TEST(InverseDynamics, StaticStandingCarriesTheWeightAtTheCentreOfMass) {
  const model::Model& m = testing::defaultRobot();
  Data d(m);
  const Vec6 zero = Vec6::Zero();
  model::inverseDynamics(m, d, zero, zero, zero, ContactT<double>::single());
  EXPECT_NEAR(d.wrench_stance.force.x(), 0.0, 1e-12);
  EXPECT_NEAR(d.wrench_stance.force.y(), m.total_mass * m.gravity, 1e-9);
  // Only the feet's centres of mass are off the vertical line: x_com = 2 · 1 kg · 0.03 / 48 kg.
  EXPECT_NEAR(d.zmp_stance, 2 * 0.03 / 48.0, 1e-12);
  // The hanging swing foot's weight acts 0.03 m ahead of its ankle and pitches the toe
  // down (positive about +y); the swing ankle holds it with −m_f g · 0.03.
  EXPECT_NEAR(d.tau[5], -1.0 * m.gravity * 0.03, 1e-12);
}

TEST(InverseDynamics, DoubleSupportSplitsAddUpAndMeetTheirEnds) {
  const model::Model& m = testing::defaultRobot();
  std::mt19937_64 rng(11);
  Data d(m);
  for (int trial = 0; trial < 50; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    model::inverseDynamics(m, d, x.q, x.v, x.a, ContactT<double>::single());
    const model::WrenchT<double> total = d.wrench_total;
    const Vec6 tau_single = d.tau;
    EXPECT_NEAR((d.wrench_stance.force - total.force).norm(), 0.0, 1e-9);
    EXPECT_EQ(d.wrench_swing.force.norm(), 0.0);

    const auto sum_at_origin = [&](const Data& dd) {
      return dd.wrench_stance.moment + dd.wrench_swing.moment +
             model::crossMoment(dd.swing_ref, dd.wrench_swing.force);
    };
    for (const auto& c : {ContactT<double>::leastSquares(), ContactT<double>::loadShare(0.4, 0.9)}) {
      model::inverseDynamics(m, d, x.q, x.v, x.a, c);
      EXPECT_NEAR((d.wrench_stance.force + d.wrench_swing.force - total.force).norm(), 0.0, 1e-9);
      EXPECT_NEAR(sum_at_origin(d), total.moment, 1e-9);
    }
    // λ = ρ = 0: all on the stance foot, as in single support.
    model::inverseDynamics(m, d, x.q, x.v, x.a, ContactT<double>::loadShare(0.0, 0.0));
    EXPECT_NEAR((d.tau - tau_single).norm(), 0.0, 1e-9);
    // λ = ρ = 1: all on the front foot.
    model::inverseDynamics(m, d, x.q, x.v, x.a, ContactT<double>::loadShare(1.0, 1.0));
    EXPECT_NEAR(d.wrench_stance.force.norm() + std::abs(d.wrench_stance.moment), 0.0, 1e-9);
    // λ = ρ: both feet's centres of pressure sit at the same offset from their reference.
    model::inverseDynamics(m, d, x.q, x.v, x.a, ContactT<double>::loadShare(0.3, 0.3));
    if (total.force.y() > 1.0) {
      EXPECT_NEAR(d.zmp_stance, d.zmp_swing - d.swing_ref.x(), 1e-9);
    }
  }
}

TEST(InverseDynamics, LeastSquaresSplitIsMinimumNorm) {
  const model::Model& m = testing::defaultRobot();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss;
  Data d(m);
  for (int trial = 0; trial < 20; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    model::inverseDynamics(m, d, x.q, x.v, x.a, ContactT<double>::leastSquares());
    const auto norm2 = [](const model::WrenchT<double>& w0, const model::WrenchT<double>& w1) {
      return w0.force.squaredNorm() + w0.moment * w0.moment + w1.force.squaredNorm() +
             w1.moment * w1.moment;
    };
    const double best = norm2(d.wrench_stance, d.wrench_swing);
    for (int k = 0; k < 10; ++k) {
      // A feasible perturbation: shift δ onto the front foot, take it off the rear.
      model::WrenchT<double> delta{{gauss(rng), gauss(rng)}, gauss(rng)};
      model::WrenchT<double> w1 = d.wrench_swing + delta;
      model::WrenchT<double> w0{d.wrench_stance.force - delta.force,
                                d.wrench_stance.moment - delta.moment -
                                    model::crossMoment(d.swing_ref, delta.force)};
      EXPECT_GT(norm2(w0, w1), best);
    }
  }
}

}  // namespace
}  // namespace gaitsweep
