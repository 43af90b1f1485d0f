#include "smo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace gaitsweep::learn::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTau = 1e-12;  // curvature floor of a two-variable step (a flat pair)

/// The dual in 2n variables: α_k (sign +1) and α*_k (sign −1) for each training point k. With
/// c = α − α* and the residual w = z − K c, the negative signed gradient −y_t ∇_t is
/// v(α_k) = w_k − s and v(α*_k) = w_k + s, where s is ε (ε-SVR) or 0 (ν-SVR). Variable t may
/// move up (in the direction that raises v's owner's sign) when it is in I_up (α < C, α* > 0)
/// and down when it is in I_low (α > 0, α* < C); the KKT conditions hold to `tolerance` when
/// max over I_up of v − min over I_low of v < tolerance (for ν-SVR, within each sign).
/// The working pair is chosen by second-order gain (Fan, Chen and Lin, JMLR 6, 2005), and a
/// step moves c_i up and c_j down by the same λ, which keeps Σ c (and, within one sign,
/// Σ(α + α*)) fixed, and updates w with two kernel columns.
class Smo {
 public:
  Smo(const SmoKernel& K, const Eigen::VectorXd& z, double C, double shift, bool nu, double tolerance)
      : full_K_(K.K), full_R_(K.inverse_curvature), z_(z), all_(static_cast<int>(z.size())), n_(all_), C_(C),
        s_(shift), nu_(nu), tol_(tolerance), a_(Eigen::ArrayXd::Zero(n_)), b_(Eigen::ArrayXd::Zero(n_)),
        w_(z.array()) {
    resizeScratch();
  }

  /// ν-SVR's feasible start (libsvm's): Σ(α + α*) = C ν n, filled point by point.
  void startNu(double nu) {
    double sum = C_ * nu * n_ / 2.0;
    for (int k = 0; k < n_; ++k) {
      a_[k] = b_[k] = std::min(sum, C_);
      sum -= a_[k];
    }  // c = α − α* = 0, so w = z still
  }

  /// Starts from another output's dual variables (same K, C, ε or ν, so feasible here).
  void startFrom(const SmoSolution& s) {
    if (s.alpha.size() != n_ || s.alpha_star.size() != n_) throw std::invalid_argument("svr: start of another size");
    a_ = s.alpha.array();
    b_ = s.alpha_star.array();
    w_ -= (full_K_ * (s.alpha - s.alpha_star)).array();
  }

  SmoSolution solve() {
    SmoSolution out;
    const long limit = std::max<long>(10000000L, 200L * all_);
    const int period = std::min(all_, 1000);  // iterations between two shrinkings
    for (int k = 0; k < n_; ++k) mark(k);
    int i = -1, j = -1, countdown = period;
    bool near = false;  // the gap has once been within 10 tolerances: everything was put back then
    while (out.iterations < limit) {
      if (--countdown == 0) countdown = period, shrink();
      if (!select(i, j)) {
        if (n_ == all_) break;  // optimal on every variable
        unshrink();             // optimal on the active ones: check them all
        countdown = period;
        if (!select(i, j)) break;
      } else if (!near && gap_ <= 10.0 * tol_) {
        near = true;
        if (n_ < all_) {
          unshrink();
          countdown = period;
          continue;
        }
      }
      step(i, j);
      ++out.iterations;
    }
    if (n_ < all_) unshrink();
    out.converged = out.iterations < limit;
    out.alpha = a_.matrix();
    out.alpha_star = b_.matrix();
    out.coef = out.alpha - out.alpha_star;
    out.rho = nu_ ? rhoNu() : rhoEpsilon();
    return out;
  }

 private:
  double v(int t) const { return t < n_ ? w_[t] - s_ : w_[t - n_] + s_; }

  void resizeScratch() {
    for (int sign = 0; sign < 2; ++sign) {
      up_[sign].resize(n_);
      low_[sign].resize(n_);
      in_low_[sign].resize(n_);
      gain_[sign].resize(n_);
    }
  }

