#include "dual_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <Eigen/Householder>
#include <Eigen/QR>

namespace gaitsweep::polish {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// One-sided form nᵀd ≥ b of a constraint: n = sign · a_c, b = sign · (the bound it holds).
struct Side {
  int c = 0;
  int sign = 1;           //!< +1: a d ≥ lower; −1: a d ≤ upper (n = −a)
  bool equality = false;  //!< never dropped; its multiplier has either sign
};

class DualActiveSet {
 public:
  DualActiveSet(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                const Eigen::VectorXd& xu)
      : A_(A), lower_(lower), upper_(upper), xl_(xl), xu_(xu), n_(static_cast<int>(g.size())),
        m_(static_cast<int>(A.rows())) {
    x_ = -L.transpose().triangularView<Eigen::Upper>().solve(L.triangularView<Eigen::Lower>().solve(g));
    J_ = L.transpose().triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(n_, n_));
    R_.setZero(n_, n_);
    u_.setZero(n_);
    norms_.resize(m_ + n_);
    for (int r = 0; r < m_; ++r) norms_[r] = std::max(A_.row(r).norm(), 1e-300);
    for (int i = 0; i < n_; ++i) norms_[m_ + i] = 1.0;
    in_.assign(static_cast<std::size_t>(m_ + n_), 0);
  }
  bool isActive(int c) const { return in_[static_cast<std::size_t>(c)] != 0; }

  int n() const { return n_; }
  int m() const { return m_; }
  int q() const { return q_; }
  int steps() const { return steps_; }
  const Eigen::VectorXd& x() const { return x_; }
  bool isEquality(int c) const { return c < m_ && lower_[c] == upper_[c]; }

  double value(int c) const { return c < m_ ? A_.row(c).dot(x_) : x_[c - m_]; }
  double lowerOf(int c) const { return c < m_ ? lower_[c] : xl_[c - m_]; }
  double upperOf(int c) const { return c < m_ ? upper_[c] : xu_[c - m_]; }
  double norm(int c) const { return norms_[c]; }

  /// How far constraint c may lie outside its bound: `tol` relative to the size of its terms
  /// (row norms here span 0.25 to 1e5, and an absolute tolerance would be a few ulps).
  double tolOf(int c, double tol) const { return tol * (1.0 + norms_[c] * x_.lpNorm<Eigen::Infinity>()); }

  /// s = nᵀ d − b (< 0: violated).
  double slack(const Side& p) const {
    const double v = value(p.c);
    return p.sign > 0 ? v - lowerOf(p.c) : upperOf(p.c) - v;
  }

  /// Adds p, first dropping what must go. False: the QP is infeasible (or p depends on the
  /// equalities and contradicts them).
  bool add(const Side& p, double tol) {
    double s = slack(p);
    double up = 0.0;  // p's multiplier along the way
    for (;;) {
      normal(p, np_);
      dv_.noalias() = J_.transpose() * np_;
      z_.noalias() = J_.rightCols(n_ - q_) * dv_.tail(n_ - q_);
      r_ = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solve(dv_.head(q_));
      double t1 = kInf;
      int k = -1;
      for (int j = 0; j < q_; ++j)
        if (!active_[j].equality && r_[j] > 1e-14 * r_.lpNorm<Eigen::Infinity>() && u_[j] / r_[j] < t1) {
          t1 = u_[j] / r_[j];
          k = j;
        }
      t1 = std::max(t1, 0.0);  // a multiplier a rounding below zero: no step back
      // Dependent on the working set where (almost) none of its normal lies outside their span.
      const double zn = z_.dot(np_);
      const double t2 = zn > 1e-14 * dv_.squaredNorm() ? -s / zn : kInf;
      const double t = std::min(t1, t2);
      // Dependent and nothing to drop: skipped if consistent (and nothing moved yet).
      if (!(t < kInf)) return p.equality && up == 0.0 && std::abs(s) <= tolOf(p.c, tol);
      ++steps_;
      u_.head(q_) -= t * r_;
      up += t;
      if (t2 < kInf) x_ += t * z_;
      if (t2 <= t1) {
        push(p, up);
        return true;
      }
      drop(k);
      s = slack(p);
    }
  }

