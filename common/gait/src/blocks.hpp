#pragma once
// The constraint blocks of the gait NLP. Each knows, per knot, how many rows it writes,
// their bounds and values (templated on the scalar) and how a row's violation is
// normalized. Internal to gaitsweep::gait.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gaitsweep/gait/problem.hpp"

namespace gaitsweep::gait {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// What every block needs to know about the problem.
struct BlockContext {
  const model::Model& model;
  const ProblemOptions& options;
  const Task& task;
};

class Block {
 public:
  Block(std::string name, const BlockContext& ctx) : name_(std::move(name)), ctx_(ctx) {}
  virtual ~Block() = default;
  const std::string& name() const { return name_; }
  /// Rows written at knot k (0 when the block does not apply there).
  virtual int rows(const Knot& k) const = 0;
  virtual void bounds(const Knot& k, double* lo, double* up) const = 0;
  virtual void eval(const KnotEval<double>& e, double* g) const = 0;
  virtual void eval(const KnotEval<AD19>& e, AD19* g) const = 0;
  /// Factor that brings row r to order one for Ipopt (violations use the unscaled row).
  virtual double scale(const Knot& k, int r) const {
    (void)k;
    (void)r;
    return 1.0;
  }
  /// Bit j set: row r depends on joint j (its q, q̇ or q̈). Sets the row's Jacobian pattern.
  virtual unsigned jointMask(const Knot& k, int r) const {
    (void)k;
    (void)r;
    return 0x3f;
  }
  /// Normalized violation of row r: two-sided rows by interval width, others in their
  /// own units.
  virtual double violation(const KnotEval<double>& e, int r, double g, double lo,
                           double up) const {
    (void)e;
    (void)r;
    const double exceed = std::max({0.0, lo - g, g - up});
    return std::isfinite(lo) && std::isfinite(up) && up > lo ? exceed / (up - lo) : exceed;
  }

 protected:
  /// The double-support knot at touchdown repeats the single-support knot at r_p k_t.
  static bool repeatsSwitch(const Knot& k) {
    return k.phase == model::Phase::kDoubleSupport && k.u == 0.0;
  }
  bool kinematicKnot(const Knot& k) const { return k.constrained && !repeatsSwitch(k); }
  /// With load shares λ(0) = ρ(0) = 0 the touchdown dynamics equal single support's too.
  bool dynamicKnot(const Knot& k) const {
    return k.constrained && !(repeatsSwitch(k) && ctx_.options.split == Split::kLoadShare);
  }
  double shrink() const { return 1.0 - ctx_.options.limit_margin; }

  std::string name_;
  BlockContext ctx_;
};

/// Adapts a block with `template <class S> void compute(const KnotEval<S>&, S*) const`.
template <typename Derived>
class BlockT : public Block {
 public:
  using Block::Block;
  void eval(const KnotEval<double>& e, double* g) const override {
    static_cast<const Derived&>(*this).compute(e, g);
  }
  void eval(const KnotEval<AD19>& e, AD19* g) const override {
    static_cast<const Derived&>(*this).compute(e, g);
  }
};

/// Joint positions within their (shrunk) ranges. Linear in z.
class JointPositionBlock : public BlockT<JointPositionBlock> {
 public:
  explicit JointPositionBlock(const BlockContext& c) : BlockT("joint_position", c) {}
  int rows(const Knot& k) const override { return kinematicKnot(k) ? 6 : 0; }
  void bounds(const Knot&, double* lo, double* up) const override {
    for (int j = 0; j < 6; ++j) {
      const model::JointLimits& l = ctx_.model.limits[j];
      const double half = 0.5 * (l.upper - l.lower) * shrink(), mid = 0.5 * (l.upper + l.lower);
      lo[j] = mid - half;
      up[j] = mid + half;
    }
  }
  unsigned jointMask(const Knot&, int r) const override { return 1u << r; }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    for (int j = 0; j < 6; ++j) g[j] = e.q[j];
  }
};

/// |q̇_j| within the velocity limits. Linear in z.
class JointVelocityBlock : public BlockT<JointVelocityBlock> {
 public:
  explicit JointVelocityBlock(const BlockContext& c) : BlockT("joint_velocity", c) {}
  int rows(const Knot& k) const override { return kinematicKnot(k) ? 6 : 0; }
  void bounds(const Knot&, double* lo, double* up) const override {
    for (int j = 0; j < 6; ++j) {
      up[j] = ctx_.model.limits[j].velocity * shrink();
      lo[j] = -up[j];
    }
  }
  unsigned jointMask(const Knot&, int r) const override { return 1u << r; }
  double scale(const Knot&, int r) const override { return 1.0 / ctx_.model.limits[r].velocity; }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    for (int j = 0; j < 6; ++j) g[j] = e.v[j];
  }
};

