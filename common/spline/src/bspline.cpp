#include "gaitsweep/spline/bspline.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/LU>

namespace gaitsweep::spline {

BSpline::BSpline(int degree, int num_control_points) : degree_(degree), n_(num_control_points) {
  if (degree < 1 || degree > kMaxDegree)
    throw std::invalid_argument("spline degree " + std::to_string(degree) + " must be in [1, " +
                                std::to_string(kMaxDegree) + "]");
  if (num_control_points < degree + 1)
    throw std::invalid_argument("spline control_points " + std::to_string(num_control_points) +
                                " must be at least degree + 1 = " + std::to_string(degree + 1));
  knots_.assign(n_ + degree_ + 1, 0.0);
  const int intervals = n_ - degree_;
  for (int i = degree_ + 1; i < n_; ++i) knots_[i] = static_cast<double>(i - degree_) / intervals;
  for (int i = n_; i < n_ + degree_ + 1; ++i) knots_[i] = 1.0;
}

int BSpline::span(double s) const {
  if (s >= 1.0) return n_ - 1;
  if (s <= 0.0) return degree_;
  // Uniform interior knots: the span is a direct index computation.
  const int intervals = n_ - degree_;
  int i = degree_ + static_cast<int>(s * intervals);
  i = std::clamp(i, degree_, n_ - 1);
  while (i > degree_ && s < knots_[i]) --i;  // guard against rounding at knot values
  while (i < n_ - 1 && s >= knots_[i + 1]) ++i;
  return i;
}

void BSpline::basis(double s, int order, BasisRow& row) const {
  // The NURBS Book (Piegl & Tiller), algorithm A2.3, on fixed-size stack arrays.
  if (order < 0 || order > kMaxDerivative)
    throw std::invalid_argument("basis derivative order " + std::to_string(order) +
                                " must be in [0, " + std::to_string(kMaxDerivative) + "]");
  s = std::clamp(s, 0.0, 1.0);
  const int p = degree_;
  const int i = span(s);
  const int nd = std::min(order, p);
  const std::vector<double>& U = knots_;
  double ndu[kMaxDegree + 1][kMaxDegree + 1];
  double left[kMaxDegree + 1], right[kMaxDegree + 1];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = s - U[i + 1 - j];
    right[j] = U[i + j] - s;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  row.first = i - p;
  row.count = p + 1;
  for (int k = 0; k <= order; ++k) row.value[k].fill(0.0);
  for (int j = 0; j <= p; ++j) row.value[0][j] = ndu[j][p];
  double a[2][kMaxDegree + 1];
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= nd; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = r - 1 <= pk ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      row.value[k][r] = d;
      std::swap(s1, s2);
    }
  }
  double factor = p;
  for (int k = 1; k <= nd; ++k) {
    for (int j = 0; j <= p; ++j) row.value[k][j] *= factor;
    factor *= (p - k);
  }
}

SplineTrajectory::SplineTrajectory(BSpline spline, int num_joints)
    : spline_(std::move(spline)), num_joints_(num_joints) {
  if (num_joints < 1)
    throw std::invalid_argument("number of joints " + std::to_string(num_joints) +
                                " must be positive");
}

void SplineTrajectory::evaluate(const Eigen::Ref<const Eigen::VectorXd>& p, double t, double kt,
                                int order, Eigen::Ref<Eigen::MatrixXd> out) const {
  if (out.rows() <= order || out.cols() < num_joints_)
    throw std::invalid_argument("trajectory output has " + std::to_string(out.rows()) + " x " +
                                std::to_string(out.cols()) + " entries; order " +
                                std::to_string(order) + " needs at least " +
                                std::to_string(order + 1) + " x " + std::to_string(num_joints_));
  BasisRow row;
  spline_.basis(t / kt, order, row);
  const int n = spline_.size();
  double scale = 1.0;
  for (int k = 0; k <= order; ++k) {
    for (int j = 0; j < num_joints_; ++j) {
      double sum = 0.0;
      for (int i = 0; i < row.count; ++i) sum += row.value[k][i] * p[j * n + row.first + i];
      out(k, j) = sum * scale;
    }
    scale /= kt;
  }
}

