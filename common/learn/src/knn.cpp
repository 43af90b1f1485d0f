#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {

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

void InputScaler::fit(const Eigen::MatrixXd& K) {
  mean = K.colwise().mean().transpose();
  for (int c = 0; c < 2; ++c) {
    const double var = (K.col(c).array() - mean[c]).square().mean();
    scale[c] = var > 0.0 ? std::sqrt(var) : 1.0;
  }
}

namespace {
constexpr int kMaxNeighbors = 64;
}

KnnLearner::KnnLearner(int neighbors, KnnWeights weights) : neighbors_(neighbors), weights_(weights) {
  if (neighbors < 1 || neighbors > kMaxNeighbors)
    throw std::invalid_argument("knn neighbors " + std::to_string(neighbors) + " must be in [1, " +
                                std::to_string(kMaxNeighbors) + "]");
}

std::string KnnLearner::name() const {
  return "knn(n=" + std::to_string(neighbors_) + ", " +
         (weights_ == KnnWeights::kUniform ? "uniform" : "distance") + ")";
}

void KnnLearner::fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  if (K.cols() != 2 || K.rows() != Z.rows())
    throw std::invalid_argument("knn: K is " + std::to_string(K.rows()) + " x " +
                                std::to_string(K.cols()) + ", Z is " + std::to_string(Z.rows()) +
                                " x " + std::to_string(Z.cols()) + "; need n x 2 and n x m");
  if (K.rows() < neighbors_)
    throw std::invalid_argument("knn: " + std::to_string(K.rows()) + " samples for " +
                                std::to_string(neighbors_) + " neighbors");
  scaler_.fit(K);
  K_.resize(K.rows(), 2);
  for (Eigen::Index i = 0; i < K.rows(); ++i)
    K_.row(i) = scaler_.apply(Eigen::Vector2d(K(i, 0), K(i, 1))).transpose();
  Z_ = Z;
}

void KnnLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  const Eigen::Vector2d x = scaler_.apply(k);
  // The n smallest (distance², index) pairs by insertion into a sorted array.
  std::array<std::pair<double, int>, kMaxNeighbors> best;
  int count = 0;
  for (int i = 0; i < static_cast<int>(K_.rows()); ++i) {
    const double d2 = (K_.row(i).transpose() - x).squaredNorm();
    const std::pair<double, int> item{d2, i};
    if (count == neighbors_ && !(item < best[count - 1])) continue;
    int pos = count < neighbors_ ? count++ : count - 1;
    while (pos > 0 && item < best[pos - 1]) {
      best[pos] = best[pos - 1];
      --pos;
    }
    best[pos] = item;
  }
  out.setZero();
  if (weights_ == KnnWeights::kUniform) {
    for (int j = 0; j < count; ++j) out += Z_.row(best[j].second).transpose();
    out /= count;
    return;
  }
  int exact = 0;
  for (int j = 0; j < count && best[j].first == 0.0; ++j) {
    out += Z_.row(best[j].second).transpose();
    ++exact;
  }
  if (exact > 0) {
    out /= exact;
    return;
  }
  double total = 0.0;
  for (int j = 0; j < count; ++j) {
    const double w = 1.0 / std::sqrt(best[j].first);
    out += w * Z_.row(best[j].second).transpose();
    total += w;
  }
  out /= total;
}

}  // namespace gaitsweep::learn
