// Learners against scikit-learn reference values (tests/reference/sklearn_reference.json,
// made by tests/reference/make_sklearn_reference.py with Debian's python3-sklearn).

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {
namespace {

struct Reference {
  Eigen::MatrixXd K, Z, Q;
  nlohmann::json json;
};

Eigen::MatrixXd matrix(const nlohmann::json& rows) {
  Eigen::MatrixXd m(rows.size(), rows[0].size());
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].size(); ++j) m(i, j) = rows[i][j].get<double>();
  return m;
}

const Reference& reference() {
  static const Reference r = [] {
    Reference ref;
    std::ifstream in(std::string(GAITSWEEP_SOURCE_DIR) + "/tests/reference/sklearn_reference.json");
    ref.json = nlohmann::json::parse(in);
    ref.K = matrix(ref.json["K"]);
    ref.Z = matrix(ref.json["Z"]);
    ref.Q = matrix(ref.json["queries"]);
    return ref;
  }();
  return r;
}

constexpr int kJittered = 12;  // the first queries; the last three are exact grid hits

class KnnAgainstSklearn : public ::testing::TestWithParam<std::tuple<int, KnnWeights>> {};

TEST_P(KnnAgainstSklearn, PredictionsMatch) {
  const auto [n, weights] = GetParam();
  const Reference& ref = reference();
  KnnLearner knn(n, weights);
  knn.fit(ref.K, ref.Z);
  const char* w = weights == KnnWeights::kUniform ? "uniform" : "distance";
  const Eigen::MatrixXd expected = matrix(ref.json["knn"][w][std::to_string(n)]);
  const Eigen::MatrixXd got = knn.predict(ref.Q);
  // Exact hits tie in distance on a grid; scikit-learn's order among ties is its own, so
  // uniform weights are compared off the grid only (distance weights return the hit itself).
  const int rows = weights == KnnWeights::kUniform ? kJittered : static_cast<int>(ref.Q.rows());
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < got.cols(); ++j)
      EXPECT_NEAR(got(i, j), expected(i, j), 1e-6 * std::max(1.0, std::abs(expected(i, j))))
          << w << " n=" << n << " query " << i << " output " << j;
}

INSTANTIATE_TEST_SUITE_P(AllSettings, KnnAgainstSklearn,
                         ::testing::Combine(::testing::Range(1, 8),
                                            ::testing::Values(KnnWeights::kUniform, KnnWeights::kDistance)));

TEST(Knn, ExactHitReturnsThatSampleAndTiesBreakByIndex) {
  Eigen::MatrixXd K(4, 2), Z(4, 1);
  K << 0, 0, 1, 0, 0, 1, 1, 1;
  Z << 10, 20, 30, 40;
  KnnLearner distance(3, KnnWeights::kDistance);
  distance.fit(K, Z);
  Eigen::VectorXd out(1);
  distance.predict(Eigen::Vector2d(1, 0), out);
  EXPECT_DOUBLE_EQ(out[0], 20.0);
  // The centre is equidistant from all four: the two of lowest index win.
  KnnLearner uniform(2, KnnWeights::kUniform);
  uniform.fit(K, Z);
  uniform.predict(Eigen::Vector2d(0.5, 0.5), out);
  EXPECT_DOUBLE_EQ(out[0], 15.0);
}

TEST(Knn, RejectsBadSizes) {
  EXPECT_THROW(KnnLearner(0, KnnWeights::kUniform), std::invalid_argument);
  KnnLearner knn(3, KnnWeights::kUniform);
  EXPECT_THROW(knn.fit(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(2, 1)), std::invalid_argument);
  EXPECT_THROW(knn.fit(Eigen::MatrixXd::Zero(5, 3), Eigen::MatrixXd::Zero(5, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace gaitsweep::learn

namespace gaitsweep::learn {
namespace {

class TreeAgainstSklearn : public ::testing::TestWithParam<int> {};

TEST_P(TreeAgainstSklearn, PredictionsDepthAndLeavesMatch) {
  const Reference& ref = reference();
  const int depth = GetParam();
  TreeLearner tree(depth);
  const Eigen::MatrixXd K = matrix(ref.json["tree_K"]);
  tree.fit(K, matrix(ref.json["tree_Z"]));
  const nlohmann::json& e = ref.json["tree"][std::to_string(depth)];
  EXPECT_EQ(tree.depth(), e["depth"].get<int>());
  EXPECT_EQ(tree.leaves(), e["leaves"].get<int>());
  const auto compare = [](const Eigen::MatrixXd& got, const Eigen::MatrixXd& expected, const char* what) {
    for (int i = 0; i < got.rows(); ++i)
      for (int j = 0; j < got.cols(); ++j)
        EXPECT_NEAR(got(i, j), expected(i, j), 1e-9 * std::max(1.0, std::abs(expected(i, j))))
            << what << " " << i << " output " << j;
  };
  // The same partition of the training set at every depth.
  compare(tree.predict(K), matrix(e["train_predictions"]), "training point");
  // Off the training points, by design only while no node ties: deeper nodes with two or
  // three samples can split the same samples equally well on either k_s or k_t, and
  // scikit-learn then takes the feature its per-node random order visits first; we take k_s.
  if (depth >= 1 && depth <= 5) compare(tree.predict(ref.Q), matrix(e["predictions"]), "query");
}

INSTANTIATE_TEST_SUITE_P(Depths, TreeAgainstSklearn, ::testing::Values(3, 4, 5, 6, 7, 0));

TEST(Tree, UnlimitedDepthInterpolatesTheTrainingSet) {
  const Reference& ref = reference();
  TreeLearner tree(0);
  const Eigen::MatrixXd K = matrix(ref.json["tree_K"]), Z = matrix(ref.json["tree_Z"]);
  tree.fit(K, Z);
  EXPECT_LT((tree.predict(K) - Z).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(tree.leaves(), K.rows());
  EXPECT_THROW(TreeLearner(-1), std::invalid_argument);
}

}  // namespace
}  // namespace gaitsweep::learn
