#include "gaitsweep/learn/svr.hpp"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "gaitsweep/learn/parallel.hpp"
#include "smo.hpp"

namespace gaitsweep::learn {

SvrLearner::SvrLearner(const SvrOptions& options) : o_(options) {}

std::string SvrLearner::name() const {
  std::ostringstream o;
  o << (o_.type == SvrType::kEpsilon ? "epssvr(" : "nusvr(") << (o_.kernel == SvrKernel::kRbf ? "rbf" : "poly")
    << ", C=" << o_.C << ", " << (o_.type == SvrType::kEpsilon ? "epsilon=" : "nu=")
    << (o_.type == SvrType::kEpsilon ? o_.epsilon : o_.nu) << ", gamma=" << o_.gamma;
  if (o_.kernel == SvrKernel::kPoly) o << ", degree=" << o_.degree << ", coef0=" << o_.coef0;
  o << ")";
  return o.str();
}

double SvrLearner::kernel(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  if (o_.kernel == SvrKernel::kRbf) return std::exp(-o_.gamma * (a - b).squaredNorm());
  const double base = o_.gamma * a.dot(b) + o_.coef0;
  double r = 1.0;
  for (int i = 0; i < o_.degree; ++i) r *= base;
  return r;
}

void SvrLearner::fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  checkFitShapes(o_.type == SvrType::kEpsilon ? "epssvr" : "nusvr", K, Z, 2);
  if (!(o_.C > 0.0) || !(o_.tolerance > 0.0) || !(o_.epsilon >= 0.0) || !(o_.nu > 0.0 && o_.nu <= 1.0) ||
      !(o_.gamma > 0.0) || o_.degree < 1)
    throw std::invalid_argument("svr: needs C > 0, tolerance > 0, epsilon >= 0, nu in (0, 1], gamma > 0, degree >= 1");
  const int n = static_cast<int>(K.rows()), m = static_cast<int>(Z.cols());
  scaler_.fit(K);
  Standardizer ys;
  ys.fit(Z);
  std::vector<Eigen::Vector2d> X(n);
  for (int i = 0; i < n; ++i) X[i] = scaler_.apply(Eigen::Vector2d(K(i, 0), K(i, 1)));
  Eigen::MatrixXd kernel_matrix(n, n);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r <= c; ++r) kernel_matrix(r, c) = kernel_matrix(c, r) = kernel(X[r], X[c]);
  const detail::SmoKernel gram(std::move(kernel_matrix));  // shared by every output's dual

  // Dense dual coefficients per training point (n × m), filled by the output threads.
  Eigen::MatrixXd dual = Eigen::MatrixXd::Zero(n, m);
  Eigen::VectorXd rho(m);
  // Outputs in fixed chains of neighbours: each starts from the previous one's dual (a feasible
  // point of the same problem, and near the optimum: neighbouring spline coefficients are alike).
  // The chains, not the threads, fix every start, so the model does not depend on the threads.
  constexpr int kChain = 8;
  const int chains = (m + kChain - 1) / kChain;
  parallelFor(chains, std::min(chains, threadCount(o_.threads)), [&](int c) {
    Eigen::VectorXd y(n);
    detail::SmoSolution previous;
    for (int j = c * kChain; j < std::min(m, (c + 1) * kChain); ++j) {
      y = (Z.col(j).array() - ys.mean[j]) / ys.scale[j];
      const detail::SmoSolution* start = j > c * kChain ? &previous : nullptr;
      detail::SmoSolution s = o_.type == SvrType::kEpsilon
                                  ? detail::solveEpsilonSvr(gram, y, o_.C, o_.epsilon, o_.tolerance, start)
                                  : detail::solveNuSvr(gram, y, o_.C, o_.nu, o_.tolerance, start);
      dual.col(j) = s.coef;
      rho[j] = s.rho;
      previous = std::move(s);
    }
  });

  std::vector<int> used;
  for (int i = 0; i < n; ++i)
    if ((dual.row(i).array() != 0.0).any()) used.push_back(i);
  S_.resize(static_cast<Eigen::Index>(used.size()), 2);
  A_.resize(static_cast<Eigen::Index>(used.size()), m);
  for (std::size_t s = 0; s < used.size(); ++s) {
    S_.row(static_cast<Eigen::Index>(s)) = X[used[s]].transpose();
    A_.row(static_cast<Eigen::Index>(s)) = dual.row(used[s]).cwiseProduct(ys.scale.transpose());
  }
  offset_ = ys.mean - ys.scale.cwiseProduct(rho);
}

void SvrLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  constexpr int kChunk = 256;  // kernel row in stack-sized chunks
  std::array<double, kChunk> row;
  const Eigen::Vector2d x = scaler_.apply(k);
  out = offset_;
  for (Eigen::Index begin = 0; begin < S_.rows(); begin += kChunk) {
    const Eigen::Index len = std::min<Eigen::Index>(kChunk, S_.rows() - begin);
    Eigen::Map<Eigen::ArrayXd> r(row.data(), len);
    if (o_.kernel == SvrKernel::kRbf)  // vectorized (Eigen's packet exp)
      r = (-o_.gamma * ((S_.col(0).segment(begin, len).array() - x[0]).square() +
                        (S_.col(1).segment(begin, len).array() - x[1]).square()))
              .exp();
    else
      for (Eigen::Index i = 0; i < len; ++i) row[i] = kernel(x, S_.row(begin + i).transpose());
    out.noalias() += A_.middleRows(begin, len).transpose() * Eigen::Map<const Eigen::VectorXd>(row.data(), len);
  }
}

LearnerState SvrLearner::state() const {
  LearnerState s;
  s.kind = o_.type == SvrType::kEpsilon ? "epssvr" : "nusvr";
  s.scalars["poly_kernel"] = o_.kernel == SvrKernel::kPoly ? 1.0 : 0.0;
  s.scalars["C"] = o_.C;
  s.scalars["epsilon"] = o_.epsilon;
  s.scalars["nu"] = o_.nu;
  s.scalars["gamma"] = o_.gamma;
  s.scalars["coef0"] = o_.coef0;
  s.scalars["degree"] = o_.degree;
  scaler_.store(s);
  s.arrays["support_vectors"] = S_;
  s.arrays["dual"] = A_;
  s.arrays["offset"] = offset_;
  return s;
}

void SvrLearner::restore(const LearnerState& s) {
  o_.type = s.kind == "epssvr" ? SvrType::kEpsilon : SvrType::kNu;
  o_.kernel = s.scalar("poly_kernel") != 0.0 ? SvrKernel::kPoly : SvrKernel::kRbf;
  o_.C = s.scalar("C");
  o_.epsilon = s.scalar("epsilon");
  o_.nu = s.scalar("nu");
  o_.gamma = s.scalar("gamma");
  o_.coef0 = s.scalar("coef0");
  const double degree = s.scalar("degree");
  if (!(degree >= 1 && degree <= 9)) throw std::runtime_error(s.kind + ": kernel degree out of range");
  o_.degree = static_cast<int>(degree);
  scaler_.load(s);
  S_ = s.array("support_vectors", -1, 2);
  A_ = s.array("dual", S_.rows(), -1);
  offset_ = s.array("offset", A_.cols(), 1);
}

}  // namespace gaitsweep::learn
