#include "gaitsweep/learn/gpr.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace gaitsweep::learn {

Correlation correlationFromName(const std::string& name) {
  if (name == "squared_exponential") return Correlation::kSquaredExponential;
  if (name == "absolute_exponential") return Correlation::kAbsoluteExponential;
  if (name == "cubic") return Correlation::kCubic;
  if (name == "linear") return Correlation::kLinear;
  throw std::invalid_argument("correlation = " + name +
                              " (allowed: squared_exponential, absolute_exponential, cubic, linear)");
}

const char* correlationName(Correlation c) {
  switch (c) {
    case Correlation::kSquaredExponential: return "squared_exponential";
    case Correlation::kAbsoluteExponential: return "absolute_exponential";
    case Correlation::kCubic: return "cubic";
    case Correlation::kLinear: return "linear";
  }
  return "?";
}

/// One dimension's factor of the correlation (every correlation is a product over dimensions).
double correlate1(Correlation c, double theta, double d) {
  switch (c) {
    case Correlation::kSquaredExponential: return std::exp(-theta * d * d);
    case Correlation::kAbsoluteExponential: return std::exp(-theta * d);
    case Correlation::kCubic: {
      const double x = std::min(1.0, theta * d);
      return 1.0 - x * x * (3.0 - 2.0 * x);
    }
    case Correlation::kLinear: return std::max(0.0, 1.0 - theta * d);
  }
  return 0.0;
}

double correlate(Correlation c, const Eigen::Vector2d& theta, const Eigen::Vector2d& d) {
  switch (c) {
    case Correlation::kSquaredExponential: return std::exp(-(theta[0] * d[0] * d[0] + theta[1] * d[1] * d[1]));
    case Correlation::kAbsoluteExponential: return std::exp(-(theta[0] * d[0] + theta[1] * d[1]));
    case Correlation::kCubic: {
      double r = 1.0;
      for (int i = 0; i < 2; ++i) {
        const double x = std::min(1.0, theta[i] * d[i]);
        r *= 1.0 - x * x * (3.0 - 2.0 * x);
      }
      return r;
    }
    case Correlation::kLinear: return std::max(0.0, 1.0 - theta[0] * d[0]) * std::max(0.0, 1.0 - theta[1] * d[1]);
  }
  return 0.0;
}

namespace {

/// One evaluation of the kriging equations at θ (standardized data).
struct Kriging {
  bool ok = false;
  double likelihood = -std::numeric_limits<double>::infinity();
  Eigen::MatrixXd L;      // chol(R), lower
  Eigen::VectorXd Ft;     // L⁻¹ F
  double G = 1.0;         // ‖Ft‖
  Eigen::RowVectorXd beta;
  Eigen::MatrixXd rho;    // L⁻¹ Y − Ft β
  Eigen::VectorXd sigma2;
};

template <class XMatrix>
Kriging krige(Correlation c, double nugget, const Eigen::Vector2d& theta, const XMatrix& X, const Eigen::MatrixXd& Y) {
  const Eigen::Index n = X.rows();
  Kriging k;
  Eigen::MatrixXd R(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    R(i, i) = 1.0 + nugget;
    for (Eigen::Index j = i + 1; j < n; ++j)
      R(j, i) = R(i, j) = correlate(c, theta, (X.row(i) - X.row(j)).cwiseAbs().transpose());
  }
  Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success) return k;
  k.L = llt.matrixL();
  if (!(k.L.diagonal().array() > 0.0).all()) return k;
  const auto Ltri = k.L.triangularView<Eigen::Lower>();
  k.Ft = Ltri.solve(Eigen::VectorXd::Ones(n));
  k.G = k.Ft.norm();
  const Eigen::MatrixXd Yt = Ltri.solve(Y);
  k.beta = (k.Ft.transpose() * Yt) / (k.G * k.G);
  k.rho = Yt - k.Ft * k.beta;
  k.sigma2 = k.rho.colwise().squaredNorm().transpose() / static_cast<double>(n);
  // det(R)^{1/n} as the product of diag(L)^{2/n}, as the old GaussianProcess computed it.
  double det = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) det *= std::pow(k.L(i, i), 2.0 / static_cast<double>(n));
  k.likelihood = -k.sigma2.sum() * det;
  k.ok = std::isfinite(k.likelihood);
  if (!k.ok) k.likelihood = -std::numeric_limits<double>::infinity();
  return k;
}

