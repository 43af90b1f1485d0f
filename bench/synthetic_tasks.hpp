#pragma once
// The learners' synthetic training set of the benchmarks: 20 x 11 task points over the
// paper's range (220, the paper's grid after an 11-fold split) and 178 smooth outputs of
// mixed frequency (z of 174 plus 4 load-share parameters).

#include <cmath>

#include <Eigen/Core>

namespace gaitsweep::bench {

inline void syntheticTasks(Eigen::MatrixXd& K, Eigen::MatrixXd& Z) {
  K.resize(220, 2);
  Z.resize(220, 178);
  for (int i = 0; i < 220; ++i) {
    K.row(i) << 1.2 * (i / 11) / 19.0, 0.5 + 0.58 * (i % 11) / 10.0;
    for (int j = 0; j < 178; ++j)
      Z(i, j) = std::sin(0.05 * j + 2.0 * K(i, 0)) * K(i, 1) + 0.1 * std::cos(0.3 * j * K(i, 1)) + 0.01 * j;
  }
}

}  // namespace gaitsweep::bench
