#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "gaitsweep/learn/tree.hpp"

namespace gaitsweep::learn {

TreeLearner::TreeLearner(int max_depth) : max_depth_(max_depth) {
  if (max_depth < 0)
    throw std::invalid_argument("tree max_depth " + std::to_string(max_depth) +
                                " must be >= 0 (0: unlimited)");
}

std::string TreeLearner::name() const {
  return "tree(max_depth=" + (max_depth_ == 0 ? std::string("none") : std::to_string(max_depth_)) + ")";
}

int TreeLearner::leaves() const {
  return static_cast<int>(std::count_if(nodes_.begin(), nodes_.end(), [](const Node& n) { return n.feature < 0; }));
}

void TreeLearner::fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  checkFitShapes("tree", K, Z, 1);
  nodes_.clear();
  leaf_values_.clear();
  depth_ = 0;
  std::vector<int> idx(K.rows());
  std::iota(idx.begin(), idx.end(), 0);
  // Inputs in single precision, as scikit-learn's trees hold them, so that thresholds and
  // comparisons land where its thresholds do.
  const Eigen::MatrixXd Kf = K.cast<float>().cast<double>();
  build(idx, 0, static_cast<int>(idx.size()), 0, Kf, Z);
  values_.resize(static_cast<Eigen::Index>(leaf_values_.size()), Z.cols());
  for (std::size_t i = 0; i < leaf_values_.size(); ++i) values_.row(i) = leaf_values_[i].transpose();
  leaf_values_.clear();
}

int TreeLearner::build(std::vector<int>& idx, int begin, int end, int depth, const Eigen::MatrixXd& K,
                       const Eigen::MatrixXd& Z) {
  depth_ = std::max(depth_, depth);
  const int n = end - begin, m = static_cast<int>(Z.cols());
  const int self = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m);
  double sumsq = 0.0;  // for the purity test
  for (int i = begin; i < end; ++i) {
    sum += Z.row(idx[i]).transpose();
    sumsq += Z.row(idx[i]).squaredNorm();
  }
  const double impurity = sumsq - sum.squaredNorm() / n;  // total squared deviation
  const auto makeLeaf = [&] {
    nodes_[self].value = static_cast<int>(leaf_values_.size());
    leaf_values_.push_back(sum / n);
    return self;
  };
  if (n < 2 || (max_depth_ > 0 && depth >= max_depth_) || impurity <= 1e-12 * std::max(1.0, sumsq))
    return makeLeaf();

  // Maximize scikit-learn's proxy of the impurity improvement, Σ_j (L_j² / n_l + R_j² / n_r)
  // with R = total − L (the same arithmetic, so that near-ties resolve alike).
  double best = -std::numeric_limits<double>::infinity();
  int best_feature = -1;
  double best_threshold = 0.0;
  std::vector<int> order(idx.begin() + begin, idx.begin() + end);
  for (int f = 0; f < 2; ++f) {
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return K(a, f) < K(b, f); });
    Eigen::VectorXd left_sum = Eigen::VectorXd::Zero(m);
    for (int i = 0; i + 1 < n; ++i) {
      left_sum += Z.row(order[i]).transpose();
      const double a = K(order[i], f), b = K(order[i + 1], f);
      if (!(b > a)) continue;  // only between distinct values
      const double nl = i + 1, nr = n - nl;
      double proxy = 0.0;
      for (int j = 0; j < m; ++j) {
        const double r = sum[j] - left_sum[j];
        proxy += left_sum[j] * left_sum[j] / nl + r * r / nr;
      }
      if (proxy > best) {
        best = proxy;
        best_feature = f;
        best_threshold = a / 2.0 + b / 2.0;
        if (best_threshold == b) best_threshold = a;  // scikit-learn's guard against rounding up
      }
    }
  }
  if (best_feature < 0) return makeLeaf();
  const auto mid = std::stable_partition(idx.begin() + begin, idx.begin() + end,
                                         [&](int i) { return K(i, best_feature) <= best_threshold; });
  const int split = static_cast<int>(mid - idx.begin());
  nodes_[self].feature = best_feature;
  nodes_[self].threshold = best_threshold;
  const int left = build(idx, begin, split, depth + 1, K, Z);
  const int right = build(idx, split, end, depth + 1, K, Z);
  nodes_[self].left = left;
  nodes_[self].right = right;
  return self;
}

void TreeLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  int node = 0;
  while (nodes_[node].feature >= 0)
    node = static_cast<double>(static_cast<float>(k[nodes_[node].feature])) <= nodes_[node].threshold
               ? nodes_[node].left
               : nodes_[node].right;
  out = values_.row(nodes_[node].value).transpose();
}

LearnerState TreeLearner::state() const {
  LearnerState s;
  s.kind = "tree";
  s.scalars["max_depth"] = max_depth_;
  s.scalars["depth"] = depth_;
  Eigen::MatrixXd nodes(static_cast<Eigen::Index>(nodes_.size()), 5);
  for (std::size_t i = 0; i < nodes_.size(); ++i)
    nodes.row(static_cast<Eigen::Index>(i)) << nodes_[i].feature, nodes_[i].threshold, nodes_[i].left,
        nodes_[i].right, nodes_[i].value;
  s.arrays["nodes"] = nodes;
  s.arrays["values"] = values_;
  return s;
}

void TreeLearner::restore(const LearnerState& s) {
  max_depth_ = static_cast<int>(s.scalar("max_depth"));
  depth_ = static_cast<int>(s.scalar("depth"));
  const Eigen::MatrixXd& nodes = s.array("nodes", -1, 5);
  values_ = s.array("values");
  const Eigen::Index n = nodes.rows();
  if (n < 1) throw std::runtime_error("tree: no nodes");
  nodes_.assign(static_cast<std::size_t>(n), Node{});
  for (Eigen::Index i = 0; i < n; ++i) {
    Node& node = nodes_[static_cast<std::size_t>(i)];
    node.feature = static_cast<int>(nodes(i, 0));
    node.threshold = nodes(i, 1);
    node.left = static_cast<int>(nodes(i, 2));
    node.right = static_cast<int>(nodes(i, 3));
    node.value = static_cast<int>(nodes(i, 4));
    // Children must come after their parent, so that a corrupt file cannot make predict() loop.
    const bool ok = node.feature < 0 ? (node.value >= 0 && node.value < values_.rows())
                                     : (node.feature <= 1 && node.left > i && node.left < n && node.right > i &&
                                        node.right < n);
    if (!ok) throw std::runtime_error("tree: node " + std::to_string(i) + " is inconsistent");
  }
}

}  // namespace gaitsweep::learn
