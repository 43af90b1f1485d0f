#include "gaitsweep/learn/learner.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "gaitsweep/learn/gpr.hpp"
#include "gaitsweep/learn/knn.hpp"
#include "gaitsweep/learn/poly.hpp"
#include "gaitsweep/learn/svr.hpp"
#include "gaitsweep/learn/tree.hpp"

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

const std::vector<std::string>& learnerKinds() {
  static const std::vector<std::string> kinds{"knn", "tree", "poly", "epssvr", "nusvr", "gpr"};
  return kinds;
}

std::string describe(const LearnerSpec& s) {
  std::ostringstream o;
  o.precision(6);
  o << s.kind;
  if (s.kind == "knn") o << " neighbors=" << s.neighbors << " weights=" << s.weights;
  if (s.kind == "tree") o << " max_depth=" << (s.max_depth == 0 ? std::string("none") : std::to_string(s.max_depth));
  if (s.kind == "poly") o << " degree=" << s.degree << " alpha=" << s.alpha;
  if (s.kind == "epssvr" || s.kind == "nusvr") {
    o << " kernel=" << s.kernel << " C=" << s.C << (s.kind == "epssvr" ? " epsilon=" : " nu=")
      << (s.kind == "epssvr" ? s.epsilon : s.nu) << " gamma=" << s.gamma;
    if (s.kernel == "poly") o << " kernel_degree=" << s.kernel_degree << " coef0=" << s.coef0;
  }
  if (s.kind == "gpr") {
    o << " correlation=" << s.correlation << " nugget=" << s.nugget;
    if (s.optimize_theta)
      o << " theta=ml[" << s.theta_lower << "," << s.theta_upper << "] restarts=" << s.restarts << " seed=" << s.seed;
    else
      o << " theta=" << s.theta0 << "," << (s.theta0_kt > 0.0 ? s.theta0_kt : s.theta0);
  }
  return o.str();
}

void validate(const LearnerSpec& s) {
  const auto fail = [&](const std::string& field, const std::string& value, const std::string& allowed) {
    throw std::invalid_argument(s.kind + ": " + field + " = " + value + " (allowed: " + allowed + ")");
  };
  const auto num = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  bool known = false;
  for (const std::string& k : learnerKinds()) known |= k == s.kind;
  if (!known) throw std::invalid_argument("learner = " + s.kind + " (allowed: knn, tree, poly, epssvr, nusvr, gpr)");
  if (s.kind == "knn") {
    if (s.neighbors < 1 || s.neighbors > 64) fail("neighbors", std::to_string(s.neighbors), "1 to 64");
    if (s.weights != "uniform" && s.weights != "distance") fail("weights", s.weights, "uniform, distance");
  } else if (s.kind == "tree") {
    if (s.max_depth < 0) fail("max_depth", std::to_string(s.max_depth), ">= 0, 0 for unlimited");
  } else if (s.kind == "poly") {
    if (s.degree < 1 || s.degree > 9) fail("degree", std::to_string(s.degree), "1 to 9");
    if (!(s.alpha >= 0.0) || !std::isfinite(s.alpha)) fail("alpha", num(s.alpha), ">= 0");
  } else if (s.kind == "epssvr" || s.kind == "nusvr") {
    if (s.kernel != "rbf" && s.kernel != "poly") fail("kernel", s.kernel, "rbf, poly");
    if (!(s.C > 0.0) || !std::isfinite(s.C)) fail("C", num(s.C), "> 0");
    if (s.kind == "epssvr" && !(s.epsilon >= 0.0)) fail("epsilon", num(s.epsilon), ">= 0");
    if (s.kind == "nusvr" && !(s.nu > 0.0 && s.nu <= 1.0)) fail("nu", num(s.nu), "(0, 1]");
    if (!(s.gamma > 0.0) || !std::isfinite(s.gamma)) fail("gamma", num(s.gamma), "> 0");
    if (s.kernel_degree < 1 || s.kernel_degree > 9) fail("kernel_degree", std::to_string(s.kernel_degree), "1 to 9");
    if (!(s.tolerance > 0.0)) fail("tolerance", num(s.tolerance), "> 0");
    if (s.threads < 0) fail("threads", std::to_string(s.threads), ">= 0, 0 for all cores");
  } else if (s.kind == "gpr") {
    static const char* kCorr[] = {"squared_exponential", "absolute_exponential", "cubic", "linear"};
    bool ok = false;
    for (const char* c : kCorr) ok |= s.correlation == c;
    if (!ok) fail("correlation", s.correlation, "squared_exponential, absolute_exponential, cubic, linear");
    if (!(s.nugget >= 0.0) || !std::isfinite(s.nugget)) fail("nugget", num(s.nugget), ">= 0");
    if (!(s.theta0 > 0.0)) fail("theta0", num(s.theta0), "> 0");
    if (!(s.theta0_kt >= 0.0)) fail("theta0_kt", num(s.theta0_kt), "> 0, or 0 for theta0");
    if (!(s.theta_lower > 0.0) || !(s.theta_upper >= s.theta_lower))
      fail("theta_lower, theta_upper", num(s.theta_lower) + ", " + num(s.theta_upper), "0 < lower <= upper");
    if (s.restarts < 0 || s.restarts > 100) fail("restarts", std::to_string(s.restarts), "0 to 100");
  }
}