/// Nelder–Mead on f over a box (points are projected into it), minimizing.
template <class F>
std::pair<Eigen::Vector2d, double> nelderMead(const F& f, Eigen::Vector2d x0, double lo, double hi, int max_evals) {
  const auto clamp = [&](Eigen::Vector2d x) { return x.cwiseMax(lo).cwiseMin(hi); };
  std::array<Eigen::Vector2d, 3> p;
  std::array<double, 3> v;
  p[0] = clamp(x0);
  p[1] = clamp(p[0] + Eigen::Vector2d(p[0][0] + 0.5 <= hi ? 0.5 : -0.5, 0.0));
  p[2] = clamp(p[0] + Eigen::Vector2d(0.0, p[0][1] + 0.5 <= hi ? 0.5 : -0.5));
  int evals = 0;
  const auto eval = [&](const Eigen::Vector2d& x) {
    ++evals;
    return f(x);
  };
  for (int i = 0; i < 3; ++i) v[i] = eval(p[i]);
  while (evals < max_evals) {
    std::array<int, 3> o{0, 1, 2};
    std::sort(o.begin(), o.end(), [&](int a, int b) { return v[a] < v[b]; });
    const int best = o[0], mid = o[1], worst = o[2];
    const double size = std::max((p[mid] - p[best]).cwiseAbs().maxCoeff(), (p[worst] - p[best]).cwiseAbs().maxCoeff());
    if (size < 1e-4 || std::abs(v[worst] - v[best]) <= 1e-12 * std::max(1e-300, std::abs(v[best]))) break;
    const Eigen::Vector2d centroid = (p[best] + p[mid]) / 2.0;
    const Eigen::Vector2d r = clamp(centroid + (centroid - p[worst]));
    const double fr = eval(r);
    if (fr < v[best]) {
      const Eigen::Vector2d e = clamp(centroid + 2.0 * (centroid - p[worst]));
      const double fe = eval(e);
      if (fe < fr) p[worst] = e, v[worst] = fe;
      else p[worst] = r, v[worst] = fr;
    } else if (fr < v[mid]) {
      p[worst] = r, v[worst] = fr;
    } else {
      const Eigen::Vector2d cpt = clamp(centroid + 0.5 * (p[worst] - centroid));
      const double fc = eval(cpt);
      if (fc < v[worst]) {
        p[worst] = cpt, v[worst] = fc;
      } else {
        for (int i : {mid, worst}) {
          p[i] = clamp(p[best] + 0.5 * (p[i] - p[best]));
          v[i] = eval(p[i]);
        }
      }
    }
  }
  const int best = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
  return {p[best], v[best]};
}

}  // namespace

GprLearner::GprLearner(const GprOptions& options) : o_(options) { theta_ = o_.theta0; }

std::string GprLearner::name() const {
  std::ostringstream o;
  o << "gpr(" << correlationName(o_.correlation) << ", nugget=" << o_.nugget << ", theta=[" << theta_[0] << ", "
    << theta_[1] << "])";
  return o.str();
}

double GprLearner::reducedLikelihood(Correlation c, double nugget, const Eigen::Vector2d& theta,
                                     const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  return krige(c, nugget, theta, X, Y).likelihood;
}

