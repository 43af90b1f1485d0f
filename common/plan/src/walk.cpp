#include "gaitsweep/plan/walk.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "gaitsweep/gait/task.hpp"

namespace gaitsweep::plan {
namespace {

using Vec6 = gait::Vec6;
using Derivs = Eigen::Matrix<double, 4, 6>;

/// ∫₀ᵘ b_BC = 5u⁴/2 − 3u⁵ + u⁶.
double blendIntegral(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 0.5 + (u - 1.0);
  const double u4 = u * u * u * u;
  return u4 * (2.5 - 3.0 * u + u * u);
}

/// Walk time t(α) of a transition step (α ≤ r_p): ∫₀^α T.
double transitionTime(double alpha, double ka, double kb, double rp) {
  return ka * alpha + (kb - ka) * rp * blendIntegral(alpha / rp);
}

std::string stepName(int n, const gait::Task& t) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "step %d (ks %g m, kt %g s)", n, t.ks_m, t.kt_s);
  return buf;
}

}  // namespace

bool sameGait(const StepGait& a, const StepGait& b) {
  return a.task.ks_m == b.task.ks_m && a.task.kt_s == b.task.kt_s && a.p == b.p && a.w == b.w;
}

BlendWeight blendBC(double u) {
  if (u <= 0.0) return {0.0, 0.0, 0.0};
  if (u >= 1.0) return {1.0, 0.0, 0.0};
  const double u2 = u * u;
  return {gait::blendWeight(u), 30.0 * u2 * (1.0 - 2.0 * u + u2), 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2)};
}

double plannedZmp(const gait::TrajectorySample& s) {
  double fz = 0.0, moment = 0.0;
  const auto add = [&](double f, double zmp) {
    if (f > 0.0 && std::isfinite(zmp)) {
      fz += f;
      moment += f * zmp;
    }
  };
  add(s.wrench_stance.force.y(), s.zmp_stance);
  if (s.phase == model::Phase::kDoubleSupport) add(s.wrench_swing.force.y(), s.zmp_swing);
  return fz > 0.0 ? moment / fz : 0.0;
}

double zmpExcess(const model::Model& model, const gait::TrajectorySample& s) {
  const double zmp = plannedZmp(s);
  const double heel = model.sole.heel_x;
  const double toe = s.phase == model::Phase::kDoubleSupport ? s.swing[0] + model.sole.toe_x : model.sole.toe_x;
  return std::max({0.0, heel - zmp, zmp - toe});
}

WorldSample worldSample(const model::Model& model, const WalkPlan& walk, int step, int index) {
  const WalkStep& s = walk.steps[static_cast<std::size_t>(step)];
  const gait::TrajectorySample& x = walk.samples[static_cast<std::size_t>(index)];
  WorldSample w;
  w.t = s.start_s + x.t;
  w.step = step;
  w.double_support = x.phase == model::Phase::kDoubleSupport;
  for (int j = 0; j < 6; ++j) {  // plan joint j is model joint j (stance leg 0) or leg_swap[j]
    const int mj = s.stance_leg % 2 == 0 ? j : model.leg_swap[j];
    w.q[mj] = x.q[j];
    w.qd[mj] = x.qd[j];
    w.qdd[mj] = x.qdd[j];
    w.tau[mj] = x.tau[j];
  }
  w.base = x.base + Eigen::Vector3d(s.x0_m, 0.0, 0.0);
  w.base_rate = x.base_rate;
  w.zmp = plannedZmp(x) + s.x0_m;
  return w;
}

double transitionDuration(double kt_from, double kt_to, double rp) { return kt_to - 0.5 * rp * (kt_to - kt_from); }

