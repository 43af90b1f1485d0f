#pragma once
/// \file
/// The gait NLP of one step (paper Sec. IV), built from blocks.
///
/// Variables x = [z; w]: z the cyclic-subspace spline coordinates (p = P z + p0) and, with
/// the load-share split, w the interior control points of the double-support load share
/// λ(u), a clamped cubic B-spline over u ∈ [0, 1] with λ(0) = 0 at touchdown and λ(1) = 1
/// when the rear foot lifts off, bounds [0, 1]. The front foot carries λ of the force and
/// of the remaining moment (ρ = λ in model::ContactT): both feet then keep the same
/// centre-of-pressure offset, so neither foot's ZMP degenerates when its load vanishes at
/// either end of double support (a separate moment share lets the unloading foot's centre
/// of pressure run off its sole between collocation times). The control points are
/// non-decreasing (linear rows after the knots' rows), so the load moves from the rear foot
/// to the front foot monotonically.
///
/// At every collocation time (a knot) the joint state comes from the spline basis row, the
/// dynamics from inverse dynamics, and each constraint block writes its rows. Joint
/// position and velocity limits are linear in z: they are imposed on the spline's control
/// points (variable bounds and linear rows after the knots' rows), which by the convex-hull
/// property bounds q(t) and q̇(t) at every t; the dense check evaluates them knot-wise. Derivatives:
/// forward-mode AD over the 19 local inputs (q, q̇, q̈, λ) chained with the basis row and
/// P, written into a sparsity pattern fixed at construction.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::gait {

using model::AD19;
constexpr int kLocalInputs = 19;  //!< q (0..5), q̇ (6..11), q̈ (12..17), λ (18)

/// One collocation time.
struct Knot {
  double t = 0.0;       //!< s
  double s = 0.0;       //!< t / k_t
  double u = 0.0;       //!< double-support progress in [0, 1] (0 in single support)
  model::Phase phase = model::Phase::kSingleSupport;
  double weight = 0.0;  //!< trapezoid weight of the cost quadrature, s
  bool constrained = true;  //!< false for t = k_t: its constraints equal those at t = 0
  bool liftoff = false;     //!< t = 0
  bool planted = false;     //!< double-support knot that carries the planted-foot equalities
  bool band = false;        //!< added double-support knot: the planted foot within ±dense_tol / 2
};

/// The state and dynamics at a knot, in scalar S.
template <typename S>
struct KnotEval {
  explicit KnotEval(const model::Model& m) : data(m) {}
  const Knot* knot = nullptr;
  model::Vec6T<S> q, v, a;
  S lambda = S(0);
  model::DataTpl<S> data;
};

class Block;

/// The x-dependent parts of the Lagrangian Hessian (GaitProblem::hessianParts): per knot,
/// the forward differences of the local gradients of the cost (row 0) and of each constraint
/// row along the differenced inputs, and ∂τ/∂q̈ for the torque cost's q̈–q̈ block.
struct HessianParts {
  Eigen::VectorXd x;  //!< where they were taken
  double h = 1e-7;    //!< the differences' relative step
  struct Knot {
    std::vector<int> directions;  //!< the local inputs differenced (q, q̇, and λ where it acts)
    /// (1 + rows) × (19 · directions): row 0 the cost, then each row; block d holds the
    /// difference quotient of the gradient along directions[d]
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> differences;
    Eigen::Matrix<double, 6, 6> dtau_da;
  };
  std::vector<Knot> knots;
};

/// Whole-problem values (and derivatives) at one x.
struct Evaluation {
  double cost = 0.0;
  Eigen::VectorXd gradient;  //!< dΓ/dx
  Eigen::VectorXd g;         //!< constraint values, in row order
  Eigen::VectorXd jacobian;  //!< values in the order of jacobianPattern()
  /// Reused between calls: evaluate() allocates nothing once an Evaluation has been used.
  struct Scratch {
    Eigen::VectorXd p;          //!< spline parameters of x
    std::vector<double> chain;  //!< one knot's derivatives chained to its support
    std::vector<AD19> rows;     //!< one knot's constraint rows
  } scratch;
};

/// Normalized constraint violation (paper Sec. VII-C): two-sided inequalities divided by
/// the interval width, other rows in their own units; the max norm over all rows.
struct Violation {
  double max = 0.0;
  std::string worst_block;  //!< name of the block with the largest violation
  double worst_t = 0.0;     //!< time of that row, s
  int worst_row = -1;       //!< row within the block at that knot
};

class GaitProblem {
 public:
  /// Collocation with `options.collocation_single` / `collocation_double` intervals.
  GaitProblem(const model::Model& model, const spline::SplineTrajectory& traj,
              const spline::CyclicSubspace& cyclic, const ProblemOptions& options, Task task,
              Cost cost);
  /// The same problem on a uniform grid of step `dt` (for dense violation checks).
  GaitProblem(const model::Model& model, const spline::SplineTrajectory& traj,
              const spline::CyclicSubspace& cyclic, const ProblemOptions& options, Task task,
              Cost cost, double dt);
  /// Collocation as the first constructor plus knots at the normalized times `extra_s`
  /// (each in (0, 1)) that carry the inequality rows only: no cost weight and no planted-foot
  /// equalities (adaptive collocation adds them where the dense check finds a violation).
  GaitProblem(const model::Model& model, const spline::SplineTrajectory& traj,
              const spline::CyclicSubspace& cyclic, const ProblemOptions& options, Task task,
              Cost cost, const std::vector<double>& extra_s);
  ~GaitProblem();
  GaitProblem(const GaitProblem&) = delete;
  GaitProblem& operator=(const GaitProblem&) = delete;

