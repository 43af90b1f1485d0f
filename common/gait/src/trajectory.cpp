#include "gaitsweep/gait/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>

namespace gaitsweep::gait {

namespace {
constexpr int kShareDegree = 3;  //!< the load-share curve is cubic
}  // namespace

StepPhases::StepPhases(double single_support_ratio, bool least_squares, int load_share_points)
    : ratio_(single_support_ratio),
      least_squares_(least_squares),
      share_basis_(kShareDegree, std::max(load_share_points, kShareDegree + 1)) {
  if (!(single_support_ratio > 0.0 && single_support_ratio < 1.0))
    throw std::invalid_argument("single_support_ratio must be in (0, 1), not " + std::to_string(single_support_ratio));
}

double StepPhases::loadShare(const Eigen::Ref<const Eigen::VectorXd>& w, double u) const {
  const int n_share = share_basis_.size();
  spline::BasisRow row;
  share_basis_.basis(u, 0, row);
  double lambda = 0.0;
  for (int b = 0; b < row.count; ++b) {
    const int m = row.first + b;
    lambda += row.value[0][b] * (m == 0 ? 0.0 : m == n_share - 1 ? 1.0 : w[m - 1]);
  }
  return lambda;
}

model::ContactT<double> StepPhases::contactAt(const Eigen::Ref<const Eigen::VectorXd>& w, double s) const {
  if (s <= ratio_) return model::ContactT<double>::single();
  if (least_squares_) return model::ContactT<double>::leastSquares();
  const double lambda = loadShare(w, std::min(1.0, (s - ratio_) / (1.0 - ratio_)));
  return model::ContactT<double>::loadShare(lambda, lambda);
}

void sampleAt(const model::Model& model, model::Data& data, double t, const Vec6& q, const Vec6& qd,
              const Vec6& qdd, const model::ContactT<double>& contact, TrajectorySample& x) {
  x.t = t;
  x.q = q;
  x.qd = qd;
  x.qdd = qdd;
  x.phase = contact.phase;
  x.load_share = contact.phase == model::Phase::kDoubleSupport ? contact.force_share : 0.0;
  x.moment_share = contact.phase == model::Phase::kDoubleSupport ? contact.moment_share : 0.0;
  x.tau = model::inverseDynamics(model, data, x.q, x.qd, x.qdd, contact);
  x.wrench_stance = data.wrench_stance;
  x.wrench_swing = data.wrench_swing;
  x.zmp_stance = data.zmp_stance;
  x.zmp_swing = data.zmp_swing;
  const int b = model::body::kBase, f = model::body::kSwingFoot;
  x.base = Eigen::Vector3d(data.p[b].x(), data.p[b].y(), data.theta[b]);
  x.base_rate = Eigen::Vector3d(data.v[b].x(), data.v[b].y(), data.omega[b]);
  x.swing = Eigen::Vector3d(data.swing_ref.x(), data.swing_ref.y(), data.theta[f]);
  x.swing_heel = data.swing_heel;
  x.swing_toe = data.swing_toe;
}

std::vector<TrajectorySample> sampleTrajectory(const model::Model& model,
                                               const spline::SplineTrajectory& traj,
                                               const Eigen::VectorXd& p, const Task& task,
                                               double single_support_ratio, double dt,
                                               const ContactSchedule& schedule) {
  const double kt = task.kt_s;
  const int steps = std::max(1, static_cast<int>(std::ceil(kt / dt - 1e-9)));
  std::vector<TrajectorySample> out(steps + 1);
  model::Data data(model);
  Eigen::Matrix<double, 4, 6> derivs;
  for (int i = 0; i <= steps; ++i) {
    const double t = std::min(kt, i * dt);
    const double s = t / kt;
    traj.evaluate(p, t, kt, 2, derivs);
    model::ContactT<double> contact = model::ContactT<double>::single();
    if (s > single_support_ratio) {
      if (schedule) {
        contact = schedule(s);
      } else {
        const double share = smoothLoadShare(s, single_support_ratio);
        contact = model::ContactT<double>::loadShare(share, share);
      }
    }
    sampleAt(model, data, t, derivs.row(0).transpose(), derivs.row(1).transpose(), derivs.row(2).transpose(),
             contact, out[i]);
  }
  return out;
}

void writeTrajectoryCsv(std::ostream& out, const model::Model& model,
                        const std::vector<TrajectorySample>& samples) {
  out << "t_s,phase,force_share,moment_share";
  for (const char* prefix : {"q_", "qd_", "qdd_", "tau_"})
    for (const std::string& name : model.joint_names) out << ',' << prefix << name;
  out << ",stance_fx_N,stance_fz_N,stance_my_Nm,swing_fx_N,swing_fz_N,swing_my_Nm"
         ",zmp_stance_x_m,zmp_swing_x_m,base_x_m,base_z_m,base_pitch_rad"
         ",swing_x_m,swing_z_m,swing_pitch_rad,swing_heel_z_m,swing_toe_z_m\n";
  out.precision(10);
  for (const TrajectorySample& x : samples) {
    const bool ds = x.phase == model::Phase::kDoubleSupport;
    out << x.t << ',' << (ds ? "double" : "single") << ',' << x.load_share << ','
        << x.moment_share;
    for (const Vec6* v : {&x.q, &x.qd, &x.qdd, &x.tau})
      for (int j = 0; j < 6; ++j) out << ',' << (*v)[j];
    out << ',' << x.wrench_stance.force.x() << ',' << x.wrench_stance.force.y() << ','
        << x.wrench_stance.moment << ',' << x.wrench_swing.force.x() << ','
        << x.wrench_swing.force.y() << ',' << x.wrench_swing.moment << ',' << x.zmp_stance << ','
        << (ds ? x.zmp_swing : 0.0) << ',' << x.base[0] << ',' << x.base[1] << ',' << x.base[2]
        << ',' << x.swing[0] << ',' << x.swing[1] << ',' << x.swing[2] << ',' << x.swing_heel.y()
        << ',' << x.swing_toe.y() << '\n';
  }
}

TrajectorySummary summarize(const model::Model& model, const Task& task,
                            const std::vector<TrajectorySample>& samples) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  TrajectorySummary r;
  r.min_normal_force = kInf;
  r.min_zmp_margin = kInf;
  r.min_swing_clearance = kInf;
  const model::Sole& sole = model.sole;
  const auto margin = [&](double zmp_rel) {
    return std::min(zmp_rel - sole.heel_x, sole.toe_x - zmp_rel);
  };
  for (const TrajectorySample& x : samples) {
    for (int j = 0; j < 6; ++j) {
      const model::JointLimits& l = model.limits[j];
      r.max_torque_ratio = std::max(r.max_torque_ratio, std::abs(x.tau[j]) / l.effort);
      r.max_velocity_ratio = std::max(r.max_velocity_ratio, std::abs(x.qd[j]) / l.velocity);
      r.max_position_excess =
          std::max({r.max_position_excess, l.lower - x.q[j], x.q[j] - l.upper});
    }
    const double fz = x.wrench_stance.force.y() + x.wrench_swing.force.y();
    const double fx = x.wrench_stance.force.x() + x.wrench_swing.force.x();
    r.max_friction_ratio = std::max(r.max_friction_ratio, fz > 0 ? std::abs(fx) / fz : kInf);
    if (x.phase == model::Phase::kSingleSupport) {
      r.min_normal_force = std::min(r.min_normal_force, x.wrench_stance.force.y());
      r.min_zmp_margin = std::min(r.min_zmp_margin, margin(x.zmp_stance));
      r.min_swing_clearance =
          std::min({r.min_swing_clearance, x.swing_heel.y(), x.swing_toe.y()});
    } else {
      // Each foot's centre of pressure where that foot carries load.
      if (x.wrench_stance.force.y() > 1e-3 * fz)
        r.min_zmp_margin = std::min(r.min_zmp_margin, margin(x.zmp_stance));
      if (x.wrench_swing.force.y() > 1e-3 * fz)
        r.min_zmp_margin = std::min(r.min_zmp_margin, margin(x.zmp_swing - x.swing[0]));
      r.min_normal_force = std::min(r.min_normal_force, fz);
      r.max_placement_error = std::max(
          r.max_placement_error, std::hypot(x.swing[0] - 0.5 * task.ks_m, x.swing[1]));
      r.max_front_pitch = std::max(r.max_front_pitch, std::abs(x.swing[2]));
    }
  }
  if (r.min_swing_clearance == kInf) r.min_swing_clearance = 0.0;
  return r;
}

double cyclicError(const model::Model& model, const spline::SplineTrajectory& traj,
                   const Eigen::VectorXd& p, double kt, int orders) {
  (void)kt;  // the conditions are the same in normalized and in real time
  const int n = traj.spline().size();
  spline::BasisRow start, end;
  traj.spline().basis(0.0, orders - 1, start);
  traj.spline().basis(1.0, orders - 1, end);
  double err = 0.0;
  for (int k = 0; k < orders; ++k) {
    for (int j = 0; j < 6; ++j) {
      const int sj = model.leg_swap[j];
      double at_end = 0.0, at_start = 0.0, terms = 0.0;
      for (int i = 0; i < end.count; ++i) {
        const double c = p[j * n + end.first + i];
        at_end += end.value[k][i] * c;
        terms += std::abs(end.value[k][i] * c);
      }
      for (int i = 0; i < start.count; ++i) {
        const double c = p[sj * n + start.first + i];
        at_start += start.value[k][i] * c;
        terms += std::abs(start.value[k][i] * c);
      }
      err = std::max(err, std::abs(at_end - at_start) / std::max(terms, 1e-300));
    }
  }
  return err;
}

}  // namespace gaitsweep::gait