void GprLearner::fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  checkFitShapes("gpr", K, Z, 2);
  const Eigen::Index n = K.rows();
  scaler_.fit(K);
  Standardizer ys;
  ys.fit(Z);
  X_.resize(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) X_.row(i) = scaler_.apply(Eigen::Vector2d(K(i, 0), K(i, 1))).transpose();
  const Eigen::MatrixXd Y = (Z.rowwise() - ys.mean.transpose()).array().rowwise() / ys.scale.transpose().array();

  theta_ = o_.theta0;
  if (o_.optimize) {
    const double lo = std::log10(o_.theta_lower), hi = std::log10(o_.theta_upper);
    const auto objective = [&](const Eigen::Vector2d& logt) {
      const Eigen::Vector2d t(std::pow(10.0, logt[0]), std::pow(10.0, logt[1]));
      const double l = krige(o_.correlation, o_.nugget, t, X_, Y).likelihood;
      return std::isfinite(l) ? -l : std::numeric_limits<double>::max();
    };
    std::mt19937_64 rng(o_.seed);
    std::uniform_real_distribution<double> u(lo, hi);
    double best = std::numeric_limits<double>::infinity();
    for (int start = 0; start <= o_.restarts; ++start) {
      const Eigen::Vector2d x0 = start == 0 ? Eigen::Vector2d(std::log10(o_.theta0[0]), std::log10(o_.theta0[1]))
                                            : Eigen::Vector2d(u(rng), u(rng));
      const auto [x, f] = nelderMead(objective, x0, lo, hi, 80);
      if (f < best) {
        best = f;
        theta_ = Eigen::Vector2d(std::pow(10.0, x[0]), std::pow(10.0, x[1]));
      }
    }
  }
  const Kriging k = krige(o_.correlation, o_.nugget, theta_, X_, Y);
  if (!k.ok)
    throw std::invalid_argument("gpr: the correlation matrix is not positive definite at theta = [" +
                                std::to_string(theta_[0]) + ", " + std::to_string(theta_[1]) +
                                "]; raise the nugget");
  likelihood_ = k.likelihood;
  const Eigen::MatrixXd gamma = k.L.transpose().triangularView<Eigen::Upper>().solve(k.rho);
  A_ = gamma * ys.scale.asDiagonal();
  offset_ = ys.mean + ys.scale.cwiseProduct(k.beta.transpose());
  L_ = k.L;
  Ft_ = k.Ft;
  G_ = k.G;
  sigma2_ = k.sigma2.cwiseProduct(ys.scale.cwiseAbs2());
  indexLevels();
}

void GprLearner::indexLevels() {
  // Training inputs on a grid take few distinct values per dimension: the correlation's factor
  // of each value is then computed once (22 + 11 instead of 242 on the paper's grid).
  separable_ = false;
  for (int d = 0; d < 2; ++d) {
    levels_[d].clear();
    level_of_[d].resize(static_cast<std::size_t>(X_.rows()));
    std::vector<double> sorted(X_.col(d).data(), X_.col(d).data() + X_.rows());
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    levels_[d] = sorted;
    for (Eigen::Index i = 0; i < X_.rows(); ++i)
      level_of_[d][static_cast<std::size_t>(i)] = static_cast<int>(
          std::lower_bound(sorted.begin(), sorted.end(), X_(i, d)) - sorted.begin());
  }
  const std::size_t levels = levels_[0].size() + levels_[1].size();
  separable_ = levels_[0].size() <= kMaxLevels && levels_[1].size() <= kMaxLevels &&
               2 * levels <= static_cast<std::size_t>(X_.rows());
}

void GprLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  constexpr int kChunk = 256;
  std::array<double, kChunk> row;
  std::array<double, kMaxLevels> f0, f1;
  const Eigen::Vector2d x = scaler_.apply(k);
  if (separable_) {
    for (std::size_t a = 0; a < levels_[0].size(); ++a)
      f0[a] = correlate1(o_.correlation, theta_[0], std::abs(levels_[0][a] - x[0]));
    for (std::size_t b = 0; b < levels_[1].size(); ++b)
      f1[b] = correlate1(o_.correlation, theta_[1], std::abs(levels_[1][b] - x[1]));
  }
  out = offset_;
  for (Eigen::Index begin = 0; begin < X_.rows(); begin += kChunk) {
    const Eigen::Index len = std::min<Eigen::Index>(kChunk, X_.rows() - begin);
    Eigen::Map<Eigen::ArrayXd> r(row.data(), len);
    const auto d0 = (X_.col(0).segment(begin, len).array() - x[0]).abs();
    const auto d1 = (X_.col(1).segment(begin, len).array() - x[1]).abs();
    if (separable_)
      for (Eigen::Index i = 0; i < len; ++i) {
        const auto j = static_cast<std::size_t>(begin + i);
        row[i] = f0[static_cast<std::size_t>(level_of_[0][j])] * f1[static_cast<std::size_t>(level_of_[1][j])];
      }
    // Otherwise the exponential correlations vectorized (Eigen's packet exp), the others per entry.
    else if (o_.correlation == Correlation::kAbsoluteExponential)
      r = (-(theta_[0] * d0 + theta_[1] * d1)).exp();
    else if (o_.correlation == Correlation::kSquaredExponential)
      r = (-(theta_[0] * d0.square() + theta_[1] * d1.square())).exp();
    else
      for (Eigen::Index i = 0; i < len; ++i)
        row[i] = correlate(o_.correlation, theta_, (X_.row(begin + i).transpose() - x).cwiseAbs());
    out.noalias() += A_.middleRows(begin, len).transpose() * Eigen::Map<const Eigen::VectorXd>(row.data(), len);
  }
}

Eigen::VectorXd GprLearner::variance(const Eigen::Vector2d& k) const {
  const Eigen::Vector2d x = scaler_.apply(k);
  Eigen::VectorXd r(X_.rows());
  for (Eigen::Index i = 0; i < X_.rows(); ++i)
    r[i] = correlate(o_.correlation, theta_, (X_.row(i).transpose() - x).cwiseAbs());
  const Eigen::VectorXd rt = L_.triangularView<Eigen::Lower>().solve(r);
  const double u = (Ft_.dot(rt) - 1.0) / G_;
  const double factor = std::max(0.0, 1.0 - rt.squaredNorm() + u * u);
  return sigma2_ * factor;
}

LearnerState GprLearner::state() const {
  LearnerState s;
  s.kind = "gpr";
  s.scalars["correlation"] = static_cast<double>(o_.correlation);
  s.scalars["nugget"] = o_.nugget;
  s.scalars["likelihood"] = likelihood_;
  s.scalars["G"] = G_;
  s.arrays["theta"] = theta_;
  scaler_.store(s);
  s.arrays["X"] = X_;
  s.arrays["gamma"] = A_;
  s.arrays["offset"] = offset_;
  s.arrays["L"] = L_;
  s.arrays["Ft"] = Ft_;
  s.arrays["sigma2"] = sigma2_;
  return s;
}

void GprLearner::restore(const LearnerState& s) {
  const double c = s.scalar("correlation");
  if (!(c >= 0 && c <= 3)) throw std::runtime_error("gpr: correlation out of range");
  o_.correlation = static_cast<Correlation>(static_cast<int>(c));
  o_.nugget = s.scalar("nugget");
  likelihood_ = s.scalar("likelihood");
  G_ = s.scalar("G");
  theta_ = s.array("theta", 2, 1);
  scaler_.load(s);
  X_ = s.array("X", -1, 2);
  A_ = s.array("gamma", X_.rows(), -1);
  offset_ = s.array("offset", A_.cols(), 1);
  L_ = s.array("L", X_.rows(), X_.rows());
  Ft_ = s.array("Ft", X_.rows(), 1);
  sigma2_ = s.array("sigma2", A_.cols(), 1);
  indexLevels();
}

}  // namespace gaitsweep::learn
