#pragma once
/// \file
/// Walking a gait of a sweep in Simbody: the optimal gait the database holds at a grid point,
/// or a model's prediction anywhere, planned with the sweep's own problem (its phases and
/// contact split) and rolled out with the [rollout] settings. `gaitsweep rollout` and the
/// workers' ROLLOUT tasks both end here.

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/sim/rollout.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {

/// A gait to walk and where it came from.
struct GaitToWalk {
  std::string source = "optimal";  //!< "optimal" (a stored result) or "predicted" (a model)
  std::string learner, spec;       //!< predicted: the model's learner and setting
  double ks = 0.0, kt = 0.0;
  std::optional<std::int64_t> point_id;  //!< the grid point (none off the grid)
  Eigen::VectorXd p, w;                  //!< spline and load-share parameters
  std::string note;                      //!< e.g. that a prediction extrapolates
};

/// The database's best result at the grid point (ks, kt) (each within 1e-9 of the point's).
/// Throws std::invalid_argument naming the nearest grid point when (ks, kt) is none, or
/// saying that the point has no converged result.
GaitToWalk optimalGait(const store::Store& db, double ks, double kt);

/// A model's gait at (ks, kt); `strict` refuses a point outside the trained range (throws
/// std::invalid_argument), otherwise `note` says that it extrapolates.
GaitToWalk predictedGait(const learn::Predictor& predictor, double ks, double kt, bool strict);

/// Plans the gait with the sweep's problem (`definition`, `cost`) and walks it.
sim::RolloutResult walkGait(const config::Definition& definition, gait::Cost cost, const GaitToWalk& gait,
                            const sim::RolloutOptions& options, bool log = false);

}  // namespace gaitsweep::pipeline
