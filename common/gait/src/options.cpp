#include "gaitsweep/gait/options.hpp"

#include <stdexcept>

namespace gaitsweep::gait {

Cost parseCost(const std::string& name) {
  if (name == "velocity") return Cost::kVelocity;
  if (name == "torque") return Cost::kTorque;
  throw std::invalid_argument("cost '" + name + "' is unknown; allowed: velocity, torque");
}

const char* costName(Cost cost) { return cost == Cost::kVelocity ? "velocity" : "torque"; }

Split parseSplit(const std::string& name) {
  if (name == "load_share") return Split::kLoadShare;
  if (name == "least_squares") return Split::kLeastSquares;
  throw std::invalid_argument("split '" + name + "' is unknown; allowed: load_share, least_squares");
}

const char* splitName(Split split) {
  return split == Split::kLoadShare ? "load_share" : "least_squares";
}

Hessian parseHessian(const std::string& name) {
  if (name == "limited-memory") return Hessian::kLimitedMemory;
  if (name == "finite-difference") return Hessian::kFiniteDifference;
  throw std::invalid_argument("hessian '" + name +
                              "' is unknown; allowed: limited-memory, finite-difference");
}

const char* hessianName(Hessian hessian) {
  return hessian == Hessian::kLimitedMemory ? "limited-memory" : "finite-difference";
}

LinearSolver parseLinearSolver(const std::string& name) {
  if (name == "condensed") return LinearSolver::kCondensed;
  if (name == "mumps") return LinearSolver::kMumps;
  throw std::invalid_argument("linear_solver '" + name + "' is unknown; allowed: condensed, mumps");
}

const char* linearSolverName(LinearSolver solver) {
  return solver == LinearSolver::kCondensed ? "condensed" : "mumps";
}

}  // namespace gaitsweep::gait
