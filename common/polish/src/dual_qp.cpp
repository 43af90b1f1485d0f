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

}  // namespace

struct WorkingSetFactors {
  std::vector<Side> members;
  Eigen::MatrixXd J1, R;  //!< n × q and q × q
};

namespace {

/// The equality-constrained QP of a working set W (members (c, side), side 0 for equalities),
/// factored once and read by every stage of a solve: with y = Lᵀd it is min ½|y|² + hᵀy
/// s.t. Gᵀy = b, h = L⁻¹g, G = L⁻¹ A_Wᵀ = Q₁ R, so y = Q₁ R⁻ᵀ b − (I − Q₁Q₁ᵀ) h and the signed
/// multipliers (B d + g + A_Wᵀ μ = 0) μ = −R⁻¹(R⁻ᵀ b + Q₁ᵀ h). The QR keeps G's condition,
/// where the normal equations GᵀG μ = … square it.
struct EqualityQp {
  std::vector<std::pair<int, int>> W;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr;
  Eigen::VectorXd d, mu;
};

/// The columns a_c (rows of A) or e_i (bounds) of constraints c, as an n × |W| matrix.
Eigen::MatrixXd normals(const SparseRows& A, int n, const std::vector<std::pair<int, int>>& W) {
  const int m = static_cast<int>(A.rows());
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(W.size()));
  for (std::size_t j = 0; j < W.size(); ++j) {
    const int c = W[j].first;
    if (c < m) {
      for (SparseRows::InnerIterator it(A, c); it; ++it) N(it.index(), static_cast<Eigen::Index>(j)) = it.value();
    } else {
      N(c - m, static_cast<Eigen::Index>(j)) = 1.0;
    }
  }
  return N;
}

/// Solves W's equality QP into e. False where W has more members than unknowns, its members
/// are (nearly) dependent, or the solve misses a member's target beyond rounding.
bool solveEquality(const Eigen::MatrixXd& L, const Eigen::VectorXd& h, const SparseRows& A,
                   const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                   const Eigen::VectorXd& xu, std::vector<std::pair<int, int>> W, double tol, EqualityQp& e) {
  const int n = static_cast<int>(h.size()), m = static_cast<int>(A.rows()), a = static_cast<int>(W.size());
  if (a > n) return false;
  const Eigen::MatrixXd N = normals(A, n, W);
  Eigen::VectorXd b(a);
  for (int j = 0; j < a; ++j) {
    const auto [c, side] = W[static_cast<std::size_t>(j)];
    const double lo = c < m ? lower[c] : xl[c - m], hi = c < m ? upper[c] : xu[c - m];
    b[j] = side < 0 ? lo : hi;
  }
  e.W = std::move(W);
  e.qr.compute(L.triangularView<Eigen::Lower>().solve(N));
  const Eigen::VectorXd diagonal = e.qr.matrixQR().diagonal().head(a).cwiseAbs();
  if (a > 0 && !(diagonal.minCoeff() > 1e-13 * diagonal.maxCoeff())) return false;
  const auto R = e.qr.matrixQR().topLeftCorner(a, a).triangularView<Eigen::Upper>();
  Eigen::VectorXd qh = e.qr.householderQ().transpose() * h;
  const Eigen::VectorXd rb = R.transpose().solve(b);
  e.mu = -R.solve(rb + qh.head(a));
  if (!e.mu.allFinite()) return false;
  qh.head(a) = rb;  // Qᵀy = [R⁻ᵀ b; −(Qᵀh) below]
  qh.tail(n - a) *= -1.0;
  e.d = L.transpose().triangularView<Eigen::Upper>().solve(e.qr.householderQ() * qh);
  // Held rows at their targets, to rounding.
  const Eigen::VectorXd held = N.transpose() * e.d;
  const double dmax = e.d.lpNorm<Eigen::Infinity>();
  for (int j = 0; j < a; ++j)
    if (std::abs(held[j] - b[j]) > tol + 1e-9 * (std::abs(b[j]) + N.col(j).lpNorm<1>() * dmax)) return false;
  return true;
}

