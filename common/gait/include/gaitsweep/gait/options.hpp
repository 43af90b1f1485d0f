#pragma once
/// \file
/// Typed options of the gait NLP and of its starts. Filled from the `[problem]` and
/// `[start]` tables of the TOML config by gaitsweep::config, which validates every value.

#include <limits>
#include <string>

namespace gaitsweep::gait {

/// The cost Γ of a step.
enum class Cost {
  kVelocity,  //!< Γ = ∫₀^{k_t} |q̇|² dt
  kTorque,    //!< Γ = ∫₀^{k_t} |τ|² dt
};

/// How the double-support wrench is split between the feet.
enum class Split {
  kLoadShare,     //!< optimized load shares λ(u), ρ(u) (spline coefficients are NLP variables)
  kLeastSquares,  //!< the paper's minimum-norm split (no extra variables)
};

/// Parses "velocity" / "torque"; throws std::invalid_argument naming the allowed values.
Cost parseCost(const std::string& name);
const char* costName(Cost cost);
Split parseSplit(const std::string& name);
const char* splitName(Split split);

/// How Ipopt gets second derivatives.
enum class Hessian {
  kLimitedMemory,     //!< Ipopt's L-BFGS approximation
  kFiniteDifference,  //!< per-knot forward differences of the exact AD gradients
};
Hessian parseHessian(const std::string& name);
const char* hessianName(Hessian hessian);

/// [problem] linear_solver: the KKT solver inside Ipopt.
enum class LinearSolver {
  kCondensed,  //!< gaitsweep::kkt: 1×1 and 2×2 pivots eliminated, the rest dense (Bunch–Kaufman)
  kMumps,      //!< MUMPS, Ipopt's sparse multifrontal default
};
LinearSolver parseLinearSolver(const std::string& name);
const char* linearSolverName(LinearSolver solver);

/// [problem]: the NLP of one step. Defaults in brackets.
struct ProblemOptions {
  double single_support_ratio = 0.8;  //!< r_p [0.8]: single support is [0, r_p k_t]
  int collocation_single = 44;        //!< collocation intervals in single support [44]
  int collocation_double = 21;        //!< collocation intervals in double support [21]
  int planted_every = 7;              //!< planted-foot equalities at every n-th double-support knot [7]
  Split split = Split::kLoadShare;    //!< double-support split [load_share]
  int load_share_points = 6;          //!< control points of λ(u) and ρ(u), ends fixed [6]
  double friction = 0.6;              //!< Coulomb coefficient μ [0.6]
  double zmp_margin = 0.02;           //!< m kept between the centre of pressure and the sole edges [0.02]
  double min_normal_force = 50.0;     //!< N, unilateral contact threshold (about 10 % of the weight) [50]
  double limit_margin = 0.0;          //!< fraction by which position, velocity and torque ranges shrink [0]
  double max_base_pitch = 0.3;        //!< rad, |base pitch| bound [0.3]
  double min_base_height = 0.0;       //!< m, hip height lower bound, 0 = none [0]
  double clearance_height = 0.05;     //!< m, both swing sole corners above this around mid-swing [0.05]
  double clearance_window = 0.4;      //!< fraction of single support, centred at mid-swing [0.4]
  /// m/s³: outside that window both swing corners stay above j τ³ / 6 (τ: time since lift-off
  /// or until touchdown), capped at clearance_height; 0 = only above the ground [30]
  double clearance_jerk = 30.0;
  double tol = 1e-6;                  //!< Ipopt tol [1e-6]
  double constr_viol_tol = 1e-6;      //!< Ipopt constr_viol_tol [1e-6]
  double refine_tol = 1e-9;           //!< tol of refine() [1e-9]
  int max_iter = 1000;                //!< Ipopt max_iter [1000]
  Hessian hessian = Hessian::kFiniteDifference;  //!< second derivatives [finite-difference]
  LinearSolver linear_solver = LinearSolver::kCondensed;  //!< Ipopt's KKT solver [condensed]
  /// With the finite-difference Hessian: while x stays within this ∞-norm distance of where
  /// the Hessian's differences were last taken, Ipopt's next Hessian reuses them, weighted
  /// with its own multipliers (GaitProblem::hessianParts); 0 = differences at every iterate [1e-2]
  double hessian_reuse = 1e-2;
  int lbfgs_memory = 6;               //!< Ipopt limited_memory_max_history [6]
  double max_seconds = 60.0;          //!< Ipopt max_cpu_time [60]
  double dense_dt = 0.001;            //!< s, time step of max_violation_dense [0.001]
  /// `success` needs max_violation_dense ≤ dense_tol [1e-3]: a converged solve that cannot
  /// meet it after max_refinements rounds of adaptive collocation ends `dense_infeasible`.
  /// +inf switches the requirement (and the refinement) off.
  double dense_tol = 1e-3;
  int max_refinements = 3;            //!< rounds of adaptive collocation after Ipopt converges [3]
  int print_level = 0;                //!< Ipopt print_level, 0 = silent [0]
};

/// [start]: the kinematic nominal step and the seeded perturbation around it.
struct StartOptions {
  double base_height = 0.0;  //!< hip height above ground, m; 0 chooses it from the stride [0]
  double swing_apex = 0.08;  //!< swing sole height at mid-swing, m [0.08]
  int fit_samples = 200;     //!< samples of the nominal step fitted by the spline [200]
  double noise = 0.1;        //!< rad, amplitude of the seeded smooth perturbation [0.1]
  int noise_modes = 4;       //!< sine modes per joint in the perturbation [4]
};

}  // namespace gaitsweep::gait
