#include "gaitsweep/sim/rollout.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <ostream>
#include <stdexcept>

#include <Eigen/Dense>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/sim/simbody_biped.hpp"

namespace gaitsweep::sim {

const char* causeName(Cause cause) {
  switch (cause) {
    case Cause::kPitch: return "pitch";
    case Cause::kHeight: return "height";
    case Cause::kContact: return "contact";
    case Cause::kSlip: return "slip";
    case Cause::kTouchdown: return "touchdown";
    case Cause::kNone: break;
  }
  return "";
}

PlannedGait planGait(const gait::GaitProblem& problem, const Eigen::VectorXd& x, double dt) {
  if (x.size() != problem.numVariables())
    throw std::invalid_argument("planGait: x has " + std::to_string(x.size()) + " entries, the problem " +
                                std::to_string(problem.numVariables()));
  return planGait(problem, problem.splineParameters(x), x.tail(problem.numW()), dt);
}

PlannedGait planGait(const gait::GaitProblem& problem, const Eigen::VectorXd& p, const Eigen::VectorXd& w,
                     double dt) {
  if (!(dt > 0.0)) throw std::invalid_argument("planGait: dt must be positive");
  if (p.size() != problem.trajectory().numParams() || w.size() != problem.numW())
    throw std::invalid_argument("planGait: the gait has " + std::to_string(p.size()) + " spline and " +
                                std::to_string(w.size()) + " load-share parameters, the problem " +
                                std::to_string(problem.trajectory().numParams()) + " and " +
                                std::to_string(problem.numW()));
  PlannedGait g;
  g.task = problem.task();
  g.single_support_ratio = problem.options().single_support_ratio;
  g.dt = dt;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(problem.numVariables());
  x.tail(problem.numW()) = w;  // contactAt reads only the distribution parameters
  const gait::ContactSchedule schedule = [&](double s) { return problem.contactAt(x, s); };
  g.samples = gait::sampleTrajectory(problem.model(), problem.trajectory(), p, g.task, g.single_support_ratio, dt,
                                     schedule);
  return g;
}

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// The plan at one instant of a step, in the step's frame (stance foot at the origin).
struct Reference {
  Vec6 q, qd, tau;
  Eigen::Vector3d base, base_rate;
  Eigen::Vector2d swing;     //!< swing sole reference point (x, z)
  double share = 0.0;        //!< front foot's load share (0 in single support)
  bool double_support = false;
  double zmp = 0.0;          //!< x of the total centre of pressure
  double load = 0.0;         //!< N, the planned normal force on the feet (the ZMP's weight)
  double support_lo = 0.0, support_hi = 0.0;  //!< x range of the planned support (soles)
};

Reference referenceOf(const model::Model& model, const gait::TrajectorySample& s) {
  Reference r;
  r.q = s.q;
  r.qd = s.qd;
  r.tau = s.tau;
  r.base = s.base;
  r.base_rate = s.base_rate;
  r.swing = s.swing.head<2>();
  r.double_support = s.phase == model::Phase::kDoubleSupport;
  r.share = r.double_support ? s.load_share : 0.0;
  r.zmp = plan::plannedZmp(s);
  r.load = std::max(0.0, s.wrench_stance.force.y()) +
           (r.double_support ? std::max(0.0, s.wrench_swing.force.y()) : 0.0);
  r.support_lo = model.sole.heel_x;
  r.support_hi = r.double_support ? std::max(model.sole.toe_x, s.swing.x() + model.sole.toe_x) : model.sole.toe_x;
  return r;
}

Reference lerp(const Reference& a, const Reference& b, double f) {
  Reference r = a;
  r.q = a.q + f * (b.q - a.q);
  r.qd = a.qd + f * (b.qd - a.qd);
  r.tau = a.tau + f * (b.tau - a.tau);
  r.base = a.base + f * (b.base - a.base);
  r.base_rate = a.base_rate + f * (b.base_rate - a.base_rate);
  r.swing = a.swing + f * (b.swing - a.swing);
  r.share = a.share + f * (b.share - a.share);
  r.zmp = a.zmp + f * (b.zmp - a.zmp);
  r.load = a.load + f * (b.load - a.load);
  r.support_lo = a.support_lo + f * (b.support_lo - a.support_lo);
  r.support_hi = a.support_hi + f * (b.support_hi - a.support_hi);
  return r;
}

/// The controller (paper eqs. 8–9) and the referee of one rollout: at every tick it reads
/// the state, scores it against the plan, and sets the torques held until the next tick.
class Walk {
 public:
  Walk(const model::Model& model, const SimbodyBiped& biped, const plan::WalkPlan& walk, const RolloutOptions& o,
       bool log)
      : model_(model), biped_(biped), walk_(walk), o_(o), keep_log_(log) {
    refs_.reserve(walk.samples.size());
    for (const auto& s : walk.samples) refs_.push_back(referenceOf(model, s));
    reports_.resize(walk.steps.size());
    for (std::size_t n = 0; n < walk.steps.size(); ++n) {
      reports_[n].task = walk.steps[n].task;
      reports_[n].blended = walk.steps[n].blended;
    }
    const SimTK::State& state = biped.system().getDefaultState();
    base_u_ = biped.base().getFirstUIndex(state);
    nu_ = state.getNU();
    // Parity 0: the plan's q order is the model's; parity 1: legs swapped.
    for (int parity = 0; parity < 2; ++parity) {
      Legs& L = legs_[parity];
      for (int j = 0; j < 6; ++j) {
        const int mj = parity == 0 ? j : model.leg_swap[j];
        L.joint[j] = model.joint_names[mj];
        L.model_index[j] = mj;
        L.u[j] = biped.joint(L.joint[j]).getFirstUIndex(state);
        L.sign[j] = biped.pinSign(L.joint[j]);
        L.effort[j] = model.limits[mj].effort;
      }
      const std::string& foot0 = model.bodies[model::body::kStanceFoot].link;
      const std::string& foot1 = model.bodies[model::body::kSwingFoot].link;
      L.stance_foot = parity == 0 ? foot0 : foot1;
      L.swing_foot = parity == 0 ? foot1 : foot0;
    }
    sole_station_ = SimbodyBiped::toSim(0.0, model.sole.z);
    for (const std::string& link : biped.nonFootLinks()) guarded_.push_back(link);
  }

