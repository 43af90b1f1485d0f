// Learners against scikit-learn reference values (tests/reference/sklearn_reference.json,
// made by tests/reference/make_sklearn_reference.py with Debian's python3-sklearn).

#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gaitsweep/learn/knn.hpp"
#include "gaitsweep/learn/tree.hpp"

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

TEST(Knn, TiesOnTheSweepGridGoToTheLowerIndexDespiteRounding) {
  // The paper's 22 x 11 grid: at every cell centre the four corners are equidistant (up to
  // the rounding of the standardized inputs), and n = 2 must take the two corners of lowest
  // index.
  const int nks = 22, nkt = 11;
  Eigen::MatrixXd K(nks * nkt, 2), Z(nks * nkt, 1);
  for (int i = 0; i < nks; ++i)
    for (int j = 0; j < nkt; ++j) {
      K.row(i * nkt + j) << 1.2 * i / (nks - 1), 0.5 + 0.58 * j / (nkt - 1);
      Z(i * nkt + j, 0) = i * nkt + j;
    }
  KnnLearner two(2, KnnWeights::kUniform);
  two.fit(K, Z);
  Eigen::VectorXd out(1);
  int wrong = 0, cells = 0;
  for (int i = 0; i + 1 < nks; ++i)
    for (int j = 0; j + 1 < nkt; ++j, ++cells) {
      two.predict(0.5 * (K.row(i * nkt + j) + K.row((i + 1) * nkt + j + 1)).transpose(), out);
      const double lowest_two = 0.5 * ((i * nkt + j) + (i * nkt + j + 1));  // the corners (i, j), (i, j+1)
      wrong += out[0] != lowest_two;
    }
  EXPECT_EQ(wrong, 0) << "of " << cells << " cell centres";
  EXPECT_EQ(cells, 210);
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

#include <random>

#include "gaitsweep/learn/gmm.hpp"
#include "gaitsweep/learn/gpr.hpp"
#include "gaitsweep/learn/poly.hpp"
#include "gaitsweep/learn/svr.hpp"

namespace gaitsweep::learn {
namespace {

void expectMatrixNear(const Eigen::MatrixXd& got, const Eigen::MatrixXd& expected, double rel, const std::string& what) {
  ASSERT_EQ(got.rows(), expected.rows()) << what;
  ASSERT_EQ(got.cols(), expected.cols()) << what;
  for (int i = 0; i < got.rows(); ++i)
    for (int j = 0; j < got.cols(); ++j)
      EXPECT_NEAR(got(i, j), expected(i, j), rel * std::max(1.0, std::abs(expected(i, j))))
          << what << " query " << i << " output " << j;
}

class PolyAgainstSklearn : public ::testing::TestWithParam<std::tuple<int, double>> {};

TEST_P(PolyAgainstSklearn, PredictionsMatch) {
  const auto [degree, alpha] = GetParam();
  const Reference& ref = reference();
  PolyLearner poly(degree, alpha);
  poly.fit(ref.K, ref.Z);
  char key[32];
  std::snprintf(key, sizeof key, "%d/%g", degree, alpha);
  expectMatrixNear(poly.predict(ref.Q), matrix(ref.json["poly"][key]), 1e-6, key);
}

INSTANTIATE_TEST_SUITE_P(AllDegrees, PolyAgainstSklearn,
                         ::testing::Combine(::testing::Range(1, 8), ::testing::Values(1e-6, 1e-2, 1.0)));

TEST(Poly, RecoversAnExactPolynomialAtHighDegreeWithoutPenalty) {
  // A degree-7 fit to a cubic on 30 points: badly conditioned normal equations, exact answer.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.2);
  Eigen::MatrixXd K(80, 2), Z(80, 1);
  for (int i = 0; i < K.rows(); ++i) {
    K.row(i) << u(rng), 0.5 + 0.5 * u(rng);
    const double a = K(i, 0), b = K(i, 1);
    Z(i, 0) = 1.0 + 2.0 * a - b + 0.5 * a * a * b - 3.0 * b * b * b;
  }
  PolyLearner poly(7, 0.0);
  poly.fit(K, Z);
  Eigen::VectorXd out(1);
  poly.predict(Eigen::Vector2d(0.37, 0.81), out);
  EXPECT_NEAR(out[0], 1.0 + 0.74 - 0.81 + 0.5 * 0.37 * 0.37 * 0.81 - 3.0 * 0.81 * 0.81 * 0.81, 1e-8);
  EXPECT_THROW(PolyLearner(0, 0.0), std::invalid_argument);
  EXPECT_THROW(PolyLearner(3, -1.0), std::invalid_argument);
}

struct SvrCase {
  const char* key;
  SvrOptions options;
};

void PrintTo(const SvrCase& c, std::ostream* os) { *os << c.key; }

SvrCase svrCase(const char* key, SvrType type, SvrKernel kernel, double C, double eps_or_nu) {
  SvrOptions o;
  o.type = type;
  o.kernel = kernel;
  o.C = C;
  (type == SvrType::kEpsilon ? o.epsilon : o.nu) = eps_or_nu;
  o.gamma = 0.5;
  o.degree = 3;
  o.coef0 = 1.0;
  o.tolerance = 1e-8;  // as the reference
  return {key, o};
}

class SvrAgainstSklearn : public ::testing::TestWithParam<SvrCase> {};

TEST_P(SvrAgainstSklearn, PredictionsMatch) {
  const SvrCase& c = GetParam();
  const Reference& ref = reference();
  SvrLearner svr(c.options);
  svr.fit(ref.K, ref.Z);
  EXPECT_GT(svr.supportVectors(), 0);
  // The same libsvm solver (Debian's 3.24, scikit-learn's vendored copy) on the same data, at
  // a tolerance where both reach the optimum; outputs whose dual is degenerate (over 1e6
  // iterations in scikit-learn: the optimum is flat and the solvers stop apart) are skipped.
  const Eigen::MatrixXd got = svr.predict(ref.Q), expected = matrix(ref.json["svr"][c.key]);
  int compared = 0;
  for (int j = 0; j < got.cols(); ++j) {
    if (ref.json["svr_iterations"][c.key][j].get<long long>() > 1000000) continue;
    ++compared;
    expectMatrixNear(got.col(j), expected.col(j), 1e-6, std::string(c.key) + " output " + std::to_string(j));
  }
  EXPECT_GE(compared, 2);
}

INSTANTIATE_TEST_SUITE_P(
    Kernels, SvrAgainstSklearn,
    ::testing::Values(svrCase("epssvr/rbf", SvrType::kEpsilon, SvrKernel::kRbf, 10.0, 0.05),
                      svrCase("epssvr/poly", SvrType::kEpsilon, SvrKernel::kPoly, 10.0, 0.05),
                      svrCase("nusvr/rbf", SvrType::kNu, SvrKernel::kRbf, 10.0, 0.473),
                      svrCase("nusvr/poly", SvrType::kNu, SvrKernel::kPoly, 0.1, 0.5)),
    [](const auto& info) {
      std::string s = info.param.key;
      std::replace(s.begin(), s.end(), '/', '_');
      return s;
    });

TEST(Svr, ThreadCountDoesNotChangeTheModel) {
  const Reference& ref = reference();
  SvrOptions o = svrCase("", SvrType::kNu, SvrKernel::kRbf, 10.0, 0.473).options;
  o.threads = 1;
  SvrLearner one(o);
  one.fit(ref.K, ref.Z);
  o.threads = 3;
  SvrLearner three(o);
  three.fit(ref.K, ref.Z);
  EXPECT_EQ(one.predict(ref.Q), three.predict(ref.Q));
}

class GprAgainstReference : public ::testing::TestWithParam<const char*> {};

TEST_P(GprAgainstReference, MeanVarianceAndLikelihoodMatch) {
  const Reference& ref = reference();
  const nlohmann::json& e = ref.json["gpr"][GetParam()];
  GprOptions o;
  o.correlation = correlationFromName(GetParam());
  o.nugget = e["nugget"].get<double>();
  o.theta0 = Eigen::Vector2d(e["theta"][0].get<double>(), e["theta"][1].get<double>());
  o.optimize = false;
  GprLearner gpr(o);
  gpr.fit(ref.K, ref.Z);
  expectMatrixNear(gpr.predict(ref.Q), matrix(e["mean"]), 1e-6, "mean");
  const Eigen::MatrixXd var = matrix(e["variance"]);
  for (int i = 0; i < ref.Q.rows(); ++i) {
    const Eigen::VectorXd v = gpr.variance(Eigen::Vector2d(ref.Q(i, 0), ref.Q(i, 1)));
    for (int j = 0; j < v.size(); ++j)
      EXPECT_NEAR(v[j], var(i, j), 1e-6 * std::max(1e-3, var(i, j))) << "variance " << i << " " << j;
  }
  EXPECT_NEAR(gpr.likelihood(), e["likelihood"].get<double>(), 1e-9 * std::abs(e["likelihood"].get<double>()));
}

INSTANTIATE_TEST_SUITE_P(Correlations, GprAgainstReference,
                         ::testing::Values("squared_exponential", "absolute_exponential", "cubic", "linear"));

TEST(Gpr, AgreesWithScikitLearnsGaussianProcessRegressor) {
  // Our GPR against scikit-learn's maintained GaussianProcessRegressor on the same data: the
  // squared exponential as an RBF kernel of length scale 1/sqrt(2 theta), the nugget as a white
  // kernel, the GLS constant trend as the limit of a constant kernel of variance 1e6 (the
  // residual difference, about 1e-9, is that limit).
  const Reference& ref = reference();
  GprOptions o;
  o.correlation = Correlation::kSquaredExponential;
  o.nugget = 1e-2;
  o.theta0 = Eigen::Vector2d(0.7, 1.3);
  o.optimize = false;
  GprLearner gpr(o);
  gpr.fit(ref.K, ref.Z);
  expectMatrixNear(gpr.predict(ref.Q), matrix(ref.json["gpr_sklearn_squared_exponential"]), 1e-7, "sklearn GPR");
}

TEST(Gpr, MaximumLikelihoodImprovesOnTheStartAndIsReproducible) {
  const Reference& ref = reference();
  GprOptions o;
  o.correlation = Correlation::kSquaredExponential;
  o.nugget = 1e-6;
  o.theta0 = Eigen::Vector2d(10.0, 10.0);
  o.optimize = false;
  GprLearner fixed(o);
  fixed.fit(ref.K, ref.Z);
  o.optimize = true;
  o.restarts = 2;
  GprLearner ml(o), again(o);
  ml.fit(ref.K, ref.Z);
  again.fit(ref.K, ref.Z);
  EXPECT_GT(ml.likelihood(), fixed.likelihood());
  EXPECT_EQ(ml.theta(), again.theta());
  EXPECT_GE(ml.theta().minCoeff(), o.theta_lower);
  EXPECT_LE(ml.theta().maxCoeff(), o.theta_upper);
  // The variance vanishes (up to the nugget) at a training point and grows away from the data.
  const Eigen::Vector2d at(ref.K(7, 0), ref.K(7, 1));
  EXPECT_LT(ml.variance(at).maxCoeff(), 1e-3 * ml.variance(Eigen::Vector2d(3.0, 3.0)).maxCoeff());
}

TEST(Gmm, RecoversThreeKnownClustersAndBicPicksThree) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Matrix<double, 3, 2> centre = (Eigen::Matrix<double, 3, 2>() << 0, 0, 6, 1, 2, 7).finished();
  const int per = 80;
  Eigen::MatrixXd X(3 * per, 2);
  std::vector<int> truth(3 * per);
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < per; ++i) {
      const double a = noise(rng), b = noise(rng);
      // Correlated, anisotropic clusters: only a full covariance fits them.
      X.row(c * per + i) << centre(c, 0) + 0.8 * a, centre(c, 1) + 0.5 * a + 0.4 * b;
      truth[c * per + i] = c;
    }
  GmmOptions o;
  o.seed = 3;
  const GaussianMixture g = fitBestGmm(X, 5, o);
  ASSERT_EQ(g.components(), 3);
  EXPECT_TRUE(g.converged());
  const std::vector<int> label = g.labels(X);
  // Labels are a permutation of the truth: map each true cluster to its majority label.
  int agree = 0;
  for (int c = 0; c < 3; ++c) {
    std::vector<int> count(3, 0);
    for (int i = 0; i < per; ++i) ++count[label[c * per + i]];
    agree += *std::max_element(count.begin(), count.end());
  }
  EXPECT_GE(agree, 3 * per - 3);
  for (int c = 0; c < 3; ++c) {
    Eigen::Index nearest = 0;
    (g.means().rowwise() - centre.row(c)).rowwise().squaredNorm().minCoeff(&nearest);
    EXPECT_LT((g.means().row(nearest) - centre.row(c)).norm(), 0.3);
    EXPECT_NEAR(g.weights()[nearest], 1.0 / 3.0, 0.02);
  }
  o.components = 3;
  EXPECT_THROW(GaussianMixture().fit(X.topRows(2), o), std::invalid_argument);
}

class LearnerStateRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(LearnerStateRoundTrip, RestoredLearnerPredictsTheSameBits) {
  const Reference& ref = reference();
  LearnerSpec spec;
  spec.kind = GetParam();
  spec.C = 10.0;
  spec.restarts = 1;
  const std::unique_ptr<Learner> a = makeLearner(spec);
  a->fit(ref.K, ref.Z);
  const std::unique_ptr<Learner> b = restoreLearner(a->state());
  EXPECT_EQ(a->predict(ref.Q), b->predict(ref.Q)) << describe(spec);
  EXPECT_EQ(a->name(), b->name());
  // A state with a missing array or a wrong shape is refused by name.
  LearnerState broken = a->state();
  broken.arrays.erase(broken.arrays.begin());
  EXPECT_THROW(restoreLearner(broken), std::runtime_error);
}

INSTANTIATE_TEST_SUITE_P(AllKinds, LearnerStateRoundTrip,
                         ::testing::Values("knn", "tree", "poly", "epssvr", "nusvr", "gpr"));

TEST(LearnerSpec, ValidationNamesTheField) {
  LearnerSpec s;
  s.kind = "forest";
  EXPECT_THROW(makeLearner(s), std::invalid_argument);
  s.kind = "nusvr";
  s.nu = 1.5;
  try {
    validate(s);
    FAIL() << "nu = 1.5 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nu = 1.5"), std::string::npos) << e.what();
  }
  s = LearnerSpec{};
  s.kind = "gpr";
  s.correlation = "matern";
  EXPECT_THROW(validate(s), std::invalid_argument);
  EXPECT_EQ(describe(LearnerSpec{}), "knn neighbors=5 weights=distance");
}

}  // namespace
}  // namespace gaitsweep::learn
