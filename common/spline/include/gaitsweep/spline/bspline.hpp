#pragma once
/// \file
/// Clamped uniform B-splines over normalized time s ∈ [0, 1], joint trajectories built from
/// them, and the cyclic (leg-swapped periodic) subspace of their control points.

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace gaitsweep::spline {

constexpr int kMaxDegree = 9;     //!< compile-time bound that keeps basis rows on the stack
constexpr int kMaxDerivative = kMaxDegree;  //!< highest derivative order a basis row holds

/// The d + 1 basis functions that are non-zero at one s, and their derivatives:
/// value(k, i) = dᵏ N_{first + i}(s) / dsᵏ for k ≤ order.
struct BasisRow {
  int first = 0;  //!< index of the first non-zero basis function
  int count = 0;  //!< d + 1
  std::array<std::array<double, kMaxDegree + 1>, kMaxDerivative + 1> value{};
};

/// A clamped B-spline basis of degree d with n control points on [0, 1]: knots
/// 0 (d + 1 times), uniform interior knots, 1 (d + 1 times). So c(0) = c₀, c(1) = c_{n−1}.
class BSpline {
 public:
  /// Throws std::invalid_argument unless 1 ≤ degree ≤ kMaxDegree and n ≥ degree + 1.
  BSpline(int degree, int num_control_points);

  int degree() const { return degree_; }
  int size() const { return n_; }
  const std::vector<double>& knots() const { return knots_; }

  /// Fills the non-zero basis values and derivatives up to `order` at s ∈ [0, 1] (clamped
  /// outside); rows above `order` are left unset. Throws std::invalid_argument unless
  /// 0 ≤ order ≤ kMaxDerivative. No allocation.
  void basis(double s, int order, BasisRow& row) const;

 private:
  int span(double s) const;
  int degree_;
  int n_;
  std::vector<double> knots_;
};

/// Joint trajectories q_j(t) = Σᵢ p[j·n + i] N_i(t / k_t) for j < J: the parameters are
/// joint-major (all control points of joint 0, then joint 1, ...).
class SplineTrajectory {
 public:
  SplineTrajectory(BSpline spline, int num_joints);

  const BSpline& spline() const { return spline_; }
  int numJoints() const { return num_joints_; }
  int numParams() const { return num_joints_ * spline_.size(); }  //!< N_SPLINE

  /// out(k, j) = dᵏ q_j / dtᵏ at real time t ∈ [0, k_t] for k ≤ order (≤ 3); derivatives
  /// with respect to normalized time are divided by k_tᵏ. No allocation.
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& p, double t, double kt, int order,
                Eigen::Ref<Eigen::MatrixXd> out) const;

 private:
  BSpline spline_;
  int num_joints_;
};

/// The cyclic subspace p = P z + p0: every z gives a trajectory whose first `orders`
/// derivatives (q, q̇, q̈ for orders = 3) at the end of the step equal the leg-swapped values
/// at its start, q⁽ᵏ⁾(k_t) = S q⁽ᵏ⁾(0).
///
/// Derivation: with a clamped basis, dᵏq_j/dsᵏ at s = 0 depends only on the first k + 1
/// control points of joint j and at s = 1 only on the last k + 1. For each joint the
/// `orders` conditions read E c_j^end = A c_{S(j)}^start with A(k, i) = N_i⁽ᵏ⁾(0) and
/// E(k, i) = N_{n−r+i}⁽ᵏ⁾(1), both r × r triangular and invertible. So the last r control
/// points of every joint are eliminated, c_j^end = E⁻¹ A c_{S(j)}^start, and z collects the
/// first n − r control points of each joint: dim z = J (n − r) = 6 · 29 = 174 for the
/// default n = 32, r = 3 (N_SPLINE = 192 minus 18 conditions). The conditions are
/// homogeneous, so p0 = 0. (The paper reports 132 = 192 − 60 dimensions, i.e. ten conditions
/// per joint; it does not say which. Matching all derivatives a quintic can have, r = 5,
/// gives 162.) P is sparse: identity rows plus r × r blocks, which keeps the NLP Jacobian
/// sparse.
class CyclicSubspace {
 public:
  /// `leg_swap[j]` is the joint that j becomes after the step (an involution); `orders`
  /// ∈ [1, degree] and n ≥ 2 · orders.
  CyclicSubspace(const SplineTrajectory& trajectory, const std::vector<int>& leg_swap,
                 int orders = 3);

  /// Not cyclic: the subspace of a transition step between two gaits. The first `orders`
  /// control points of every joint are fixed at those of `p_start` and the last `orders` at
  /// those of `p_end` (so q, q̇, q̈ at both ends are theirs, in this trajectory's time); z
  /// collects the n − 2 · orders others of each joint, and p0 holds the fixed ones. Throws
  /// std::invalid_argument unless both have N_SPLINE entries and n > 2 · orders.
  static CyclicSubspace withFixedEnds(const SplineTrajectory& trajectory, const Eigen::VectorXd& p_start,
                                      const Eigen::VectorXd& p_end, int orders = 3);
  /// False for withFixedEnds(): the step's ends are given rather than matched to each other.
  bool cyclic() const { return cyclic_; }

  int dimension() const { return static_cast<int>(free_.size()); }
  int orders() const { return orders_; }
  const Eigen::SparseMatrix<double>& P() const { return P_; }
  const Eigen::VectorXd& p0() const { return p0_; }

  /// p = P z + p0.
  Eigen::VectorXd toP(const Eigen::VectorXd& z) const;
  /// p = P z + p0 into `p` (no allocation once `p` has N_SPLINE entries).
  void toP(const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd& p) const;
  /// The z of a cyclic p (its free control points); exact inverse of toP on the subspace.
  Eigen::VectorXd toZ(const Eigen::VectorXd& p) const;
  /// Index in p of each z coordinate.
  const std::vector<int>& freeIndices() const { return free_; }

 private:
  CyclicSubspace() = default;
  int orders_ = 3;
  bool cyclic_ = true;
  std::vector<int> free_;
  Eigen::SparseMatrix<double> P_;
  Eigen::VectorXd p0_;
};

}  // namespace gaitsweep::spline