  double duration() const { return walk_.duration(); }

  /// The plan's first instant, with the base velocity that keeps the stance foot still.
  void initialState(SimTK::State& state) const {
    const Reference& r = refs_[static_cast<std::size_t>(walk_.steps.front().first)];
    const Legs& L = legs_[0];
    biped_.setBase(state, r.base, Eigen::Vector3d::Zero());
    for (int j = 0; j < 6; ++j) biped_.setJoint(state, L.joint[j], r.q[j], r.qd[j]);
    biped_.system().realize(state, SimTK::Stage::Position);
    const Eigen::Matrix3d A = legMap(state, L, L.stance_foot, 0);
    Eigen::Vector3d qd_pin;
    for (int i = 0; i < 3; ++i) qd_pin[i] = L.sign[i] * r.qd[i];
    const Eigen::Vector3d u_base = A * qd_pin;
    SimTK::Vector& u = state.updU();
    for (int i = 0; i < 3; ++i) u[base_u_ + i] = u_base[i];
  }

  void tick(SimTK::State& state) {
    const double t = state.getTime();
    const bool repeat = ticked_ && t <= last_tick_ + 1e-12;
    // The step at t: the last one started by t (a boundary belongs to the step it starts).
    const int last = static_cast<int>(walk_.steps.size()) - 1;
    while (n_ < last && t + 1e-9 * walk_.steps[n_ + 1].duration_s >= walk_.steps[n_ + 1].start_s) ++n_;
    while (n_ > 0 && t + 1e-9 * walk_.steps[n_].duration_s < walk_.steps[n_].start_s) --n_;
    const int n = n_;
    const plan::WalkStep& step = walk_.steps[n];
    const double tl = std::clamp(t - step.start_s, 0.0, step.duration_s);
    const Reference r = referenceAt(step, tl);
    const Legs& L = legs_[step.stance_leg % 2];
    StepReport& report = reports_[static_cast<std::size_t>(n)];
    report.reached = true;

    biped_.system().realize(state, SimTK::Stage::Dynamics);
    // Where the stance foot stood when step n began (its first tick, kept for the step).
    double& stance_start = stance_start_[static_cast<std::size_t>(n)];
    if (std::isnan(stance_start)) stance_start = soleRef(state, L.stance_foot).x();
    // The world x of the step's frame: the plan draws each step with its stance foot at 0.
    const double x0 = o_.controller.anchor == Anchor::kPlan ? step.x0_m : stance_start;

    // Torques: feed-forward + PD (robot convention, plan order) + balance.
    const auto& c = o_.controller;
    Vec6 q, qd;
    for (int j = 0; j < 6; ++j) {
      q[j] = biped_.jointAngle(state, L.joint[j]);
      qd[j] = biped_.jointRate(state, L.joint[j]);
    }
    Vec6 tau;
    const bool landing = tl >= step.touchdown_s - c.touchdown_lead_s;
    for (int j = 0; j < 6; ++j) {
      const double g = landing && j == 5 ? c.touchdown_ankle_gain : 1.0;  // the front ankle
      tau[j] = c.feedforward_scale * r.tau[j] + g * (c.kp[j % 3] * (r.q[j] - q[j]) + c.kd[j % 3] * (r.qd[j] - qd[j]));
    }
    const Eigen::Vector3d pose = biped_.basePose(state), rate = biped_.baseRate(state);
    const Eigen::Vector3d pose_plan = r.base + Eigen::Vector3d(x0, 0.0, 0.0);
    if (c.balance) {
      Eigen::Vector3d w;  // base wrench (F_x, F_z, M_pitch), robot convention
      for (int i = 0; i < 3; ++i)
        w[i] = c.base_kp[i] * (pose_plan[i] - pose[i]) + c.base_kd[i] * (r.base_rate[i] - rate[i]);
      const Eigen::Vector3d w_sim(-w[2], w[0], w[1]);  // Planar's (rotZ, x, y)
      const double share_front = r.double_support ? r.share : 0.0;
      const double weights[2] = {1.0 - share_front, share_front};
      const std::string* feet[2] = {&L.stance_foot, &L.swing_foot};
      for (int f = 0; f < 2; ++f) {
        if (weights[f] <= 0.0) continue;
        const Eigen::Vector3d t_pin = weights[f] * legMap(state, L, *feet[f], 3 * f).transpose() * w_sim;
        for (int i = 0; i < 3; ++i) tau[3 * f + i] += L.sign[3 * f + i] * t_pin[i];
      }
    }
    SimTK::Vector forces(nu_, 0.0);
    Vec6 applied;
    for (int j = 0; j < 6; ++j) {
      const double e = L.effort[j];
      applied[j] = std::clamp(tau[j], -e, e);
      if (!repeat) {
        metrics_.max_torque_ratio = std::max(metrics_.max_torque_ratio, std::abs(tau[j]) / e);
        report.max_torque_ratio = std::max(report.max_torque_ratio, std::abs(tau[j]) / e);
        if (std::abs(tau[j]) > e) ++saturated_;
        ++joint_ticks_;
      }
      forces[L.u[j]] = L.sign[j] * applied[j];
    }
    biped_.control().setAllMobilityForces(state, forces);
    if (repeat) return;
    ticked_ = true;
    last_tick_ = t;

    // The referee: errors from the plan.
    const double pitch_err = std::abs(pose[2] - pose_plan[2]);
    const double height_err = std::abs(pose[1] - pose_plan[1]);
    metrics_.max_base_x_error = std::max(metrics_.max_base_x_error, std::abs(pose[0] - pose_plan[0]));
    metrics_.max_base_height_error = std::max(metrics_.max_base_height_error, height_err);
    metrics_.max_pitch_error = std::max(metrics_.max_pitch_error, pitch_err);
    report.max_base_height_error = std::max(report.max_base_height_error, height_err);
    report.max_pitch_error = std::max(report.max_pitch_error, pitch_err);

    const Eigen::Vector2d stance = soleRef(state, L.stance_foot), swing = soleRef(state, L.swing_foot);
    const double slip = std::abs(stance.x() - stance_start);
    metrics_.max_slip = std::max(metrics_.max_slip, slip);
    report.max_slip = std::max(report.max_slip, slip);
    if (tl >= step.touchdown_s) {  // the front foot from its foothold, while it should be planted
      const double e = std::abs(swing.x() - (r.swing.x() + x0));
      metrics_.max_touchdown_error = std::max(metrics_.max_touchdown_error, e);
      report.touchdown_error = std::max(report.touchdown_error, e);
      report.touchdown_seen = true;
    }

    const GroundReaction ra = biped_.reaction(state, L.stance_foot), rb = biped_.reaction(state, L.swing_foot);
    const double fz = ra.fz + rb.fz;
    double cop = std::numeric_limits<double>::quiet_NaN();
    const double zmp_plan = r.zmp + x0;
    // Compared where both the simulation and the plan put more than 5 % of the weight on the
    // feet (with less, either centre of pressure is a ratio of small numbers), against the
    // planned ZMP held to the planned support: an optimum's ZMP is inside it, but a blended
    // transition can plan a near-flight whose ZMP runs metres off the soles (that excess is
    // the plan's, reported as planned_zmp_excess, not the simulation's error).
    const double loaded = 0.05 * model_.total_mass * model_.gravity;
    if (fz > loaded) cop = -(ra.moment + rb.moment) / fz;
    if (fz > loaded && r.load > loaded) {
      const double e = std::abs(cop - std::clamp(zmp_plan, r.support_lo + x0, r.support_hi + x0));
      cop_sq_ += e * e;
      ++cop_n_;
      report_cop_sq_[static_cast<std::size_t>(n)] += e * e;
      ++report_cop_n_[static_cast<std::size_t>(n)];
      metrics_.cop_max = std::max(metrics_.cop_max, e);
    }

    if (pitch_err > o_.thresholds.fall_pitch_rad) fall(t, n, Cause::kPitch);
    else if (height_err > o_.thresholds.fall_height_m) fall(t, n, Cause::kHeight);
    else
      for (const std::string& link : guarded_)
        if (biped_.linkOrigin(state, link).y() < o_.thresholds.fall_contact_m) {
          fall(t, n, Cause::kContact);
          break;
        }

    if (keep_log_) {
      LogRow row;
      row.t = t;
      row.step = n;
      row.x0 = x0;
      for (int j = 0; j < 6; ++j) {
        const int mj = L.model_index[j];
        row.q_plan[mj] = r.q[j];
        row.q_sim[mj] = q[j];
        row.tau_plan[mj] = r.tau[j];
        row.tau_sim[mj] = applied[j];
      }
      row.base_plan = pose_plan;
      row.base_sim = pose;
      row.zmp_plan = zmp_plan;
      row.cop_sim = cop;
      const int leg_stance = n % 2;
      row.fx[leg_stance] = ra.fx;
      row.fz[leg_stance] = ra.fz;
      row.fx[1 - leg_stance] = rb.fx;
      row.fz[1 - leg_stance] = rb.fz;
      log_.push_back(row);
    }
  }

