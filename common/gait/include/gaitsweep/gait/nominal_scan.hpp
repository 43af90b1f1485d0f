#pragma once
/// \file
/// The nominal scan: for every task point of a grid, the nominal step fitted in the cyclic
/// subspace, sampled with inverse dynamics and summarized. It shows, before any
/// optimization, where the kinematic seed already respects the robot's limits and where the
/// optimizer has work to do.

#include <functional>
#include <string>
#include <vector>

#include "gaitsweep/gait/nominal.hpp"
#include "gaitsweep/gait/trajectory.hpp"

namespace gaitsweep::gait {

struct ScanRow {
  Task task;
  bool ok = false;           //!< false when the nominal step could not be built
  std::string error;         //!< why not
  double fit_rms = 0.0;      //!< rad, spline fit residual against the nominal angles
  double cyclic_error = 0.0; //!< max |q⁽ᵏ⁾(k_t) − S q⁽ᵏ⁾(0)|, k < cyclic orders
  TrajectorySummary summary;
};

/// Scans the grid `ks × kt` (row-major in ks). `progress(done, total)` is called after each
/// point when given. `dt` is the sampling step of the dense evaluation, s.
std::vector<ScanRow> scanNominal(const model::Model& model, const spline::SplineTrajectory& traj,
                                 const spline::CyclicSubspace& cyclic,
                                 const std::vector<double>& ks, const std::vector<double>& kt,
                                 double single_support_ratio, const StartOptions& options,
                                 double dt,
                                 const std::function<void(int, int)>& progress = {});

}  // namespace gaitsweep::gait