/// Base pitch within ±max_base_pitch and, if set, hip height above min_base_height.
class PostureBlock : public BlockT<PostureBlock> {
 public:
  explicit PostureBlock(const BlockContext& c) : BlockT("posture", c) {}
  int rows(const Knot& k) const override {
    return kinematicKnot(k) ? (ctx_.options.min_base_height > 0.0 ? 2 : 1) : 0;
  }
  void bounds(const Knot&, double* lo, double* up) const override {
    lo[0] = -ctx_.options.max_base_pitch;
    up[0] = ctx_.options.max_base_pitch;
    if (ctx_.options.min_base_height > 0.0) {
      lo[1] = ctx_.options.min_base_height;
      up[1] = kInf;
    }
  }
  /// The base follows from the stance leg alone.
  unsigned jointMask(const Knot&, int) const override { return 0x7; }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    g[0] = e.data.theta[model::body::kBase];
    if (ctx_.options.min_base_height > 0.0) g[1] = e.data.p[model::body::kBase].y();
  }
};

/// |τ_j| within the effort limits (inverse dynamics).
class TorqueBlock : public BlockT<TorqueBlock> {
 public:
  explicit TorqueBlock(const BlockContext& c) : BlockT("torque", c) {}
  int rows(const Knot& k) const override { return dynamicKnot(k) ? 6 : 0; }
  void bounds(const Knot&, double* lo, double* up) const override {
    for (int j = 0; j < 6; ++j) {
      up[j] = ctx_.model.limits[j].effort * shrink();
      lo[j] = -up[j];
    }
  }
  double scale(const Knot&, int r) const override { return 1.0 / ctx_.model.limits[r].effort; }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    for (int j = 0; j < 6; ++j) g[j] = e.data.tau[j];
  }
};