  bool fell() const { return cause_ != Cause::kNone; }

  RolloutResult finish(double simulated, double wall) {
    RolloutResult out;
    out.metrics = metrics_;
    out.metrics.cop_rms = cop_n_ > 0 ? std::sqrt(cop_sq_ / cop_n_) : 0.0;
    out.metrics.saturated_fraction = joint_ticks_ > 0 ? static_cast<double>(saturated_) / joint_ticks_ : 0.0;
    out.metrics.realtime_factor = wall > 0.0 ? simulated / wall : 0.0;
    out.simulated_s = simulated;
    out.seconds = wall;
    out.steps = static_cast<int>(walk_.steps.size());
    out.fell = fell();
    out.fell_at_s = fell_at_;
    out.fell_at_step = fell() ? fell_step_ : -1;
    out.cause = cause_;
    const Thresholds& th = o_.thresholds;
    for (std::size_t n = 0; n < reports_.size(); ++n) {
      StepReport& r = reports_[n];
      r.cop_rms = report_cop_n_[n] > 0 ? std::sqrt(report_cop_sq_[n] / static_cast<double>(report_cop_n_[n])) : 0.0;
      if (fell() && static_cast<int>(n) == fell_step_) r.cause = cause_;
      else if (!r.reached) continue;
      else if (r.max_pitch_error >= th.walk_pitch_rad) r.cause = Cause::kPitch;
      else if (r.max_slip >= th.walk_slip_m) r.cause = Cause::kSlip;
      else if (r.touchdown_seen && r.touchdown_error >= th.walk_touchdown_m) r.cause = Cause::kTouchdown;
      r.fell = fell() && static_cast<int>(n) == fell_step_;
      r.walked = r.reached && !r.fell && r.cause == Cause::kNone;
    }
    out.step_reports = std::move(reports_);
    if (!out.fell) {
      const Thresholds& th = o_.thresholds;
      if (metrics_.max_pitch_error >= th.walk_pitch_rad) out.cause = Cause::kPitch;
      else if (metrics_.max_slip >= th.walk_slip_m) out.cause = Cause::kSlip;
      else if (metrics_.max_touchdown_error >= th.walk_touchdown_m) out.cause = Cause::kTouchdown;
    }
    out.walked = out.cause == Cause::kNone;
    out.log = std::move(log_);
    return out;
  }