  /// Shrinking (libsvm's heuristic, here per training point): a variable only in I_up whose v
  /// lies below the least v of I_low, or only in I_low and above the largest v of I_up, is not
  /// chosen while that holds; a point both of whose variables are such leaves the active set,
  /// so the scans get shorter. The active points' K and 1/curvature are copied compactly.
  bool idle(double v, bool is_up, bool is_low, int sign) const {
    if (is_up && is_low) return false;
    return is_up ? v < low_level_[sign] : v > up_level_[sign];
  }
  void shrink() {
    std::vector<int> keep;
    keep.reserve(n_);
    for (int k = 0; k < n_; ++k) {
      const bool idle_a = idle(w_[k] - s_, a_[k] < C_, a_[k] > 0.0, 0);
      const bool idle_b = idle(w_[k] + s_, b_[k] > 0.0, b_[k] < C_, 1);
      if (!(idle_a && idle_b)) keep.push_back(k);
    }
    if (keep.size() < 2 || static_cast<int>(keep.size()) > n_ - n_ / 8) return;  // not worth a copy
    store();
    std::vector<int> index(keep.size());
    for (std::size_t m = 0; m < keep.size(); ++m) index[m] = active_.empty() ? keep[m] : active_[keep[m]];
    const Eigen::ArrayXd w = w_;
    n_ = static_cast<int>(keep.size());
    a_.resize(n_);
    b_.resize(n_);
    w_.resize(n_);
    for (int m = 0; m < n_; ++m) {
      a_[m] = all_a_[index[m]];
      b_[m] = all_b_[index[m]];
      w_[m] = w[keep[m]];
    }
    active_ = std::move(index);
    local_K_ = full_K_(active_, active_);
    local_R_ = full_R_(active_, active_);
    resizeScratch();
    for (int k = 0; k < n_; ++k) mark(k);
  }
  /// Writes the active variables back into the full arrays.
  void store() {
    if (active_.empty()) {
      all_a_ = a_;
      all_b_ = b_;
      return;
    }
    for (int m = 0; m < n_; ++m) {
      all_a_[active_[m]] = a_[m];
      all_b_[active_[m]] = b_[m];
    }
  }
  /// Every variable active again; w recomputed from the dual (z − K c), not accumulated.
  void unshrink() {
    store();
    n_ = all_;
    a_ = all_a_;
    b_ = all_b_;
    w_ = (z_ - full_K_ * (a_ - b_).matrix()).array();
    active_.clear();
    resizeScratch();
    for (int k = 0; k < n_; ++k) mark(k);
  }
  const Eigen::MatrixXd& K() const { return active_.empty() ? full_K_ : local_K_; }
  const Eigen::MatrixXd& R() const { return active_.empty() ? full_R_ : local_R_; }

  /// The set memberships of point k's two variables as additive and multiplicative masks, so
  /// that the scans below are arithmetic only (and vectorize): up_ 0 or −∞ (in I_up or not),
  /// low_ 0 or +∞ and in_low_ 1 or 0 (in I_low or not); index 0 is α, 1 is α*.
  void mark(int k) {
    up_[0][k] = a_[k] < C_ ? 0.0 : -kInf;
    up_[1][k] = b_[k] > 0.0 ? 0.0 : -kInf;
    low_[0][k] = a_[k] > 0.0 ? 0.0 : kInf;
    low_[1][k] = b_[k] < C_ ? 0.0 : kInf;
    in_low_[0][k] = a_[k] > 0.0 ? 1.0 : 0.0;
    in_low_[1][k] = b_[k] < C_ ? 1.0 : 0.0;
  }

  /// The maximal violators of I_up of both signs (v = w − s for α, w + s for α*): the maxima
  /// first (one pass, two independent reductions), then the first index attaining each; −1
  /// for an empty set.
  void maxUp(int& ia, double& va, int& ib, double& vb) const {
    const int n = n_;
    const double *w = w_.data(), *ua = up_[0].data(), *ub = up_[1].data(), s = s_;
    double ma = -kInf, mb = -kInf;
#pragma omp simd reduction(max : ma, mb)
    for (int k = 0; k < n; ++k) {
      const double xa = w[k] - s + ua[k], xb = w[k] + s + ub[k];
      ma = xa > ma ? xa : ma;
      mb = xb > mb ? xb : mb;
    }
    va = ma;
    vb = mb;
    ia = ib = -1;
    for (int k = 0; k < n && ia < 0 && ma > -kInf; ++k)
      if (w[k] - s + ua[k] == ma) ia = k;
    for (int k = 0; k < n && ib < 0 && mb > -kInf; ++k)
      if (w[k] + s + ub[k] == mb) ib = n + k;
  }

