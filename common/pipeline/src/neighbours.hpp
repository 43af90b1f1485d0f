#pragma once
// The neighbour graph of task points that curation and neighbour seeding share (internal to
// the pipeline library).

#include <algorithm>
#include <numeric>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::pipeline {

/// Disjoint sets of points (union–find with path halving): the connected components of a
/// neighbour graph.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(static_cast<std::size_t>(n)) { std::iota(parent.begin(), parent.end(), 0); }
  int root(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  /// Joins the sets of a and b; false when they were one already.
  bool join(int a, int b) {
    a = root(a), b = root(b);
    if (a == b) return false;
    parent[a] = b;
    return true;
  }
};

/// Every point's nearest neighbours in standardized k (continuity, branches and seeding share them).
/// On a grid much finer along one axis than the other (22 × 3 on the paper's range), a
/// point's nearest neighbours all lie on its own line and the lines are islands, which the
/// branches must not take for branches: `linked` adds the shortest edges that join the
/// islands (a minimum spanning tree over them, by Prim's algorithm), and the branches and the
/// main branch's growth use it.
struct Neighbours {
  learn::InputScaler scaler;
  Eigen::MatrixXd K;
  std::vector<std::vector<int>> of;
  std::vector<std::vector<int>> linked;  //!< `of`, and the joining edges at both ends
  int count = 0;
  double distance(int i, int j) const {
    return std::max(1e-12, (scaler.apply(K.row(i).transpose()) - scaler.apply(K.row(j).transpose())).norm());
  }
};

/// The `wanted` nearest neighbours of every row of K (and the joining edges, `linked`), in k
/// standardized (scaler null: fitted to K) or scaled by `scaler`.
Neighbours nearestNeighbours(const Eigen::MatrixXd& K, int wanted, const learn::InputScaler* scaler = nullptr);

}  // namespace gaitsweep::pipeline