CyclicSubspace::CyclicSubspace(const SplineTrajectory& trajectory,
                               const std::vector<int>& leg_swap, int orders)
    : orders_(orders) {
  const int J = trajectory.numJoints();
  const int n = trajectory.spline().size();
  const int r = orders;
  if (static_cast<int>(leg_swap.size()) != J)
    throw std::invalid_argument("leg swap has " + std::to_string(leg_swap.size()) +
                                " entries; expected " + std::to_string(J));
  for (int j = 0; j < J; ++j)
    if (leg_swap[j] < 0 || leg_swap[j] >= J || leg_swap[leg_swap[j]] != j)
      throw std::invalid_argument("leg swap must be an involution of the joint indices");
  if (r < 1 || r > trajectory.spline().degree() || n < 2 * r)
    throw std::invalid_argument("cyclic orders " + std::to_string(r) +
                                " must be in [1, degree] with control_points >= 2 * orders");

  BasisRow start, end;
  trajectory.spline().basis(0.0, r - 1, start);
  trajectory.spline().basis(1.0, r - 1, end);
  Eigen::MatrixXd A(r, r), E(r, r);
  for (int k = 0; k < r; ++k)
    for (int i = 0; i < r; ++i) {
      A(k, i) = start.value[k][i];                   // start.first == 0
      E(k, i) = end.value[k][end.count - r + i];     // last r of the last span
    }
  const Eigen::MatrixXd map = E.partialPivLu().solve(A);  // c_end = map · c_start

  const int free_per_joint = n - r;
  for (int j = 0; j < J; ++j)
    for (int i = 0; i < free_per_joint; ++i) free_.push_back(j * n + i);

  std::vector<Eigen::Triplet<double>> triplets;
  for (int j = 0; j < J; ++j) {
    for (int i = 0; i < free_per_joint; ++i)
      triplets.emplace_back(j * n + i, j * free_per_joint + i, 1.0);
    const int sj = leg_swap[j];
    for (int e = 0; e < r; ++e)
      for (int i = 0; i < r; ++i)
        if (map(e, i) != 0.0)
          triplets.emplace_back(j * n + n - r + e, sj * free_per_joint + i, map(e, i));
  }
  P_.resize(J * n, dimension());
  P_.setFromTriplets(triplets.begin(), triplets.end());
  P_.makeCompressed();
  p0_ = Eigen::VectorXd::Zero(J * n);
}

CyclicSubspace CyclicSubspace::withFixedEnds(const SplineTrajectory& trajectory, const Eigen::VectorXd& p_start,
                                             const Eigen::VectorXd& p_end, int orders) {
  const int J = trajectory.numJoints();
  const int n = trajectory.spline().size();
  const int r = orders;
  if (p_start.size() != trajectory.numParams() || p_end.size() != trajectory.numParams())
    throw std::invalid_argument("fixed ends: the gaits have " + std::to_string(p_start.size()) + " and " +
                                std::to_string(p_end.size()) + " spline parameters; expected " +
                                std::to_string(trajectory.numParams()));
  if (r < 1 || r > trajectory.spline().degree() || n <= 2 * r)
    throw std::invalid_argument("fixed ends: orders " + std::to_string(r) +
                                " must be in [1, degree] with control_points > 2 * orders");
  CyclicSubspace s;
  s.orders_ = r;
  s.cyclic_ = false;
  s.p0_ = Eigen::VectorXd::Zero(J * n);
  std::vector<Eigen::Triplet<double>> triplets;
  for (int j = 0; j < J; ++j)
    for (int i = 0; i < n; ++i) {
      const int pi = j * n + i;
      if (i < r) s.p0_[pi] = p_start[pi];
      else if (i >= n - r) s.p0_[pi] = p_end[pi];
      else {
        triplets.emplace_back(pi, static_cast<int>(s.free_.size()), 1.0);
        s.free_.push_back(pi);
      }
    }
  s.P_.resize(J * n, s.dimension());
  s.P_.setFromTriplets(triplets.begin(), triplets.end());
  s.P_.makeCompressed();
  return s;
}

Eigen::VectorXd CyclicSubspace::toP(const Eigen::VectorXd& z) const {
  if (z.size() != dimension())
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " entries; expected " +
                                std::to_string(dimension()));
  return P_ * z + p0_;
}

void CyclicSubspace::toP(const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd& p) const {
  if (z.size() != dimension())
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " entries; expected " +
                                std::to_string(dimension()));
  p.resize(P_.rows());
  p.noalias() = P_ * z;
  p += p0_;
}

Eigen::VectorXd CyclicSubspace::toZ(const Eigen::VectorXd& p) const {
  if (p.size() != P_.rows())
    throw std::invalid_argument("p has " + std::to_string(p.size()) + " entries; expected " +
                                std::to_string(P_.rows()));
  Eigen::VectorXd z(dimension());
  for (int i = 0; i < dimension(); ++i) z[i] = p[free_[i]] - p0_[free_[i]];
  return z;
}

}  // namespace gaitsweep::spline