std::unique_ptr<Learner> makeLearner(const LearnerSpec& s) {
  validate(s);
  if (s.kind == "knn")
    return std::make_unique<KnnLearner>(s.neighbors, s.weights == "uniform" ? KnnWeights::kUniform : KnnWeights::kDistance);
  if (s.kind == "tree") return std::make_unique<TreeLearner>(s.max_depth);
  if (s.kind == "poly") return std::make_unique<PolyLearner>(s.degree, s.alpha);
  if (s.kind == "epssvr" || s.kind == "nusvr") {
    SvrOptions o;
    o.type = s.kind == "epssvr" ? SvrType::kEpsilon : SvrType::kNu;
    o.kernel = s.kernel == "rbf" ? SvrKernel::kRbf : SvrKernel::kPoly;
    o.C = s.C;
    o.epsilon = s.epsilon;
    o.nu = s.nu;
    o.gamma = s.gamma;
    o.coef0 = s.coef0;
    o.degree = s.kernel_degree;
    o.tolerance = s.tolerance;
    o.threads = s.threads;
    return std::make_unique<SvrLearner>(o);
  }
  GprOptions o;
  o.correlation = correlationFromName(s.correlation);
  o.nugget = s.nugget;
  o.theta0 = Eigen::Vector2d(s.theta0, s.theta0_kt > 0.0 ? s.theta0_kt : s.theta0);
  o.theta_lower = s.theta_lower;
  o.theta_upper = s.theta_upper;
  o.optimize = s.optimize_theta;
  o.restarts = s.restarts;
  o.seed = s.seed;
  return std::make_unique<GprLearner>(o);
}

std::unique_ptr<Learner> restoreLearner(const LearnerState& s) {
  std::unique_ptr<Learner> l;
  if (s.kind == "knn") l = std::make_unique<KnnLearner>(1, KnnWeights::kUniform);
  else if (s.kind == "tree") l = std::make_unique<TreeLearner>(0);
  else if (s.kind == "poly") l = std::make_unique<PolyLearner>(1, 0.0);
  else if (s.kind == "epssvr" || s.kind == "nusvr") l = std::make_unique<SvrLearner>(SvrOptions{});
  else if (s.kind == "gpr") l = std::make_unique<GprLearner>(GprOptions{});
  else throw std::runtime_error("unknown learner kind '" + s.kind + "'");
  l->restore(s);
  return l;
}

}  // namespace gaitsweep::learn