 private:
  struct Legs {
    std::array<std::string, 6> joint;  //!< Simbody joint of plan joint j
    std::array<int, 6> model_index{};  //!< model q index of plan joint j
    std::array<int, 6> u{};            //!< its generalized speed index
    std::array<double, 6> sign{}, effort{};
    std::string stance_foot, swing_foot;
  };

  Reference referenceAt(const plan::WalkStep& step, double tl) const {
    const double pos = tl / walk_.dt;
    const int last = step.count - 1;
    const int i = std::clamp(static_cast<int>(std::floor(pos)), 0, last);
    const std::size_t base = static_cast<std::size_t>(step.first);
    if (i >= last) return refs_[base + static_cast<std::size_t>(last)];
    const gait::TrajectorySample* samples = walk_.samples.data() + base;
    const double span = samples[i + 1].t - samples[i].t;
    const double f = span > 0.0 ? std::clamp((tl - samples[i].t) / span, 0.0, 1.0) : 0.0;
    return lerp(refs_[base + static_cast<std::size_t>(i)], refs_[base + static_cast<std::size_t>(i) + 1], f);
  }

  /// A = −J_b⁻¹ J_q: the base velocity (Planar u) per pin rate of the leg of `foot`, whose
  /// pins are plan joints first..first+2, with that foot fixed.
  Eigen::Matrix3d legMap(const SimTK::State& state, const Legs& L, const std::string& foot, int first) const {
    SimTK::Matrix J;
    biped_.matter().calcFrameJacobian(state, biped_.link(foot).getMobilizedBodyIndex(), SimTK::Vec3(0), J);
    Eigen::Matrix3d jb, jq;
    const int rows[3] = {2, 3, 4};  // ω_z, v_x, v_y
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        jb(a, b) = J(rows[a], base_u_ + b);
        jq(a, b) = J(rows[a], L.u[first + b]);
      }
    return -jb.partialPivLu().solve(jq);
  }