  /// Starts from working set W instead of the unconstrained minimum: d and μ solve its
  /// equality problem (solveEquality) with multipliers of the right signs. J = L⁻ᵀ Q and R
  /// from the QR factors of L⁻¹ N. False where N is (nearly) rank deficient.
  bool initialize(const std::vector<std::pair<int, int>>& W, const Eigen::VectorXd& d, const Eigen::VectorXd& mu,
                  const Eigen::MatrixXd& L) {
    const int q = static_cast<int>(W.size());
    std::vector<Side> sides;
    Eigen::MatrixXd N(n_, q);
    for (int j = 0; j < q; ++j) {
      const auto [c, side] = W[static_cast<std::size_t>(j)];
      const Side p{c, side > 0 ? -1 : 1, side == 0};
      normal(p, np_);
      N.col(j) = np_;
      sides.push_back(p);
    }
    const Eigen::MatrixXd M = L.triangularView<Eigen::Lower>().solve(N);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(M);
    const Eigen::MatrixXd R = qr.matrixQR().topLeftCorner(q, q).triangularView<Eigen::Upper>();
    const double floor = 1e-10 * R.diagonal().cwiseAbs().maxCoeff();
    if ((R.diagonal().array().abs() < floor).any()) return false;
    const Eigen::MatrixXd Q = qr.householderQ();
    J_ = L.transpose().triangularView<Eigen::Upper>().solve(Q);
    R_.setZero();
    R_.topLeftCorner(q, q) = R;
    x_ = d;
    u_.setZero();
    // Lagrangian −u nᵀd with n = sign · a: u = −sign · μ.
    for (int j = 0; j < q; ++j) u_[j] = -sides[static_cast<std::size_t>(j)].sign * mu[j];
    active_ = std::move(sides);
    std::fill(in_.begin(), in_.end(), 0);
    for (const Side& p : active_) in_[static_cast<std::size_t>(p.c)] = 1;
    q_ = q;
    return true;
  }