double transitionPhase(double t, double ka, double kb, double rp) {
  const double t_touch = 0.5 * rp * (ka + kb);
  if (t >= t_touch) return std::min(1.0, rp + (t - t_touch) / kb);
  if (t <= 0.0) return 0.0;
  // t(α) is increasing (its slope T(α) > 0): safeguarded Newton on [0, r_p].
  double lo = 0.0, hi = rp;
  double alpha = std::clamp(t / (0.5 * (ka + kb)), lo, hi);
  for (int it = 0; it < 60; ++it) {
    const double f = transitionTime(alpha, ka, kb, rp) - t;
    if (f > 0.0) hi = alpha;
    else lo = alpha;
    const double slope = ka + (kb - ka) * blendBC(alpha / rp).b;
    double next = alpha - f / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - alpha) <= 1e-15 * rp) return next;
    alpha = next;
  }
  return alpha;
}

WalkPlanner::WalkPlanner(const model::Model& model, const spline::SplineTrajectory& trajectory,
                         const gait::StepPhases& phases, PlanOptions options)
    : model_(model), trajectory_(trajectory), phases_(phases), options_(options), data_(model) {
  if (!(options.dt > 0.0) || !std::isfinite(options.dt))
    throw std::invalid_argument("plan: dt must be a positive time step, not " + std::to_string(options.dt));
}

int WalkPlanner::samplesOf(double duration) const {
  return std::max(1, static_cast<int>(std::ceil(duration / options_.dt - 1e-9))) + 1;
}

void WalkPlanner::reserve(WalkPlan& out, int steps, double max_kt_s) const {
  out.steps.reserve(static_cast<std::size_t>(std::max(steps, 0)));
  out.samples.reserve(static_cast<std::size_t>(std::max(steps, 0)) * static_cast<std::size_t>(samplesOf(max_kt_s)));
}

void WalkPlanner::pureStep(const gait::Task& task, const Eigen::VectorXd& p, const Eigen::VectorXd& w,
                           gait::TrajectorySample* out, int count) {
  const double kt = task.kt_s;
  Derivs d;
  for (int i = 0; i < count; ++i) {
    const double t = std::min(kt, i * options_.dt);
    trajectory_.evaluate(p, t, kt, 2, d);
    gait::sampleAt(model_, data_, t, d.row(0).transpose(), d.row(1).transpose(), d.row(2).transpose(),
                   phases_.contactAt(w, t / kt), out[i]);
  }
}

void WalkPlanner::transitionStep(const StepGait& from, const StepGait& to, gait::TrajectorySample* out, int count) {
  const double rp = phases_.singleSupportRatio();
  const double ka = from.task.kt_s, kb = to.task.kt_s;
  const double duration = transitionDuration(ka, kb, rp);
  Derivs fa, fb;
  for (int i = 0; i < count; ++i) {
    const double t = std::min(duration, i * options_.dt);
    const double alpha = transitionPhase(t, ka, kb, rp);
    trajectory_.evaluate(to.p, alpha * kb, kb, 2, fb);
    if (alpha >= rp) {  // G_n alone, at its own time α k_t,n
      gait::sampleAt(model_, data_, t, fb.row(0).transpose(), fb.row(1).transpose(), fb.row(2).transpose(),
                     phases_.contactAt(to.w, alpha), out[i]);
      continue;
    }
    trajectory_.evaluate(from.p, alpha * ka, ka, 2, fa);
    const BlendWeight bw = blendBC(alpha / rp);
    const double b = bw.b, db = bw.db / rp, ddb = bw.ddb / (rp * rp);  // d/dα
    const Vec6 diff = (fb.row(0) - fa.row(0)).transpose();
    const Vec6 va = ka * fa.row(1).transpose(), vb = kb * fb.row(1).transpose();              // df/dα
    const Vec6 aa = ka * ka * fa.row(2).transpose(), ab = kb * kb * fb.row(2).transpose();    // d²f/dα²
    const Vec6 y = fa.row(0).transpose() + b * diff;
    const Vec6 y1 = db * diff + b * vb + (1.0 - b) * va;
    const Vec6 y2 = ddb * diff + 2.0 * db * (vb - va) + b * ab + (1.0 - b) * aa;
    const double T = b * kb + (1.0 - b) * ka, dT = db * (kb - ka);
    const double rate = 1.0 / T, accel = -dT / (T * T * T);  // α̇, α̈
    gait::sampleAt(model_, data_, t, y, y1 * rate, y2 * (rate * rate) + y1 * accel,
                   model::ContactT<double>::single(), out[i]);
  }
}