  int numVariables() const { return nz_ + nw_; }
  int numZ() const { return nz_; }
  int numW() const { return nw_; }  //!< distribution parameters (0 for least squares)
  int numConstraints() const { return num_rows_; }
  const std::vector<Knot>& knots() const { return knots_; }
  /// The added collocation times (normalized; empty for the uniform collocation).
  const std::vector<double>& extraTimes() const { return extra_s_; }
  const Task& task() const { return task_; }
  Cost cost() const { return cost_; }
  const ProblemOptions& options() const { return options_; }
  const model::Model& model() const { return model_; }
  const spline::SplineTrajectory& trajectory() const { return traj_; }
  const spline::CyclicSubspace& cyclic() const { return cyclic_; }

  void variableBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
  void constraintBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
  /// Row and column of every Jacobian entry (fixed; independent of x): row by row, each row's
  /// columns strictly ascending (the compressed rows themselves).
  void jacobianPattern(std::vector<int>& rows, std::vector<int>& cols) const;
  int jacobianNonZeros() const { return jac_nnz_; }
  /// Factor Ipopt applies to the cost so that it is of order one.
  double objectiveScale() const;

  /// Values, and with `derivatives` also the gradient and Jacobian, at x.
  void evaluate(const Eigen::VectorXd& x, bool derivatives, Evaluation& out) const;
  /// Lower-triangle pattern of the Lagrangian Hessian (fixed; built on first use).
  void hessianPattern(std::vector<int>& rows, std::vector<int>& cols) const;
  int hessianNonZeros() const;
  /// Hessian of σ Γ + Σ λ_r g_r at x: per knot, forward differences (step `h` relative)
  /// of the exact AD gradient over the 19 local inputs, symmetrized, then Bᵀ H B with the
  /// constant local-to-x map B. Values in the order of hessianPattern().
  void hessian(const Eigen::VectorXd& x, double sigma, const double* multipliers,
               Eigen::VectorXd& values, double h = 1e-7) const;
  /// The same Hessian in two steps. hessianParts() does the differences at x, of the cost's
  /// and of every row's local gradient apart (what depends on x alone, and the expensive
  /// part); hessian(parts, …) weights them with σ and the multipliers and maps them to x.
  /// A caller may weight one set of parts with the multipliers of several iterations.
  void hessianParts(const Eigen::VectorXd& x, HessianParts& parts, double h = 1e-7) const;
  /// hessianParts() of a problem that shares knots with `from` (a refinement round's next
  /// problem): the knots that `from` has too (same time, kind and rows) keep `from_parts`'
  /// differences (taken at from_parts.x); the others are differenced at x.
  void hessianParts(const Eigen::VectorXd& x, HessianParts& parts, const GaitProblem& from,
                    const HessianParts& from_parts, double h = 1e-7) const;
  /// hessianParts() where they are needed: at the knots whose rows `multipliers` weights, and
  /// for the torque cost at every knot with a cost weight. The velocity cost's own Hessian (2 w
  /// on the q̇ block) is exact without differences, so a knot of the velocity cost whose rows
  /// carry no multiplier is left without them (its Knot::differences empty) until
  /// completeHessianParts() takes them, at parts.x, once a multiplier reaches its rows.
  void neededHessianParts(const Eigen::VectorXd& x, HessianParts& parts, const double* multipliers,
                          double h = 1e-7) const;
  /// The missing differences of the knots that `multipliers` weights, taken at parts.x.
  void completeHessianParts(HessianParts& parts, const double* multipliers) const;
  /// Weights the parts (a knot without differences: its cost's exact Hessian; it must carry no
  /// multiplier). The result is linear in (σ, multipliers), and a knot that neither weights
  /// is skipped: σ = 0 gives the rows' part alone, at the cost of the knots they reach.
  void hessian(const HessianParts& parts, double sigma, const double* multipliers, Eigen::VectorXd& values) const;

  /// Normalized constraint violation at x; `per_knot` (where given) gets knotViolations(x)
  /// from the same pass.
  Violation violation(const Eigen::VectorXd& x, std::vector<double>* per_knot = nullptr) const;
  /// The largest normalized violation of each knot's rows at x (the linear rows and the
  /// variable bounds, which are not tied to a time, left out), in knot order.
  std::vector<double> knotViolations(const Eigen::VectorXd& x) const;