  Eigen::Vector2d soleRef(const SimTK::State& state, const std::string& foot) const {
    const SimTK::Vec3 p = biped_.link(foot).findStationLocationInGround(state, sole_station_);
    return Eigen::Vector2d(p[0], p[1]);
  }

  void fall(double t, int step, Cause cause) {
    cause_ = cause;
    fell_at_ = t;
    fell_step_ = step;
  }

  const model::Model& model_;
  const SimbodyBiped& biped_;
  const plan::WalkPlan& walk_;
  const RolloutOptions& o_;
  bool keep_log_;
  std::vector<Reference> refs_;
  std::array<Legs, 2> legs_;
  int base_u_ = 0, nu_ = 0;
  SimTK::Vec3 sole_station_;
  std::vector<std::string> guarded_;

  bool ticked_ = false;
  double last_tick_ = 0.0;
  /// Per step: the stance sole's world x at the step's first tick (NaN until then).
  std::vector<double> stance_start_ = std::vector<double>(walk_.steps.size(), std::numeric_limits<double>::quiet_NaN());
  RolloutMetrics metrics_;
  double cop_sq_ = 0.0;
  long cop_n_ = 0, saturated_ = 0, joint_ticks_ = 0;
  Cause cause_ = Cause::kNone;
  double fell_at_ = 0.0;
  int fell_step_ = -1;
  int n_ = 0;  //!< the step of the last tick
  std::vector<StepReport> reports_;
  std::vector<long> report_cop_n_ = std::vector<long>(walk_.steps.size(), 0);  //!< per step: loaded ticks
  std::vector<double> report_cop_sq_ = std::vector<double>(walk_.steps.size(), 0.0);  //!< and their CoP error²
  std::vector<LogRow> log_;
};

class ControlTick : public SimTK::PeriodicEventHandler {
 public:
  ControlTick(Walk& walk, double period) : SimTK::PeriodicEventHandler(period), walk_(walk) {}
  void handleEvent(SimTK::State& state, SimTK::Real, bool& terminate) const override {
    walk_.tick(state);
    terminate = walk_.fell();
  }

 private:
  Walk& walk_;
};

}  // namespace

