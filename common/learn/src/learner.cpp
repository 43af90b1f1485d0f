#include "gaitsweep/learn/learner.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>


namespace gaitsweep::learn {

namespace {
std::string shape(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + " x " + std::to_string(c); }
}  // namespace

const Eigen::MatrixXd& LearnerState::array(const std::string& name, Eigen::Index rows, Eigen::Index cols) const {
  const auto it = arrays.find(name);
  if (it == arrays.end()) throw std::runtime_error(kind + ": the array '" + name + "' is missing");
  const Eigen::MatrixXd& a = it->second;
  if ((rows >= 0 && a.rows() != rows) || (cols >= 0 && a.cols() != cols))
    throw std::runtime_error(kind + ": the array '" + name + "' is " + shape(a.rows(), a.cols()) + ", expected " +
                             (rows >= 0 ? std::to_string(rows) : std::string("any")) + " x " +
                             (cols >= 0 ? std::to_string(cols) : std::string("any")));
  if (!a.allFinite()) throw std::runtime_error(kind + ": the array '" + name + "' holds a non-finite value");
  return a;
}

double LearnerState::scalar(const std::string& name) const {
  const auto it = scalars.find(name);
  if (it == scalars.end()) throw std::runtime_error(kind + ": the parameter '" + name + "' is missing");
  return it->second;
}

Eigen::MatrixXd Learner::predict(const Eigen::MatrixXd& K) const {
  if (K.cols() != 2) throw std::invalid_argument("task points need 2 columns (ks, kt)");
  Eigen::MatrixXd out(K.rows(), outputs());
  Eigen::VectorXd row(outputs());
  for (Eigen::Index i = 0; i < K.rows(); ++i) {
    predict(Eigen::Vector2d(K(i, 0), K(i, 1)), row);
    out.row(i) = row.transpose();
  }
  return out;
}

void Standardizer::fit(const Eigen::MatrixXd& X) {
  mean = X.colwise().mean().transpose();
  scale.resize(X.cols());
  for (Eigen::Index c = 0; c < X.cols(); ++c) {
    const double var = (X.col(c).array() - mean[c]).square().mean();
    scale[c] = var > 0.0 ? std::sqrt(var) : 1.0;
  }
}

void InputScaler::fit(const Eigen::MatrixXd& K) {
  Standardizer s;
  s.fit(K);
  mean = s.mean.head<2>();
  scale = s.scale.head<2>();
}

void InputScaler::store(LearnerState& s) const {
  s.arrays["input_mean"] = mean;
  s.arrays["input_scale"] = scale;
}

void InputScaler::load(const LearnerState& s) {
  mean = s.array("input_mean", 2, 1);
  scale = s.array("input_scale", 2, 1);
  if ((scale.array() <= 0.0).any()) throw std::runtime_error(s.kind + ": an input scale is not positive");
}

void checkFitShapes(const char* learner, const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z, int min_samples) {
  if (K.cols() != 2 || K.rows() != Z.rows() || Z.cols() < 1)
    throw std::invalid_argument(std::string(learner) + ": K is " + shape(K.rows(), K.cols()) + ", Z is " +
                                shape(Z.rows(), Z.cols()) + "; need n x 2 and n x m");
  if (K.rows() < min_samples)
    throw std::invalid_argument(std::string(learner) + ": " + std::to_string(K.rows()) + " samples, needs at least " +
                                std::to_string(min_samples));
  if (!K.allFinite() || !Z.allFinite())
    throw std::invalid_argument(std::string(learner) + ": the training data hold a non-finite value");
}

}  // namespace gaitsweep::learn