/// Contact stability of the loaded feet: unilateral force, friction cone and centre of
/// pressure inside the sole with a margin, all division-free, for a wrench (F, M) about a
/// sole reference point:
///   F_z ≥ f_min,   F_x − μ F_z ≤ 0,   −F_x − μ F_z ≤ 0,
///   (x_heel + m) F_z + M ≤ 0,   −(x_toe − m) F_z − M ≤ 0.
/// Single support: the stance foot (5 rows). Double support with load shares: each foot
/// carries λ or 1 − λ of one wrench (F, M_r) about its own reference point, so each foot's
/// rows are that fraction of the rows of (F, M_r); their sum, the rows of (F, M_r), is the
/// one set of 5 rows that holds for both (writing both feet would duplicate constraints up to
/// positive factors and vanish where a foot's share does). Double support with least
/// squares: the total F_z ≥ f_min, then per foot F_z ≥ 0 and the four cone/ZMP rows (11).
class ContactBlock : public BlockT<ContactBlock> {
 public:
  explicit ContactBlock(const BlockContext& c) : BlockT("contact", c) {}
  bool perFoot(const Knot& k) const {
    return k.phase == model::Phase::kDoubleSupport && ctx_.options.split == Split::kLeastSquares;
  }
  int rows(const Knot& k) const override {
    if (!dynamicKnot(k)) return 0;
    return perFoot(k) ? 11 : 5;
  }
  void bounds(const Knot& k, double* lo, double* up) const override {
    const auto foot = [&](double* l, double* u, double fmin) {
      l[0] = fmin;
      u[0] = kInf;
      for (int i = 1; i < 5; ++i) {
        l[i] = -kInf;
        u[i] = 0.0;
      }
    };
    if (!perFoot(k)) {
      foot(lo, up, ctx_.options.min_normal_force);
      return;
    }
    lo[0] = ctx_.options.min_normal_force;
    up[0] = kInf;
    foot(lo + 1, up + 1, 0.0);
    foot(lo + 6, up + 6, 0.0);
  }
  /// Forces by the weight, ZMP rows by weight × sole length.
  double scale(const Knot& k, int r) const override {
    const double weight = ctx_.model.total_mass * ctx_.model.gravity;
    return footRow(k, r) >= 3
               ? 1.0 / (weight * (ctx_.model.sole.toe_x - ctx_.model.sole.heel_x))
               : 1.0 / weight;
  }
  template <typename S>
  void footRows(const model::WrenchT<S>& w, S* g) const {
    const double mu = ctx_.options.friction, m = ctx_.options.zmp_margin;
    const model::Sole& sole = ctx_.model.sole;
    g[0] = w.force.y();
    g[1] = w.force.x() - mu * w.force.y();
    g[2] = -w.force.x() - mu * w.force.y();
    g[3] = (sole.heel_x + m) * w.force.y() + w.moment;
    g[4] = -(sole.toe_x - m) * w.force.y() - w.moment;
  }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    const model::DataTpl<S>& d = e.data;
    if (e.knot->phase == model::Phase::kSingleSupport) {
      footRows(d.wrench_stance, g);
    } else if (!perFoot(*e.knot)) {
      S front[5];
      footRows(d.wrench_stance, g);
      footRows(d.wrench_swing, front);
      for (int i = 0; i < 5; ++i) g[i] += front[i];
    } else {
      g[0] = d.wrench_stance.force.y() + d.wrench_swing.force.y();
      footRows(d.wrench_stance, g + 1);
      footRows(d.wrench_swing, g + 6);
    }
  }
  /// Friction rows as the ratio F_x / F_z in [−μ, μ] and ZMP rows as the centre of pressure
  /// in [x_heel + m, x_toe − m], both divided by their interval width (with F_z no smaller
  /// than min_normal_force); normal forces in units of the robot's weight (in N they would
  /// dwarf every other row).
  double violation(const KnotEval<double>& e, int r, double g, double lo,
                   double up) const override {
    const double exceed = std::max({0.0, lo - g, g - up});
    const int row = footRow(*e.knot, r);
    if (row <= 0) return exceed / (ctx_.model.total_mass * ctx_.model.gravity);
    const model::DataTpl<double>& d = e.data;
    double fz = d.wrench_stance.force.y();
    if (perFoot(*e.knot) && r >= 6) fz = d.wrench_swing.force.y();
    if (!perFoot(*e.knot) && e.knot->phase == model::Phase::kDoubleSupport)
      fz += d.wrench_swing.force.y();
    const double weight = ctx_.model.total_mass * ctx_.model.gravity;
    // Below the unilateral bound the ratios mean nothing (and at F_z → 0 they explode): the
    // normal-force row reports that defect, these are measured against the bound's force.
    fz = std::max({fz, ctx_.options.min_normal_force, 1e-9 * weight});
    const double width = row <= 2 ? 2.0 * ctx_.options.friction
                                  : ctx_.model.sole.toe_x - ctx_.model.sole.heel_x -
                                        2.0 * ctx_.options.zmp_margin;
    return exceed / fz / width;
  }

 private:
  /// Row index within a foot's five (−1 for the total normal force of per-foot rows).
  int footRow(const Knot& k, int r) const {
    if (!perFoot(k)) return r;
    return r == 0 ? -1 : (r - 1) % 5;
  }
};

/// Both swing sole corners above the ground in single support, and above
/// clearance_height within clearance_window of the single-support time around mid-swing.
class ClearanceBlock : public BlockT<ClearanceBlock> {
 public:
  explicit ClearanceBlock(const BlockContext& c) : BlockT("clearance", c) {}
  int rows(const Knot& k) const override {
    return k.constrained && k.phase == model::Phase::kSingleSupport && k.s > 0.0 &&
                   k.s < ctx_.options.single_support_ratio
               ? 2
               : 0;
  }
  /// In the window around mid-swing both corners clear clearance_height; outside it, they
  /// clear the height of a foot leaving (or reaching) rest at constant jerk j =
  /// clearance_jerk, j τ³ / 6 with τ the time since lift-off or until touchdown, capped at
  /// clearance_height: without it, the torque optimum grazes the ground with its toe for the
  /// last 100 ms of single support, and a simulated foot then touches down early.
  void bounds(const Knot& k, double* lo, double* up) const override {
    const ProblemOptions& o = ctx_.options;
    const double sigma = k.s / o.single_support_ratio;
    const bool window = std::abs(sigma - 0.5) <= 0.5 * o.clearance_window;
    const double tau = std::min(k.s, o.single_support_ratio - k.s) * ctx_.task.kt_s;
    lo[0] = lo[1] = window ? o.clearance_height : std::min(o.clearance_height, o.clearance_jerk * tau * tau * tau / 6.0);
    up[0] = up[1] = kInf;
  }
  double scale(const Knot&, int) const override { return 10.0; }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    g[0] = e.data.swing_heel.y();
    g[1] = e.data.swing_toe.y();
  }
};

