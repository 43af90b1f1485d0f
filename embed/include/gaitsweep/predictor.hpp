#pragma once
/// \file
/// The embeddable predictor: everything a step planner includes to load a model file and
/// predict a gait (`find_package(gaitsweep)`, `target_link_libraries(app gaitsweep::predictor)`).
///
///     const gaitsweep::learn::Predictor model = gaitsweep::learn::Predictor::load("walk.model");
///     Eigen::VectorXd x(model.outputs()), p(model.pDim());
///     model.predict({0.6, 0.8}, x, p);  // no allocation
///
/// gaitsweep::polish (gaitsweep/polish/polish.hpp) makes a prediction dense-feasible.

#include "gaitsweep/learn/model_file.hpp"

namespace gaitsweep {

/// The version of the library, "major.minor.patch".
const char* version();

}  // namespace gaitsweep
