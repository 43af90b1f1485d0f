#include "gaitsweep/gait/nominal_scan.hpp"

#include <cmath>
#include <stdexcept>

namespace gaitsweep::gait {

std::vector<ScanRow> scanNominal(const model::Model& model, const spline::SplineTrajectory& traj,
                                 const spline::CyclicSubspace& cyclic,
                                 const std::vector<double>& ks, const std::vector<double>& kt,
                                 double single_support_ratio, const StartOptions& options,
                                 double dt,
                                 const std::function<void(int, int)>& progress) {
  std::vector<ScanRow> rows;
  const int total = static_cast<int>(ks.size() * kt.size());
  for (const double s : ks) {
    for (const double t : kt) {
      ScanRow row;
      row.task = {s, t};
      try {
        const Eigen::VectorXd z = fitNominalStep(model, traj, cyclic, row.task, single_support_ratio, options);
        const Eigen::VectorXd p = cyclic.toP(z);
        const std::vector<TrajectorySample> samples =
            sampleTrajectory(model, traj, p, row.task, single_support_ratio, dt);
        double sq = 0.0;
        for (const TrajectorySample& x : samples) {
          const Vec6 q = nominalJointAngles(model, row.task, single_support_ratio, options, x.t / t);
          sq += (x.q - q).squaredNorm();
        }
        row.fit_rms = std::sqrt(sq / (6.0 * samples.size()));
        row.cyclic_error = cyclicError(model, traj, p, t, cyclic.orders());
        row.summary = summarize(model, row.task, samples);
        row.ok = true;
      } catch (const std::invalid_argument& e) {
        row.error = e.what();
      }
      rows.push_back(row);
      if (progress) progress(static_cast<int>(rows.size()), total);
    }
  }
  return rows;
}

}  // namespace gaitsweep::gait