  /// The partners in I_low of both signs: of α-variables for the violator ia (level va), of
  /// α*-variables for ib (level vb): per sign the least v, for the stopping test, and the partner
  /// with the largest second-order decrease gap² / curvature (gain 0: none). One pass for the
  /// gains and the four reductions (independent chains), then the first index of each best.
  struct Partner {
    double vmin = kInf, gain = 0.0;
    int j = -1;
  };
  void bestLow(int ia, double va, int ib, double vb, Partner& pa, Partner& pb) {
    const int n = n_;
    const double* w = w_.data();
    const double *Ra = R().col(ia >= 0 ? ia % n : 0).data(), *Rb = R().col(ib >= 0 ? ib % n : 0).data();
    const double *la = low_[0].data(), *lb = low_[1].data(), *ina = in_low_[0].data(), *inb = in_low_[1].data();
    double *ga = gain_[0].data(), *gb = gain_[1].data();
    const double s = s_, level_a = ia >= 0 ? va : -kInf, level_b = ib >= 0 ? vb : -kInf;
    double vmin_a = kInf, vmin_b = kInf, best_a = 0.0, best_b = 0.0;
#pragma omp simd reduction(min : vmin_a, vmin_b) reduction(max : best_a, best_b)
    for (int k = 0; k < n; ++k) {
      const double vta = w[k] - s, vtb = w[k] + s;
      const double gap_a = std::max(level_a - vta, 0.0), gap_b = std::max(level_b - vtb, 0.0);
      const double gain_a = gap_a * gap_a * Ra[k] * ina[k], gain_b = gap_b * gap_b * Rb[k] * inb[k];
      ga[k] = gain_a;
      gb[k] = gain_b;
      const double ma = vta + la[k], mb = vtb + lb[k];
      vmin_a = ma < vmin_a ? ma : vmin_a;
      vmin_b = mb < vmin_b ? mb : vmin_b;
      best_a = gain_a > best_a ? gain_a : best_a;
      best_b = gain_b > best_b ? gain_b : best_b;
    }
    pa = {vmin_a, best_a, best_a > 0.0 ? static_cast<int>(std::find(ga, ga + n, best_a) - ga) : -1};
    pb = {vmin_b, best_b, best_b > 0.0 ? n + static_cast<int>(std::find(gb, gb + n, best_b) - gb) : -1};
  }

  /// The working pair (i up, j down); false when the KKT conditions hold to the tolerance.
  bool select(int& i, int& j) {
    int ia, ib;
    double va, vb;
    maxUp(ia, va, ib, vb);
    Partner pa, pb;
    if (!nu_) {  // one pool: the best violator of either sign, partners of either sign
      i = va >= vb ? ia : ib;
      const double vmax = std::max(va, vb);
      bestLow(i, vmax, i, vmax, pa, pb);
      j = pb.gain > pa.gain ? pb.j : pa.j;
      up_level_[0] = up_level_[1] = vmax;
      low_level_[0] = low_level_[1] = std::min(pa.vmin, pb.vmin);
      gap_ = vmax - low_level_[0];
      return j >= 0 && gap_ >= tol_;
    }
    bestLow(ia, va, ib, vb, pa, pb);
    up_level_[0] = va, up_level_[1] = vb, low_level_[0] = pa.vmin, low_level_[1] = pb.vmin;
    gap_ = std::max(va - pa.vmin, vb - pb.vmin);
    if (gap_ < tol_) return false;
    if (pb.gain > pa.gain) i = ib, j = pb.j;
    else i = ia, j = pa.j;
    return j >= 0;
  }

  void step(int i, int j) {
    const int ki = i % n_, kj = j % n_;
    const double cap_i = i < n_ ? C_ - a_[ki] : b_[ki], cap_j = j < n_ ? a_[kj] : C_ - b_[kj];
    const double lambda = std::min({(v(i) - v(j)) * R()(ki, kj), cap_i, cap_j});
    if (i < n_) a_[ki] = lambda == cap_i ? C_ : std::min(C_, a_[ki] + lambda);
    else b_[ki] = lambda == cap_i ? 0.0 : std::max(0.0, b_[ki] - lambda);
    if (j < n_) a_[kj] = lambda == cap_j ? 0.0 : std::max(0.0, a_[kj] - lambda);
    else b_[kj] = lambda == cap_j ? C_ : std::min(C_, b_[kj] + lambda);
    mark(ki);
    mark(kj);
    const double *Ki = K().col(ki).data(), *Kj = K().col(kj).data();
    double* w = w_.data();
    const int n = n_;
#pragma omp simd
    for (int k = 0; k < n; ++k) w[k] -= lambda * (Ki[k] - Kj[k]);
  }