plan::WalkPlan repeatedWalk(const PlannedGait& gait, int steps) {
  if (gait.samples.size() < 2) throw std::invalid_argument("rollout: the plan has fewer than 2 samples");
  if (!(gait.dt > 0.0)) throw std::invalid_argument("rollout: the plan's time step must be positive");
  if (steps < 1) throw std::invalid_argument("rollout: steps must be at least 1");
  plan::WalkPlan walk;
  walk.dt = gait.dt;
  walk.samples = gait.samples;
  walk.steps.resize(static_cast<std::size_t>(steps));
  for (int n = 0; n < steps; ++n) {
    plan::WalkStep& s = walk.steps[static_cast<std::size_t>(n)];
    s.task = gait.task;
    s.start_s = n * gait.task.kt_s;
    s.duration_s = gait.task.kt_s;
    s.touchdown_s = gait.single_support_ratio * gait.task.kt_s;
    s.x0_m = n * gait.task.ks_m / 2.0;
    s.stance_leg = n % 2;
    s.first = 0;  // every step walks the same samples
    s.count = static_cast<int>(gait.samples.size());
  }
  return walk;
}

RolloutResult rollout(const model::Model& model, const PlannedGait& gait, const RolloutOptions& options,
                      const RolloutRequest& request) {
  return rollout(model, repeatedWalk(gait, options.steps), options, request);
}

RolloutResult rollout(const model::Model& model, const plan::WalkPlan& walk, const RolloutOptions& options,
                      const RolloutRequest& request) {
  if (walk.steps.empty()) throw std::invalid_argument("rollout: the walk has no step");
  if (!(walk.dt > 0.0)) throw std::invalid_argument("rollout: the plan's time step must be positive");
  for (const plan::WalkStep& s : walk.steps)
    if (s.count < 2 || s.first < 0 || static_cast<std::size_t>(s.first) + static_cast<std::size_t>(s.count) > walk.samples.size())
      throw std::invalid_argument("rollout: a step of the walk has fewer than 2 samples or none in the plan");
  const auto start = std::chrono::steady_clock::now();
  SimbodyBiped biped(model.urdf_text, model.gravity, options.contact);
  Walk w(model, biped, walk, options, request.log);
  const double hold = 1.0 / options.controller.control_rate_hz;
  biped.system().addEventHandler(new ControlTick(w, hold));  // the system owns it
  biped.system().realizeTopology();

  SimTK::State state = biped.system().getDefaultState();
  w.initialState(state);
  w.tick(state);
  const std::unique_ptr<SimTK::Integrator> integ = makeIntegrator(biped.system(), options);
  SimTK::TimeStepper stepper(biped.system(), *integ);
  stepper.initialize(state);
  const double end = w.duration();
  stepper.stepTo(end);
  const double simulated = stepper.getTime();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RolloutResult result = w.finish(simulated, wall);
  result.integrator_steps = integ->getNumStepsTaken();
  result.integrator_attempts = integ->getNumStepsAttempted();
  result.dynamics_evaluations = integ->getNumRealizations();
  return result;
}

void writeRolloutLog(std::ostream& out, const model::Model& model, const std::vector<LogRow>& log) {
  out << "t_s,step";
  for (const char* kind : {"q_plan", "q_sim"})
    for (const auto& name : model.joint_names) out << ',' << kind << '_' << name << "_rad";
  for (const char* kind : {"tau_plan", "tau_sim"})
    for (const auto& name : model.joint_names) out << ',' << kind << '_' << name << "_Nm";
  out << ",base_x_plan_m,base_z_plan_m,base_pitch_plan_rad,base_x_sim_m,base_z_sim_m,base_pitch_sim_rad"
         ",zmp_plan_x_m,cop_sim_x_m";
  for (int leg = 0; leg < 2; ++leg) {
    const std::string& foot = model.bodies[leg == 0 ? model::body::kStanceFoot : model::body::kSwingFoot].link;
    out << ",fx_" << foot << "_N,fz_" << foot << "_N";
  }
  out << ",stance_x_m\n";
  out.precision(9);
  for (const LogRow& r : log) {
    out << r.t << ',' << r.step;
    for (const auto* a : {&r.q_plan, &r.q_sim, &r.tau_plan, &r.tau_sim})
      for (double v : *a) out << ',' << v;
    for (const auto* b : {&r.base_plan, &r.base_sim})
      for (int i = 0; i < 3; ++i) out << ',' << (*b)[i];
    out << ',' << r.zmp_plan << ',';
    if (std::isfinite(r.cop_sim)) out << r.cop_sim;
    for (int leg = 0; leg < 2; ++leg) out << ',' << r.fx[leg] << ',' << r.fz[leg];
    out << ',' << r.x0 << '\n';
  }
}

}  // namespace gaitsweep::sim
