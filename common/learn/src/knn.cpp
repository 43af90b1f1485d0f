#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "gaitsweep/learn/knn.hpp"

namespace gaitsweep::learn {

namespace {
constexpr int kMaxNeighbors = 64;

/// Squared distances within 1e-9 of each other (relative, as rounding of the standardized
/// inputs leaves them) are a tie, and a tie goes to the lower training index.
bool closer(const std::pair<double, int>& a, const std::pair<double, int>& b) {
  const double tol = 1e-9 * std::max(a.first, b.first) + 1e-300;
  if (a.first < b.first - tol) return true;
  if (b.first < a.first - tol) return false;
  return a.second < b.second;
}

/// A squared distance that rounding cannot tell from an exact hit.
bool exactHit(double d2) { return d2 <= 1e-24; }
}  // namespace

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
  checkFitShapes("knn", K, Z, neighbors_);
  scaler_.fit(K);
  K_.resize(K.rows(), 2);
  for (Eigen::Index i = 0; i < K.rows(); ++i)
    K_.row(i) = scaler_.apply(Eigen::Vector2d(K(i, 0), K(i, 1))).transpose();
  Z_ = Z;
}

void KnnLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  const Eigen::Vector2d x = scaler_.apply(k);
  // The n smallest (distance², index) pairs by insertion into a sorted array; the distances
  // a chunk at a time, vectorized over the columns of K, into a stack buffer.
  std::array<std::pair<double, int>, kMaxNeighbors> best;
  int count = 0;
  constexpr int kChunk = 64;
  std::array<double, kChunk> d2;
  const int n = static_cast<int>(K_.rows());
  for (int begin = 0; begin < n; begin += kChunk) {
    const int len = std::min(kChunk, n - begin);
    Eigen::Map<Eigen::ArrayXd>(d2.data(), len) = (K_.col(0).segment(begin, len).array() - x[0]).square() +
                                                 (K_.col(1).segment(begin, len).array() - x[1]).square();
    for (int j = 0; j < len; ++j) {
      const std::pair<double, int> item{d2[static_cast<std::size_t>(j)], begin + j};
      if (count == neighbors_ && !closer(item, best[count - 1])) continue;
      int pos = count < neighbors_ ? count++ : count - 1;
      while (pos > 0 && closer(item, best[pos - 1])) {
        best[pos] = best[pos - 1];
        --pos;
      }
      best[pos] = item;
    }
  }
  out.setZero();
  if (weights_ == KnnWeights::kUniform) {
    for (int j = 0; j < count; ++j) out += Z_.row(best[j].second).transpose();
    out /= count;
    return;
  }
  int exact = 0;
  for (int j = 0; j < count && exactHit(best[j].first); ++j) {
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

LearnerState KnnLearner::state() const {
  LearnerState s;
  s.kind = "knn";
  s.scalars["neighbors"] = neighbors_;
  s.scalars["distance_weights"] = weights_ == KnnWeights::kDistance ? 1.0 : 0.0;
  scaler_.store(s);
  s.arrays["K"] = K_;
  s.arrays["Z"] = Z_;
  return s;
}

void KnnLearner::restore(const LearnerState& s) {
  const double n = s.scalar("neighbors");
  if (!(n >= 1 && n <= kMaxNeighbors)) throw std::runtime_error("knn: neighbors " + std::to_string(n) + " out of range");
  neighbors_ = static_cast<int>(n);
  weights_ = s.scalar("distance_weights") != 0.0 ? KnnWeights::kDistance : KnnWeights::kUniform;
  scaler_.load(s);
  K_ = s.array("K", -1, 2);
  Z_ = s.array("Z", K_.rows(), -1);
  if (K_.rows() < neighbors_) throw std::runtime_error("knn: fewer samples than neighbors");
}

}  // namespace gaitsweep::learn
