#pragma once
/// \file
/// The robot and spline objects a config describes, built once: the model from the URDF, the
/// spline trajectory and its cyclic subspace. Kept at one address (GaitProblem refers to it).

#include <memory>
#include <string>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::config {

struct Setup {
  model::Model model;
  spline::SplineTrajectory trajectory;
  spline::CyclicSubspace cyclic;
};

/// Loads [robot] urdf (or parses `urdf_text` when given, as a worker does with the text it
/// received) and builds the [spline] objects.
std::unique_ptr<const Setup> makeSetup(const Config& config, const std::string* urdf_text = nullptr);

}  // namespace gaitsweep::config