/// The swing foot at rest on the ground at a target x: sole reference point (x, 0), flat,
/// zero velocity and, for the first `rows` ≥ 9, zero acceleration.
template <typename Derived>
class FootAtRestBlock : public BlockT<Derived> {
 public:
  using BlockT<Derived>::BlockT;
  void bounds(const Knot& k, double* lo, double* up) const override {
    for (int i = 0; i < this->rows(k); ++i) lo[i] = up[i] = 0.0;
  }
  template <typename S>
  void compute(const KnotEval<S>& e, S* g) const {
    const int f = model::body::kSwingFoot;
    const model::DataTpl<S>& d = e.data;
    g[0] = d.swing_ref.x() - static_cast<const Derived&>(*this).targetX();
    g[1] = d.swing_ref.y();
    g[2] = d.theta[f];
    g[3] = d.v[f].x();
    g[4] = d.v[f].y();
    g[5] = d.omega[f];
    if (this->rows(*e.knot) < 9) return;
    g[6] = d.a[f].x();
    g[7] = d.a[f].y();
    g[8] = d.alpha[f];
  }
};

/// Lift-off (t = 0): the swing foot leaves from −k_s/2 at rest (paper eq. 2): pose,
/// velocity and acceleration. By cyclicity these are also the front foot's conditions at
/// t = k_t, whose own rows are therefore omitted.
class LiftOffBlock : public FootAtRestBlock<LiftOffBlock> {
 public:
  explicit LiftOffBlock(const BlockContext& c) : FootAtRestBlock("liftoff", c) {}
  int rows(const Knot& k) const override { return k.liftoff ? 9 : 0; }
  double targetX() const { return -0.5 * ctx_.task.ks_m; }
};

/// Double support: the front foot planted at +k_s/2 (Task::frontX). At touchdown (u = 0) pose,
/// velocity and acceleration (9 rows); at the later planted knots pose and velocity (6 rows).
///
/// Why not all nine at every double-support knot: the foot pitch is linear in q, so its
/// conditions are linear in z, and double support spans only about six spline intervals
/// (11 control points per joint). Pose, velocity and acceleration at touchdown, at lift-off
/// (t = 0 ≡ k_t) and at more than one knot in between exceed those 11 coefficients: the
/// equality Jacobian becomes exactly rank-deficient (the pitch) or nearly so (x, z) and the
/// interior-point iterations stall. The default, planted knots at u = 0, 1/3, 2/3, gives
/// 3 + 2 + 2 + 3 = 10 conditions per channel; the dense check (max_violation_dense, every
/// 1 ms) reports how far the foot drifts between them.
class PlantedBlock : public FootAtRestBlock<PlantedBlock> {
 public:
  explicit PlantedBlock(const BlockContext& c) : FootAtRestBlock("planted", c) {}
  int rows(const Knot& k) const override { return k.planted ? (k.u == 0.0 ? 9 : 6) : 0; }
  double targetX() const { return ctx_.task.frontX(); }
};

/// Adaptive collocation's added double-support knots: the planted foot's pose and velocity
/// kept within ±dense_tol / 2 of rest (inequalities, not equalities: more planted equalities
/// make the equality Jacobian rank-deficient, see PlantedBlock). Violations in the rows' own
/// units, as the planted rows' are in the dense check.
class PlantedBandBlock : public FootAtRestBlock<PlantedBandBlock> {
 public:
  explicit PlantedBandBlock(const BlockContext& c) : FootAtRestBlock("planted_band", c) {}
  int rows(const Knot& k) const override { return k.band ? 6 : 0; }
  void bounds(const Knot& k, double* lo, double* up) const override {
    const double half = 0.5 * ctx_.options.dense_tol;
    for (int i = 0; i < rows(k); ++i) lo[i] = -half, up[i] = half;
  }
  double violation(const KnotEval<double>& e, int r, double g, double lo, double up) const override {
    (void)e;
    (void)r;
    return std::max({0.0, lo - g, g - up});
  }
  double targetX() const { return ctx_.task.frontX(); }
};

/// The cost integrand at a knot: |q̇|² or |τ|².
template <typename S>
S costIntegrand(Cost cost, const KnotEval<S>& e) {
  return cost == Cost::kVelocity ? S(e.v.squaredNorm()) : S(e.data.tau.squaredNorm());
}

}  // namespace gaitsweep::gait