  /// The violated constraints, the farthest from its bound (relative to its gradient's norm)
  /// first.
  void violated(double tol, std::vector<Side>& out) {
    v_.noalias() = A_ * x_;
    scored_.clear();
    const auto consider = [&](int c, double v, double lo, double hi) {
      if (in_[static_cast<std::size_t>(c)]) return;
      const double t = tolOf(c, tol);
      if (v < lo - t) scored_.push_back({(lo - v) / norms_[c], {c, 1, lo == hi}});
      else if (v > hi + t) scored_.push_back({(v - hi) / norms_[c], {c, -1, lo == hi}});
    };
    for (int r = 0; r < m_; ++r) consider(r, v_[r], lower_[r], upper_[r]);
    for (int i = 0; i < n_; ++i) consider(m_ + i, x_[i], xl_[i], xu_[i]);
    std::sort(scored_.begin(), scored_.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    out.clear();
    for (const auto& [dist, p] : scored_) out.push_back(p);
  }

  void result(DualQpResult& out) const {
    out.d = x_;
    out.lambda = Eigen::VectorXd::Zero(m_);
    out.nu = Eigen::VectorXd::Zero(n_);
    out.active.clear();
    for (int j = 0; j < q_; ++j) {
      const Side& p = active_[j];
      // Lagrangian −u nᵀd with n = sign · a: the signed multiplier of a is −sign · u.
      const double mult = -p.sign * u_[j];
      if (p.c < m_) out.lambda[p.c] = mult;
      else out.nu[p.c - m_] = mult;
      out.active.emplace_back(p.c, p.equality ? 0 : -p.sign);
    }
    out.steps = steps_;
  }

 private:
  void normal(const Side& p, Eigen::VectorXd& out) const {
    if (p.c < m_) out = p.sign * A_.row(p.c).transpose();
    else {
      out.setZero(n_);
      out[p.c - m_] = p.sign;
    }
  }

  /// Appends p to the working set: rotations zero dv below q, and dv's head is R's new column.
  void push(const Side& p, double multiplier) {
    // One Householder reflection H of the trailing coordinates: H dv[q:] = β e₀, J[:, q:] ← J[:, q:] H
    // (a rank-one update, where a sequence of Givens rotations would touch J column by column).
    const int tail = n_ - q_;
    if (tail > 1) {
      double tau = 0.0, beta = 0.0;
      essential_.resize(tail - 1);
      dv_.tail(tail).makeHouseholder(essential_, tau, beta);
      work_.resize(n_);
      J_.rightCols(tail).applyHouseholderOnTheRight(essential_, tau, work_.data());
      dv_[q_] = beta;
      dv_.tail(tail - 1).setZero();
    }
    R_.col(q_).head(q_ + 1) = dv_.head(q_ + 1);
    u_[q_] = multiplier;
    active_.push_back(p);
    in_[static_cast<std::size_t>(p.c)] = 1;
    ++q_;
  }

  /// Removes the k-th member; rotations restore R's triangle.
  void drop(int k) {
    in_[static_cast<std::size_t>(active_[k].c)] = 0;
    active_.erase(active_.begin() + k);
    for (int j = k; j + 1 < q_; ++j) {
      R_.col(j).head(q_) = R_.col(j + 1).head(q_);
      u_[j] = u_[j + 1];
    }
    R_.col(q_ - 1).setZero();
    --q_;
    for (int j = k; j < q_; ++j) {
      const double a = R_(j, j), b = R_(j + 1, j);
      if (b == 0.0) continue;
      const double h = std::hypot(a, b), c = a / h, s = b / h;
      for (int col = j; col < q_; ++col) {
        const double rj = R_(j, col), rk = R_(j + 1, col);
        R_(j, col) = c * rj + s * rk;
        R_(j + 1, col) = -s * rj + c * rk;
      }
      R_(j + 1, j) = 0.0;
      rotateColumns(j, j + 1, c, s);
    }
  }

  void rotateColumns(int i, int k, double c, double s) {
    auto ci = J_.col(i), ck = J_.col(k);
    tmp_ = c * ci + s * ck;
    ck = -s * ci + c * ck;
    ci = tmp_;
  }

  const Eigen::MatrixXd& A_;
  const Eigen::VectorXd &lower_, &upper_, &xl_, &xu_;
  int n_, m_, q_ = 0, steps_ = 0;
  Eigen::VectorXd x_, u_, norms_, np_, dv_, z_, r_, v_, tmp_, essential_, work_;
  Eigen::MatrixXd J_, R_;
  std::vector<Side> active_;
  std::vector<char> in_;  //!< per constraint: in the working set
  std::vector<std::pair<double, Side>> scored_;
};


/// The equality-constrained QP of working set W (members (c, side), side 0 for equalities):
/// d and the signed multipliers μ (B d + g + A_Wᵀ μ = 0), by the Schur complement of B = L Lᵀ.
/// False where the members are dependent (their rows are then not all held).
bool solveEquality(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                   const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                   const Eigen::VectorXd& xu, const std::vector<std::pair<int, int>>& W, double tol, Eigen::VectorXd& d,
                   Eigen::VectorXd& mu) {
  const int n = static_cast<int>(g.size()), m = static_cast<int>(A.rows()), a = static_cast<int>(W.size());
  if (a > n) return false;
  Eigen::MatrixXd At(n, a);
  Eigen::VectorXd b(a);
  for (int j = 0; j < a; ++j) {
    const auto [c, side] = W[static_cast<std::size_t>(j)];
    if (c < m) At.col(j) = A.row(c).transpose();
    else At.col(j) = Eigen::VectorXd::Unit(n, c - m);
    const double lo = c < m ? lower[c] : xl[c - m], hi = c < m ? upper[c] : xu[c - m];
    b[j] = side < 0 ? lo : hi;
  }
  const auto Lt = L.triangularView<Eigen::Lower>();
  const Eigen::VectorXd h = Lt.solve(g);
  const Eigen::MatrixXd G = Lt.solve(At);
  const Eigen::MatrixXd S = G.transpose() * G;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success) return false;
  mu = ldlt.solve(-b - G.transpose() * h);
  if (!mu.allFinite()) return false;
  d = -L.transpose().triangularView<Eigen::Upper>().solve(h + G * mu);
  // Held rows at their targets (a singular S would miss them), to rounding.
  const Eigen::VectorXd held = At.transpose() * d;
  const double dmax = d.lpNorm<Eigen::Infinity>();
  for (int j = 0; j < a; ++j)
    if (std::abs(held[j] - b[j]) > tol + 1e-9 * (std::abs(b[j]) + At.col(j).lpNorm<1>() * dmax)) return false;
  return true;
}

