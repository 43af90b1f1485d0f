#pragma once
/// \file
/// What a person looks at after `gaitsweep walk`: the plot of the planned ZMP against the
/// simulated centre of pressure and of the planned against the simulated joint angles (the
/// paper's Fig. 7), and an animation of the planned and the simulated robot side by side.

#include <string>

#include "gaitsweep/model/model.hpp"
#include "gaitsweep/plan/walk.hpp"
#include "gaitsweep/sim/rollout.hpp"

namespace gaitsweep::figures {

/// PNG. Needs the rollout's log (RolloutRequest::log). Throws std::invalid_argument naming the
/// file when it cannot be written or the log is empty.
void writeWalkPlot(const std::string& path, const model::Model& model, const plan::WalkPlan& plan,
                   const sim::RolloutResult& rollout);

/// SVG animated with SMIL (any browser plays it, looping): two panels, the plan on the left
/// and Simbody on the right, each a stick figure with its feet, the ground, the footholds, the
/// planned ZMP (red) and the simulated centre of pressure (blue), the camera following the
/// planned base; 25 frames per second of walk time. Same errors as writeWalkPlot.
void writeWalkAnimation(const std::string& path, const model::Model& model, const plan::WalkPlan& plan,
                        const sim::RolloutResult& rollout);

}  // namespace gaitsweep::figures