void WalkPlanner::plan(const StepGait* gaits, int count, WalkPlan& out) {
  if (count < 1) throw std::invalid_argument("plan: the walk has no step");
  const double rp = phases_.singleSupportRatio();
  for (int n = 0; n < count; ++n) {
    const StepGait& g = gaits[n];
    if (!(std::isfinite(g.task.kt_s) && g.task.kt_s > 0.0) || !(std::isfinite(g.task.ks_m) && g.task.ks_m >= 0.0))
      throw std::invalid_argument("plan: " + stepName(n, g.task) +
                                  ": the step time must be positive and the stride non-negative, both finite");
    if (g.transition_p.size() != 0 &&
        (g.transition_p.size() != trajectory_.numParams() || g.transition_w.size() != phases_.numW()))
      throw std::invalid_argument("plan: " + stepName(n, g.task) + ": the optimized transition has " +
                                  std::to_string(g.transition_p.size()) + " spline and " +
                                  std::to_string(g.transition_w.size()) + " load-share parameters, the walk " +
                                  std::to_string(trajectory_.numParams()) + " and " + std::to_string(phases_.numW()));
    if (g.p.size() != trajectory_.numParams() || g.w.size() != phases_.numW())
      throw std::invalid_argument("plan: " + stepName(n, g.task) + ": the gait has " + std::to_string(g.p.size()) +
                                  " spline and " + std::to_string(g.w.size()) + " load-share parameters, the walk " +
                                  std::to_string(trajectory_.numParams()) + " and " + std::to_string(phases_.numW()));
  }
  out.dt = options_.dt;
  out.steps.resize(static_cast<std::size_t>(count));
  // Sizes first, so that the samples are resized once.
  std::size_t total = 0;
  double start = 0.0, x0 = 0.0;
  for (int n = 0; n < count; ++n) {
    const StepGait& g = gaits[n];
    WalkStep& s = out.steps[static_cast<std::size_t>(n)];
    s.task = g.task;
    const bool switches = n > 0 && !sameGait(gaits[n - 1], g);
    s.optimized = switches && g.transition_p.size() != 0;
    s.blended = options_.blend && switches && !s.optimized;
    const double ka = n > 0 ? gaits[n - 1].task.kt_s : g.task.kt_s;
    s.duration_s = s.blended ? transitionDuration(ka, g.task.kt_s, rp) : g.task.kt_s;
    s.touchdown_s = s.blended ? 0.5 * rp * (ka + g.task.kt_s) : rp * g.task.kt_s;
    s.start_s = start;
    s.x0_m = x0;
    s.stance_leg = n % 2;
    s.first = static_cast<int>(total);
    s.count = samplesOf(s.duration_s);
    total += static_cast<std::size_t>(s.count);
    start += s.duration_s;
    x0 += 0.5 * g.task.ks_m;  // this step's gait lands its front foot at k_s / 2
  }
  out.samples.resize(total);
  for (int n = 0; n < count; ++n) {
    WalkStep& s = out.steps[static_cast<std::size_t>(n)];
    gait::TrajectorySample* dst = out.samples.data() + s.first;
    if (s.blended) transitionStep(gaits[n - 1], gaits[n], dst, s.count);
    else if (s.optimized) pureStep(gaits[n].task, gaits[n].transition_p, gaits[n].transition_w, dst, s.count);
    else pureStep(gaits[n].task, gaits[n].p, gaits[n].w, dst, s.count);
    s.zmp_excess_m = 0.0;
    int outside = 0;
    for (int i = 0; i < s.count; ++i) {
      const double e = zmpExcess(model_, dst[i]);
      s.zmp_excess_m = std::max(s.zmp_excess_m, e);
      if (e > 0.0) ++outside;
    }
    s.zmp_outside = static_cast<double>(outside) / s.count;
  }
}

}  // namespace gaitsweep::plan