bool wrongSign(int side, double mu) { return (side > 0 && mu < 0.0) || (side < 0 && mu > 0.0); }

/// The hint's working set held as equalities: the QP's solution when its multipliers have the
/// right signs and no other constraint is violated, after at most `corrections` primal–dual
/// active-set corrections (members of the wrong sign leave, violated constraints join). On
/// failure W is the last working set tried.
bool solveWorkingSet(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                     const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                     const Eigen::VectorXd& xu, std::vector<std::pair<int, int>>& W, double tol, int corrections,
                     DualQpResult& out) {
  const int n = static_cast<int>(g.size()), m = static_cast<int>(A.rows());
  std::vector<char> in(static_cast<std::size_t>(m + n), 0);
  for (const auto& w : W) in[static_cast<std::size_t>(w.first)] = 1;
  Eigen::VectorXd d, mu;
  int solves = 0;
  for (int correction = 0;; ++correction) {
    ++solves;
    if (!solveEquality(L, g, A, lower, upper, xl, xu, W, tol, d, mu)) return false;
    std::vector<std::pair<int, int>> next;
    bool changed = false;
    for (std::size_t j = 0; j < W.size(); ++j) {
      if (wrongSign(W[j].second, mu[static_cast<Eigen::Index>(j)])) changed = true;
      else next.push_back(W[j]);
    }
    const Eigen::VectorXd v = A * d;
    for (int r = 0; r < m; ++r)
      if (!in[static_cast<std::size_t>(r)] && (v[r] < lower[r] - tol || v[r] > upper[r] + tol))
        next.emplace_back(r, v[r] < lower[r] ? -1 : 1), changed = true;
    for (int i = 0; i < n; ++i)
      if (!in[static_cast<std::size_t>(m + i)] && (d[i] < xl[i] - tol || d[i] > xu[i] + tol))
        next.emplace_back(m + i, d[i] < xl[i] ? -1 : 1), changed = true;
    if (!changed) break;
    if (correction >= corrections) return false;
    W = std::move(next);
    std::fill(in.begin(), in.end(), 0);
    for (const auto& w : W) in[static_cast<std::size_t>(w.first)] = 1;
  }
  out.d = d;
  out.lambda = Eigen::VectorXd::Zero(m);
  out.nu = Eigen::VectorXd::Zero(n);
  for (std::size_t j = 0; j < W.size(); ++j) {
    const int c = W[j].first;
    if (c < m) out.lambda[c] = mu[static_cast<Eigen::Index>(j)];
    else out.nu[c - m] = mu[static_cast<Eigen::Index>(j)];
  }
  out.active = W;
  out.solved = true;
  out.steps = solves;
  return true;
}

}  // namespace