/// An independent part of W, the best conditioned first (column-pivoted QR of L⁻¹ N): a hint
/// may hold more rows than a step can hold at once (a dependent row the answer needs is
/// added back by the scans).
std::vector<std::pair<int, int>> independentPart(const Eigen::MatrixXd& L, const SparseRows& A, int n,
                                                 const std::vector<std::pair<int, int>>& W) {
  if (W.size() <= 1) return W;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(L.triangularView<Eigen::Lower>().solve(normals(A, n, W)));
  qr.setThreshold(1e-9);
  const Eigen::Index rank = qr.rank();
  if (rank == static_cast<Eigen::Index>(W.size())) return W;
  std::vector<int> keep(qr.colsPermutation().indices().data(), qr.colsPermutation().indices().data() + rank);
  std::sort(keep.begin(), keep.end());
  std::vector<std::pair<int, int>> out;
  for (const int j : keep) out.push_back(W[static_cast<std::size_t>(j)]);
  return out;
}

class DualActiveSet {
 public:
  DualActiveSet(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const SparseRows& A,
                const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                const Eigen::VectorXd& xu)
      : L_(L), g_(g), A_(A), lower_(lower), upper_(upper), xl_(xl), xu_(xu), n_(static_cast<int>(g.size())),
        m_(static_cast<int>(A.rows())) {
    R_.setZero(n_, n_);
    u_.setZero(n_);
    norms_.resize(m_ + n_);
    for (int r = 0; r < m_; ++r) norms_[r] = std::max(A_.row(r).norm(), 1e-300);
    for (int i = 0; i < n_; ++i) norms_[m_ + i] = 1.0;
    in_.assign(static_cast<std::size_t>(m_ + n_), 0);
    solveB(g_, binv_g_);
    J_.resize(n_, n_);
  }
  bool isActive(int c) const { return in_[static_cast<std::size_t>(c)] != 0; }

  /// From the unconstrained minimum −B⁻¹g with an empty working set.
  void coldStart() {
    x_ = -binv_g_;
    factored_ = true;
  }

  int n() const { return n_; }
  int m() const { return m_; }
  int q() const { return q_; }
  int steps() const { return steps_; }
  const Eigen::VectorXd& x() const { return x_; }
  bool isEquality(int c) const { return c < m_ && lower_[c] == upper_[c]; }

  /// Constraint c's value at the QP's point, or at v (aᵀv over a's non-zeros, or v_i).
  double value(int c) const { return value(c, x_); }
  double value(int c, const Eigen::VectorXd& v) const {
    if (c >= m_) return v[c - m_];
    double sum = 0.0;
    for (SparseRows::InnerIterator it(A_, c); it; ++it) sum += it.value() * v[it.index()];
    return sum;
  }
  double lowerOf(int c) const { return c < m_ ? lower_[c] : xl_[c - m_]; }
  double upperOf(int c) const { return c < m_ ? upper_[c] : xu_[c - m_]; }
  double norm(int c) const { return norms_[c]; }