  /// Split x into p (spline parameters) and w.
  Eigen::VectorXd splineParameters(const Eigen::VectorXd& x) const;
  /// The double-support load share λ at progress u for distribution parameters w.
  double loadShare(const Eigen::VectorXd& w, double u) const;
  /// The double-support contact at normalized time s for the distribution in x.
  model::ContactT<double> contactAt(const Eigen::VectorXd& x, double s) const;
  /// Writes the trajectory of x as CSV every dt (gait::writeTrajectoryCsv: joints, torques,
  /// wrenches by inverse dynamics with this problem's contact split). Throws
  /// std::invalid_argument naming the file when it cannot be written.
  void writeTrajectory(const std::string& path, const Eigen::VectorXd& x, double dt) const;
  /// The initial distribution parameters: λ = u (a linear ramp).
  Eigen::VectorXd defaultDistribution() const;

  /// Which block and knot a constraint row belongs to.
  struct RowInfo {
    std::string block;
    int knot = 0;
    int row_in_block = 0;
  };
  RowInfo rowInfo(int row) const;
  /// For every constraint row of this problem, the same row of `other` (same knot time,
  /// same block and row; the linear rows by position), or -1 where `other` has no such row:
  /// how a refinement round carries the multipliers of the previous round over.
  std::vector<int> rowsIn(const GaitProblem& other) const;

  /// Names of the blocks in row order within a knot.
  std::vector<std::string> blockNames() const;

 private:
  struct KnotLayout;
  using Local = Eigen::Matrix<double, kLocalInputs, 1>;
  void build(std::vector<Knot> knots);
  void makeBlocks();
  /// A knot's support (the x entries it touches) and its map from x to the local inputs;
  /// `like`: the layout of a knot in the same spline interval and phase (the same support).
  /// L.basis holds the knot's basis row (orders 0..2) already.
  void layoutSupport(const Knot& k, KnotLayout& L, const Eigen::SparseMatrix<double, Eigen::RowMajor>& P,
                     const KnotLayout* like) const;
  /// A knot's constraint rows, their scales and Jacobian columns (appended to the totals).
  void layoutRows(const Knot& k, KnotLayout& L);
  void buildHessianPattern() const;
  /// Adds knot i's local Hessian Hs (19 × 19, symmetric), mapped to x, to `values` (T, Hx: scratch).
  void addKnotHessian(std::size_t i, const Eigen::Matrix<double, kLocalInputs, kLocalInputs>& Hs, Eigen::MatrixXd& T,
                      Eigen::MatrixXd& Hx, Eigen::VectorXd& values) const;
  /// The differences of knot i (hessianParts()) at x, with p = splineParameters(x).
  void knotHessianPart(std::size_t i, const Eigen::VectorXd& p, const Eigen::VectorXd& x, KnotEval<AD19>& e,
                       std::vector<AD19>& rows, HessianParts::Knot& part, double h) const;
  /// visit(knot, violation, block, row) for every row of every knot at x.
  template <typename Visit>
  void forEachKnotViolation(const Eigen::VectorXd& x, Visit visit) const;
  /// Constraint bounds in the blocks' own units (before the row scales Ipopt sees).
  void unscaledBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
  void buildLinearRows();
  void linearRows(const Eigen::VectorXd& x, Evaluation& out, bool derivatives) const;
  /// A constraint row linear in x, not tied to a knot.
  struct LinearRow {
    std::string block;
    double lower, upper;
    std::vector<std::pair<int, double>> entries;  //!< (x index, coefficient)
  };
  Local localInputs(const KnotLayout& layout, const Eigen::VectorXd& p, const Eigen::VectorXd& x,
                    const Knot& knot) const;
  template <typename S>
  void setInputs(const Local& u, KnotEval<S>& e) const;
  template <typename S>
  void fillKnot(const KnotLayout& layout, const Eigen::VectorXd& p, const Eigen::VectorXd& x,
                KnotEval<S>& e) const;
  template <typename S>
  void knotRows(const KnotLayout& layout, const KnotEval<S>& e, S* rows) const;

  const model::Model& model_;
  const spline::SplineTrajectory& traj_;
  const spline::CyclicSubspace& cyclic_;
  ProblemOptions options_;
  Task task_;
  Cost cost_;
  int nz_ = 0, nw_ = 0, num_rows_ = 0, jac_nnz_ = 0;
  /// Joint limits as bounds and rows on the spline control points (the NLP), or as rows at
  /// every knot (the dense check, which measures q(t) and q̇(t) themselves).
  bool limits_on_control_points_ = true;
  std::vector<LinearRow> linear_;
  int linear_row_begin_ = 0, linear_jac_begin_ = 0;
  std::vector<Knot> knots_;
  std::vector<KnotLayout> layouts_;
  std::vector<std::unique_ptr<Block>> blocks_;
  StepPhases phases_;
  std::vector<double> extra_s_;
  // Hessian of the Lagrangian (built on first use): lower-triangle pattern and, per knot,
  // the value index of each (a ≥ b) pair of its support.
  mutable std::vector<int> hess_rows_, hess_cols_;
  mutable std::vector<std::shared_ptr<const std::vector<int>>> hess_index_;  //!< per knot (shared per support)
};

}  // namespace gaitsweep::gait