DualQpResult solveDualQp(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                         const Eigen::VectorXd& xu, const std::vector<std::pair<int, int>>& hint, double tol,
                         int max_steps) {
  DualQpResult out;
  const int n = static_cast<int>(g.size()), m = static_cast<int>(A.rows());
  // The working set of the hint (with every equality).
  std::vector<std::pair<int, int>> W;
  std::vector<char> in(static_cast<std::size_t>(m + n), 0);
  for (int r = 0; r < m; ++r)
    if (lower[r] == upper[r]) W.emplace_back(r, 0), in[static_cast<std::size_t>(r)] = 1;
  const std::size_t equalities = W.size();
  for (const auto& [c, side] : hint)
    if (c >= 0 && c < m + n && side != 0 && !in[static_cast<std::size_t>(c)])
      W.emplace_back(c, side), in[static_cast<std::size_t>(c)] = 1;
  const std::vector<std::pair<int, int>> hinted = W;
  if (W.size() > equalities && solveWorkingSet(L, g, A, lower, upper, xl, xu, W, tol, 3, out)) return out;
  W = hinted;
  DualActiveSet qp(L, g, A, lower, upper, xl, xu);
  const auto fail = [&](bool infeasible) {
    qp.result(out);
    out.infeasible = infeasible;
    return out;
  };
  // The dual method from a dual-feasible part of the last working set (its members of the
  // wrong sign dropped until none is left): where that set is most of the answer, it saves
  // adding its members one at a time, and the detours of adding and dropping on the way.
  bool warm = false;
  {
    // Members that depend on others (a hint may hold more rows than a step can hold at
    // once) are left out: a column-pivoted QR of L⁻¹ N keeps an independent set, the best
    // conditioned first (a dependent row the answer needs is added back by the scans).
    if (W.size() > 1) {
      Eigen::MatrixXd N(n, static_cast<Eigen::Index>(W.size()));
      for (std::size_t j = 0; j < W.size(); ++j) {
        const int c = W[j].first;
        N.col(static_cast<Eigen::Index>(j)) = c < m ? Eigen::VectorXd(A.row(c).transpose()) : Eigen::VectorXd::Unit(n, c - m);
      }
      const Eigen::MatrixXd M = L.triangularView<Eigen::Lower>().solve(N);
      Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
      qr.setThreshold(1e-9);
      const Eigen::Index rank = qr.rank();
      if (rank < static_cast<Eigen::Index>(W.size())) {
        std::vector<int> keep(qr.colsPermutation().indices().data(), qr.colsPermutation().indices().data() + rank);
        std::sort(keep.begin(), keep.end());
        std::vector<std::pair<int, int>> independent;
        for (const int j : keep) independent.push_back(W[static_cast<std::size_t>(j)]);
        W = std::move(independent);
      }
    }
    Eigen::VectorXd d, mu;
    for (int round = 0; round < 8 && !warm; ++round) {
      if (!solveEquality(L, g, A, lower, upper, xl, xu, W, tol, d, mu)) break;
      std::vector<std::pair<int, int>> kept;
      for (std::size_t j = 0; j < W.size(); ++j)
        if (!wrongSign(W[j].second, mu[static_cast<Eigen::Index>(j)])) kept.push_back(W[j]);
      if (kept.size() == W.size()) {
        warm = !W.empty() && qp.initialize(W, d, mu, L);
        break;  // dual feasible: warm, or (rank deficient) the cold start
      }
      W = std::move(kept);
    }
  }
  if (!warm) {
    // Equalities first, each held from the side it is violated on.
    for (int r = 0; r < qp.m(); ++r) {
      if (!qp.isEquality(r)) continue;
      const double v = qp.value(r);
      if (!qp.add({r, v <= lower[r] ? 1 : -1, true}, tol)) return fail(true);
    }
  }
  // One scan of all constraints per batch: its violated constraints are added in the order of
  // their violation, each as long as it is still violated (a dot product instead of a scan).
  // A scan whose violated constraints all turn out held (their own dot product puts them
  // within tolerance, where the scan's product rounded them out of it) ends it.
  std::vector<Side> batch;
  for (int scans = 0;; ++scans) {
    if (qp.steps() + scans > max_steps) return fail(false);
    qp.violated(tol, batch);
    int added = 0;
    for (const Side& p : batch) {
      if (qp.steps() + scans > max_steps) return fail(false);
      if (qp.isActive(p.c) || qp.slack(p) >= -qp.tolOf(p.c, tol)) continue;
      if (!qp.add(p, tol)) return fail(true);
      ++added;
    }
    if (added == 0) break;
  }
  qp.result(out);
  out.solved = true;
  return out;
}

}  // namespace gaitsweep::polish
