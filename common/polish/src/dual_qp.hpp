#pragma once
/// \file
/// A dense strictly convex QP by Goldfarb and Idnani's dual active-set method:
///
///   min ½ dᵀ B d + gᵀ d   s.t.  lower_r ≤ a_rᵀ d ≤ upper_r  (rows of A),
///                               xl_i ≤ d_i ≤ xu_i           (bounds),
///
/// with B = L Lᵀ given by its Cholesky factor. From the unconstrained minimum it adds the most
/// violated constraint at a time and drops those whose multipliers would change sign, so every
/// iterate is dual feasible and it ends at the optimum or proves the QP infeasible in finitely
/// many steps; equalities (lower = upper) are added first. The working set is kept as
/// J₁ = L⁻ᵀ Q₁ (the first q columns of L⁻ᵀ Q) and the triangular R of Q R = L⁻¹ N: the rest of
/// L⁻ᵀ Q is only ever read as J₂ J₂ᵀ = B⁻¹ − J₁ J₁ᵀ, so a step costs two triangular solves
/// instead of the update of an n × n matrix, and starting from a hint's working set forms the
/// n × q block alone (forming the n × n one was half the polish's QP time). Adding a member
/// appends a column, dropping one is Givens rotations (O(n²) a step).
/// A hint (a working set: the last QP's, or a nearby solution's active set) is solved first as
/// equalities, by one QR of L⁻¹ N: where its multipliers have the right signs and it holds
/// every other constraint, that is the answer; otherwise its members of the wrong sign leave
/// one at a time, the most wrong first, each drop an update of the factors (an independent
/// part of it first, where it is dependent), and the dual method starts from what is left
/// instead of from the unconstrained minimum.

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace gaitsweep::polish {

/// The rows of A are read one at a time (a row's value, its normal): stored row by row. A
/// gait problem's rows each touch a few dozen of its unknowns, so the solver reads them sparse
/// (the scans of all rows are a few percent of the dense products).
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using SparseRows = Eigen::SparseMatrix<double, Eigen::RowMajor>;

/// The factors of a working set (J₁ and R), as a solve ended with them: valid for QPs with the
/// same L, g and A (bounds may differ).
struct WorkingSetFactors;

struct DualQpResult {
  bool solved = false;
  bool infeasible = false;
  int steps = 0;           //!< constraints added and dropped
  Eigen::VectorXd d;
  /// Signed multipliers: B d + g + Aᵀ λ + ν = 0, λ_r > 0 at the upper bound, < 0 at the lower.
  Eigen::VectorXd lambda, nu;
  /// The working set at the end: constraint c (rows, then bounds as m + i) and its side
  /// (−1 lower, +1 upper, 0 equality).
  std::vector<std::pair<int, int>> active;
  /// The factors of `active` (none where the hint was the answer at once, with no factors formed)
  std::shared_ptr<const WorkingSetFactors> factors;
};

/// Solves the QP above. `L` lower triangular (n × n); A (m × n, compressed rows); bounds may be
/// infinite. `hint`: constraints (as in DualQpResult::active) tried before the scans. `tol`:
/// how far a row may lie outside its bounds at the end, relative to the norm of its gradient.
/// `from`: the factors of a solve with the same L, g and A (another right-hand side: a second-
/// order correction), whose working set starts this one in place of the hint's factorization.
DualQpResult solveDualQp(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const SparseRows& A,
                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                         const Eigen::VectorXd& xu, const std::vector<std::pair<int, int>>& hint, double tol,
                         int max_steps, const WorkingSetFactors* from = nullptr);
/// The same with A dense.
DualQpResult solveDualQp(const Eigen::MatrixXd& L, const Eigen::VectorXd& g, const RowMatrix& A,
                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& xl,
                         const Eigen::VectorXd& xu, const std::vector<std::pair<int, int>>& hint, double tol,
                         int max_steps);

}  // namespace gaitsweep::polish
