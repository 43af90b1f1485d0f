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

/// What the two texts of a sweep describe, as a database, a model file or a worker's Welcome
/// keeps them: the parsed config, the URDF text and the setup built from both. fromTexts() is
/// the one place where texts become a setup.
struct Definition {
  Config config;
  std::string urdf_text;
  std::unique_ptr<const Setup> setup;
};
/// Throws std::invalid_argument naming `source` (e.g. "the database's config") for a bad text.
Definition fromTexts(const std::string& config_text, const std::string& urdf_text, const std::string& source);

}  // namespace gaitsweep::config