  /// How far constraint c may lie outside its bound: `tol` relative to the size of its terms
  /// (row norms here span 0.25 to 1e5, and an absolute tolerance would be a few ulps).
  double tolOf(int c, double tol) const { return tolOf(c, tol, x_.lpNorm<Eigen::Infinity>()); }
  double tolOf(int c, double tol, double xmax) const { return tol * (1.0 + norms_[c] * xmax); }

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
    // B⁻¹ n (two substitutions), the same through the drops below.
    normal_.setZero(n_);
    if (p.c < m_)
      for (SparseRows::InnerIterator it(A_, p.c); it; ++it) normal_[it.index()] = p.sign * it.value();
    else
      normal_[p.c - m_] = p.sign;
    solveB(normal_, binv_n_);
    const double nbn = normal_.dot(binv_n_);  // |n|² in the metric of B⁻¹: |Jᵀn|²
    for (;;) {
      // J₁ᵀ n over n's few non-zeros, and the step z = J₂ J₂ᵀ n = B⁻¹ n − J₁ J₁ᵀ n, made
      // B-orthogonal to J₁ once more (the difference loses digits where n nearly lies in the
      // working set's span).
      auto J1 = J_.leftCols(q_);
      if (p.c < m_) {
        dv_.setZero(q_);
        for (SparseRows::InnerIterator it(A_, p.c); it; ++it) dv_.noalias() += (p.sign * it.value()) * J1.row(it.index()).transpose();
      } else {
        dv_ = p.sign * J1.row(p.c - m_).transpose();
      }
      z_ = binv_n_;
      z_.noalias() -= J1 * dv_;
      if (q_ > 0) {
        bz_.noalias() = L_.transpose().triangularView<Eigen::Upper>() * z_;
        bz_ = L_.triangularView<Eigen::Lower>() * bz_;
        tmp_.noalias() = J1.transpose() * bz_;
        z_.noalias() -= J1 * tmp_;
      }
      r_ = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solve(dv_);
      double t1 = kInf;
      int k = -1;
      const double rmin = 1e-14 * r_.lpNorm<Eigen::Infinity>();
      for (int j = 0; j < q_; ++j)
        if (!active_[j].equality && r_[j] > rmin && u_[j] / r_[j] < t1) {
          t1 = u_[j] / r_[j];
          k = j;
        }
      t1 = std::max(t1, 0.0);  // a multiplier a rounding below zero: no step back
      // Dependent on the working set where (almost) none of its normal lies outside their span.
      const double zn = p.sign * value(p.c, z_);
      const double t2 = zn > 1e-14 * nbn ? -s / zn : kInf;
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

  /// Starts from a solved working set instead of the unconstrained minimum: its d and its
  /// multipliers (of the right signs). Enough to read the result; factor() before a step.
  void adopt(const EqualityQp& e) {
    const int q = static_cast<int>(e.W.size());
    active_.clear();
    for (const auto& [c, side] : e.W) active_.push_back({c, side > 0 ? -1 : 1, side == 0});
    x_ = e.d;
    u_.setZero();
    // Lagrangian −u nᵀd with n = sign · a: u = −sign · μ.
    for (int j = 0; j < q; ++j) u_[j] = -active_[static_cast<std::size_t>(j)].sign * e.mu[j];
    std::fill(in_.begin(), in_.end(), 0);
    for (const Side& p : active_) in_[static_cast<std::size_t>(p.c)] = 1;
    q_ = q;
  }
  /// J₁ = L⁻ᵀ Q₁ and R from the adopted set's QR of L⁻¹ N (this method's normals n = sign · a
  /// differ from its columns by their signs only).
  void factor(const EqualityQp& e) {
    auto J1 = J_.leftCols(q_);
    J1.setIdentity();
    J1.applyOnTheLeft(e.qr.householderQ());
    L_.transpose().triangularView<Eigen::Upper>().solveInPlace(J1);
    factored_ = true;
    R_.setZero();
    R_.topLeftCorner(q_, q_) = e.qr.matrixQR().topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    for (int j = 0; j < q_; ++j) R_.col(j).head(q_) *= active_[static_cast<std::size_t>(j)].sign;
  }

  /// Drops the inequality members whose multipliers have the wrong sign, the most wrong
  /// (relative to its normal's norm) first and one at a time, each drop followed by the
  /// working set's equality QP solved anew from the factors (O(n²)): what is left is dual
  /// feasible, where dropping all of them at once cascades (each drop turns more signs).
  void dropWrongSigns() {
    for (;;) {
      int k = -1;
      double worst = 0.0;
      for (int j = 0; j < q_; ++j) {
        const double v = u_[j] * norms_[active_[static_cast<std::size_t>(j)].c];
        if (!active_[static_cast<std::size_t>(j)].equality && v < worst) worst = v, k = j;
      }
      if (k < 0) break;
      drop(k);
      ++steps_;
      solveHeld();
    }
    for (int j = 0; j < q_; ++j)
      if (!active_[static_cast<std::size_t>(j)].equality) u_[j] = std::max(u_[j], 0.0);
  }

  /// The violated constraints, the farthest from its bound (relative to its gradient's norm)
  /// first.
  void violated(double tol, std::vector<Side>& out) {
    v_.noalias() = A_ * x_;
    const double xmax = x_.lpNorm<Eigen::Infinity>();
    scored_.clear();
    const auto consider = [&](int c, double v, double lo, double hi) {
      if (in_[static_cast<std::size_t>(c)]) return;
      const double t = tolOf(c, tol, xmax);
      if (v < lo - t) scored_.push_back({(lo - v) / norms_[c], {c, 1, lo == hi}});
      else if (v > hi + t) scored_.push_back({(v - hi) / norms_[c], {c, -1, lo == hi}});
    };
    for (int r = 0; r < m_; ++r) consider(r, v_[r], lower_[r], upper_[r]);
    for (int i = 0; i < n_; ++i) consider(m_ + i, x_[i], xl_[i], xu_[i]);
    std::sort(scored_.begin(), scored_.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    out.clear();
    for (const auto& [dist, p] : scored_) out.push_back(p);
  }

  /// Starts from the factors another solve (same L, g, A) ended with: its working set held
  /// at this QP's bounds, its members of the wrong sign dropped one at a time.
  void adopt(const WorkingSetFactors& f) {
    active_ = f.members;
    q_ = static_cast<int>(active_.size());
    std::fill(in_.begin(), in_.end(), 0);
    for (const Side& p : active_) in_[static_cast<std::size_t>(p.c)] = 1;
    J_.leftCols(q_) = f.J1;
    factored_ = true;
    R_.setZero();
    R_.topLeftCorner(q_, q_) = f.R;
    solveHeld();
    dropWrongSigns();
  }
  std::shared_ptr<const WorkingSetFactors> factors() const {
    auto f = std::make_shared<WorkingSetFactors>();
    f->members = active_;
    f->J1 = J_.leftCols(q_);
    f->R = R_.topLeftCorner(q_, q_);
    return f;
  }
  bool factored() const { return factored_; }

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
  /// out = B⁻¹ v = L⁻ᵀ L⁻¹ v.
  void solveB(const Eigen::VectorXd& v, Eigen::VectorXd& out) const {
    out = L_.triangularView<Eigen::Lower>().solve(v);
    L_.transpose().triangularView<Eigen::Upper>().solveInPlace(out);
  }

  /// The equality QP of the working set from J₁ = L⁻ᵀ Q₁ and R: with b the members' targets
  /// (nᵀd = b), d = J₁ R⁻ᵀ b − J₂ J₂ᵀ g and u = R⁻¹ (R⁻ᵀ b + J₁ᵀ g).
  void solveHeld() {
    Eigen::VectorXd b(q_);
    for (int j = 0; j < q_; ++j) {
      const Side& p = active_[static_cast<std::size_t>(j)];
      b[j] = p.sign > 0 ? lowerOf(p.c) : -upperOf(p.c);
    }
    const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    // J₂ J₂ᵀ g = B⁻¹ g − J₁ J₁ᵀ g: d = J₁ (R⁻ᵀ b + J₁ᵀ g) − B⁻¹ g.
    const Eigen::VectorXd rb = R.transpose().solve(b);
    const Eigen::VectorXd head = J_.leftCols(q_).transpose() * g_;
    const Eigen::VectorXd sum = rb + head;
    x_.noalias() = J_.leftCols(q_) * sum;
    x_ -= binv_g_;
    u_.head(q_) = R.solve(sum);
  }

  /// Appends p to the working set: J₁'s new column the step z normalized in the metric of B
  /// (J₁ᵀ B J₁ = I), R's new column J₁ᵀ n below which that column's own nᵀ j.
  void push(const Side& p, double multiplier) {
    bz_.noalias() = L_.transpose().triangularView<Eigen::Upper>() * z_;
    const double beta = bz_.norm();
    J_.col(q_) = z_ / beta;
    R_.col(q_).head(q_) = dv_;
    R_(q_, q_) = p.sign * value(p.c, J_.col(q_));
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

  const Eigen::MatrixXd& L_;
  const Eigen::VectorXd& g_;
  const SparseRows& A_;
  const Eigen::VectorXd &lower_, &upper_, &xl_, &xu_;
  int n_, m_, q_ = 0, steps_ = 0;
  bool factored_ = false;  //!< J₁ and R hold the working set (after coldStart, factor or adopt(factors))
  Eigen::VectorXd x_, u_, norms_, dv_, z_, r_, v_, tmp_, normal_, binv_n_, binv_g_, bz_;
  /// J₁ = L⁻ᵀ Q₁ in the first q columns (J₂, the rest of J = L⁻ᵀ Q, is only ever needed as
  /// J₂ J₂ᵀ = B⁻¹ − J₁ J₁ᵀ)
  Eigen::MatrixXd J_, R_;
  std::vector<Side> active_;
  std::vector<char> in_;  //!< per constraint: in the working set
  std::vector<std::pair<double, Side>> scored_;
};


bool wrongSign(int side, double mu) { return (side > 0 && mu < 0.0) || (side < 0 && mu > 0.0); }

}  // namespace

DualQpResult solveDualQp(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const SparseRows& A,
                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                         const Eigen::VectorXd& xu, const std::vector<std::pair<int, int>>& hint, double tol,
                         int max_steps, const WorkingSetFactors* from) {
  DualQpResult out;
  const int n = static_cast<int>(g.size()), m = static_cast<int>(A.rows());
  // The working set of the hint (with every equality).
  std::vector<std::pair<int, int>> W;
  std::vector<char> in(static_cast<std::size_t>(m + n), 0);
  for (int r = 0; r < m; ++r)
    if (lower[r] == upper[r]) W.emplace_back(r, 0), in[static_cast<std::size_t>(r)] = 1;
  for (const auto& [c, side] : hint)
    if (c >= 0 && c < m + n && side != 0 && !in[static_cast<std::size_t>(c)])
      W.emplace_back(c, side), in[static_cast<std::size_t>(c)] = 1;
  DualActiveSet qp(L, g, A, lower, upper, xl, xu);
  int solves = 0;  // working-set factorizations, counted as steps
  const auto fail = [&](bool infeasible) {
    qp.result(out);
    out.steps += solves;
    out.infeasible = infeasible;
    if (qp.factored()) out.factors = qp.factors();
    return out;
  };
  // The dual method from a dual-feasible part of the hint's working set: the set held as
  // equalities, its members of the wrong sign dropped one at a time until none is left
  // (dropping them all at once was measured to cascade: 95 members down to 36, where one at a
  // time keeps 61, and the first QP took 875 steps instead of 548). Where the hint is
  // the answer this ends at once (one factorization and one scan); where it is most of it, it
  // saves adding its members one at a time, and the detours of adding and dropping on the way.
  bool warm = false, wrong = false;
  std::vector<Side> batch;
  EqualityQp e;
  const bool reuse = from && from->J1.rows() == n && from->R.rows() == static_cast<Eigen::Index>(from->members.size());
  if (!reuse && !W.empty()) {
    const Eigen::VectorXd h = L.triangularView<Eigen::Lower>().solve(g);
    const auto solve = [&](std::vector<std::pair<int, int>> set) {
      ++solves;
      return solveEquality(L, h, A, lower, upper, xl, xu, std::move(set), tol, e);
    };
    bool factored = solve(W) || solve(independentPart(L, A, n, W));
    if (factored) {
      warm = true;
      for (std::size_t j = 0; j < e.W.size(); ++j)
        if (wrongSign(e.W[j].second, e.mu[static_cast<Eigen::Index>(j)])) wrong = true;
    }
  }
  if (reuse) {
    // Another solve's factors: its working set at this QP's bounds, no factorization.
    warm = true;
    qp.adopt(*from);
    qp.violated(tol, batch);
  } else if (warm && wrong) {
    qp.adopt(e);
    qp.factor(e);
    qp.dropWrongSigns();
    qp.violated(tol, batch);
  } else if (warm) {
    // Where the set holds every other constraint it is the answer (no factors needed).
    qp.adopt(e);
    qp.violated(tol, batch);
    if (batch.empty()) {
      qp.result(out);
      out.steps += solves;
      out.solved = true;
      return out;
    }
    qp.factor(e);
  } else {
    qp.coldStart();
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
  for (int scans = 0;; ++scans) {
    if (qp.steps() + scans > max_steps) return fail(false);
    if (scans > 0 || !warm) qp.violated(tol, batch);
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
  out.steps += solves;
  out.solved = true;
  out.factors = qp.factors();
  return out;
}

DualQpResult solveDualQp(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const RowMatrix& A,
                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                         const Eigen::VectorXd& xu, const std::vector<std::pair<int, int>>& hint, double tol,
                         int max_steps) {
  const SparseRows sparse = A.sparseView(0.0, 0.0);
  return solveDualQp(L, g, sparse, lower, upper, xl, xu, hint, tol, max_steps);
}

}  // namespace gaitsweep::polish