  /// The offset from the α variables and/or the α* ones, as bias values x(t): free variables
  /// give it exactly (averaged), bounded ones bracket it.
  template <class Value>
  double bias(bool alpha, bool alpha_star, Value value) const {
    double upper = kInf, lower = -kInf, sum = 0.0;
    int free = 0;
    const auto take = [&](double x, bool at_upper, bool at_lower) {
      if (at_upper) lower = std::max(lower, x);
      else if (at_lower) upper = std::min(upper, x);
      else sum += x, ++free;
    };
    if (alpha)
      for (int k = 0; k < n_; ++k) take(value(k), a_[k] >= C_, a_[k] <= 0.0);
    if (alpha_star)
      for (int k = 0; k < n_; ++k) take(value(n_ + k), b_[k] <= 0.0, b_[k] >= C_);
    return free > 0 ? sum / free : (upper + lower) / 2.0;
  }

  /// ε-SVR: ρ = y_t ∇_t = −v(t) on the free variables.
  double rhoEpsilon() const {
    return bias(true, true, [&](int t) { return -v(t); });
  }

  /// ν-SVR: each sign has its own level r± of ∇ (∇ = −v for α, +v for α*); ρ = (r+ − r−)/2.
  double rhoNu() const {
    const double rp = bias(true, false, [&](int t) { return -v(t); });
    const double rn = -bias(false, true, [&](int t) { return -v(t); });
    return (rp - rn) / 2.0;
  }

  const Eigen::MatrixXd& full_K_;
  const Eigen::MatrixXd& full_R_;
  const Eigen::VectorXd& z_;
  int all_;  // training points
  int n_;    // active points (all_ unless shrunk)
  double C_, s_;
  bool nu_;
  double tol_;
  Eigen::ArrayXd a_, b_, w_;
  Eigen::ArrayXd all_a_, all_b_;               // every point's α, α* while some are shrunk
  std::vector<int> active_;                    // the active points (empty: all, in order)
  Eigen::MatrixXd local_K_, local_R_;          // K and 1/curvature of the active points
  double up_level_[2] = {kInf, kInf}, low_level_[2] = {-kInf, -kInf}, gap_ = kInf;  // of the last select
  Eigen::ArrayXd up_[2], low_[2], in_low_[2];  // set memberships (see mark)
  Eigen::ArrayXd gain_[2];                     // scratch of the partner search
};

void checkInputs(const SmoKernel& K, const Eigen::VectorXd& z, double C, double tolerance) {
  if (K.size() != z.size() || z.size() < 1)
    throw std::invalid_argument("svr: kernel matrix and targets disagree in size");
  if (!(C > 0.0) || !(tolerance > 0.0)) throw std::invalid_argument("svr: C and the tolerance must be > 0");
}

}  // namespace

SmoKernel::SmoKernel(Eigen::MatrixXd kernel) : K(std::move(kernel)), inverse_curvature(K.rows(), K.cols()) {
  if (K.rows() != K.cols()) throw std::invalid_argument("svr: kernel matrix not square");
  for (Eigen::Index c = 0; c < K.cols(); ++c)
    for (Eigen::Index r = 0; r < K.rows(); ++r)
      inverse_curvature(r, c) = 1.0 / std::max(kTau, K(r, r) + K(c, c) - 2.0 * K(r, c));
}

SmoSolution solveEpsilonSvr(const SmoKernel& K, const Eigen::VectorXd& z, double C, double epsilon,
                            double tolerance, const SmoSolution* start) {
  checkInputs(K, z, C, tolerance);
  if (!(epsilon >= 0.0)) throw std::invalid_argument("svr: epsilon must be >= 0");
  Smo smo(K, z, C, epsilon, false, tolerance);
  if (start) smo.startFrom(*start);
  return smo.solve();
}

SmoSolution solveNuSvr(const SmoKernel& K, const Eigen::VectorXd& z, double C, double nu, double tolerance,
                       const SmoSolution* start) {
  checkInputs(K, z, C, tolerance);
  if (!(nu > 0.0 && nu <= 1.0)) throw std::invalid_argument("svr: nu must be in (0, 1]");
  Smo smo(K, z, C, 0.0, true, tolerance);
  if (start) smo.startFrom(*start);
  else smo.startNu(nu);
  return smo.solve();
}

}  // namespace gaitsweep::learn::detail
