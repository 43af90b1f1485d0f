// The one registry of learner kinds: each entry names a kind and knows how to describe,
// check and build its learner, and the grid the evaluation searches. Adding a learner is one
// entry here (and its fields in LearnerSpec).

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "gaitsweep/learn/gpr.hpp"
#include "gaitsweep/learn/knn.hpp"
#include "gaitsweep/learn/learner.hpp"
#include "gaitsweep/learn/poly.hpp"
#include "gaitsweep/learn/svr.hpp"
#include "gaitsweep/learn/tree.hpp"

namespace gaitsweep::learn {
namespace {

std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// ---- knn -------------------------------------------------------------------------------

void describeKnn(const LearnerSpec& s, std::ostream& o) { o << " neighbors=" << s.neighbors << " weights=" << s.weights; }

void validateKnn(const LearnerSpec& s, const SpecFail& fail) {
  if (s.neighbors < 1 || s.neighbors > 64) fail("neighbors", std::to_string(s.neighbors), "1 to 64");
  if (s.weights != "uniform" && s.weights != "distance") fail("weights", s.weights, "uniform, distance");
}

std::unique_ptr<Learner> makeKnn(const LearnerSpec& s) {
  return std::make_unique<KnnLearner>(s.neighbors, s.weights == "uniform" ? KnnWeights::kUniform : KnnWeights::kDistance);
}

std::vector<LearnerSpec> gridKnn(const LearnerSpec& base, bool quick) {
  std::vector<LearnerSpec> grid;
  for (const char* w : {"uniform", "distance"})
    for (int n = 1; n <= 7; ++n) {
      if (quick && n != 1 && n != 5) continue;
      LearnerSpec s = base;
      s.neighbors = n;
      s.weights = w;
      grid.push_back(s);
    }
  return grid;
}

// ---- tree ------------------------------------------------------------------------------

void describeTree(const LearnerSpec& s, std::ostream& o) {
  o << " max_depth=" << (s.max_depth == 0 ? std::string("none") : std::to_string(s.max_depth));
}

void validateTree(const LearnerSpec& s, const SpecFail& fail) {
  if (s.max_depth < 0) fail("max_depth", std::to_string(s.max_depth), ">= 0, 0 for unlimited");
}

std::unique_ptr<Learner> makeTree(const LearnerSpec& s) { return std::make_unique<TreeLearner>(s.max_depth); }

std::vector<LearnerSpec> gridTree(const LearnerSpec& base, bool quick) {
  std::vector<LearnerSpec> grid;
  for (const int d : {3, 4, 5, 6, 7, 0}) {
    if (quick && d != 3 && d != 5) continue;
    LearnerSpec s = base;
    s.max_depth = d;
    grid.push_back(s);
  }
  return grid;
}

// ---- poly ------------------------------------------------------------------------------

void describePoly(const LearnerSpec& s, std::ostream& o) { o << " degree=" << s.degree << " alpha=" << s.alpha; }

void validatePoly(const LearnerSpec& s, const SpecFail& fail) {
  if (s.degree < 1 || s.degree > 9) fail("degree", std::to_string(s.degree), "1 to 9");
  if (!(s.alpha >= 0.0) || !std::isfinite(s.alpha)) fail("alpha", num(s.alpha), ">= 0");
}

std::unique_ptr<Learner> makePoly(const LearnerSpec& s) { return std::make_unique<PolyLearner>(s.degree, s.alpha); }

std::vector<LearnerSpec> gridPoly(const LearnerSpec& base, bool quick) {
  std::vector<LearnerSpec> grid;
  for (int d = 1; d <= 7; ++d)
    for (const double a : {1e-6, 1e-3, 1e-1}) {
      if (quick && ((d != 3 && d != 5) || a != 1e-6)) continue;
      LearnerSpec s = base;
      s.degree = d;
      s.alpha = a;
      grid.push_back(s);
    }
  return grid;
}

// ---- epssvr, nusvr ---------------------------------------------------------------------

void describeSvr(const LearnerSpec& s, std::ostream& o) {
  const bool eps = s.kind == "epssvr";
  o << " kernel=" << s.kernel << " C=" << s.C << (eps ? " epsilon=" : " nu=") << (eps ? s.epsilon : s.nu)
    << " gamma=" << s.gamma;
  if (s.kernel == "poly") o << " kernel_degree=" << s.kernel_degree << " coef0=" << s.coef0;
}

void validateSvr(const LearnerSpec& s, const SpecFail& fail) {
  if (s.kernel != "rbf" && s.kernel != "poly") fail("kernel", s.kernel, "rbf, poly");
  if (!(s.C > 0.0) || !std::isfinite(s.C)) fail("C", num(s.C), "> 0");
  if (s.kind == "epssvr" && !(s.epsilon >= 0.0)) fail("epsilon", num(s.epsilon), ">= 0");
  if (s.kind == "nusvr" && !(s.nu > 0.0 && s.nu <= 1.0)) fail("nu", num(s.nu), "(0, 1]");
  if (!(s.gamma > 0.0) || !std::isfinite(s.gamma)) fail("gamma", num(s.gamma), "> 0");
  if (s.kernel_degree < 1 || s.kernel_degree > 9) fail("kernel_degree", std::to_string(s.kernel_degree), "1 to 9");
  if (!(s.tolerance > 0.0)) fail("tolerance", num(s.tolerance), "> 0");
  if (s.threads < 0) fail("threads", std::to_string(s.threads), ">= 0, 0 for all cores");
}

std::unique_ptr<Learner> makeSvr(const LearnerSpec& s) {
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

/// Bounded: SMO's time grows steeply with C on these smooth targets (with libsvm, one nu-SVR
/// fit with C = 1e3, the paper's setting, took about 6 min on 2 cores for 242 points x 178 outputs).
std::vector<LearnerSpec> gridSvr(const LearnerSpec& base, bool quick) {
  std::vector<LearnerSpec> grid;
  const bool eps = base.kind == "epssvr";
  const std::vector<double> Cs = eps ? std::vector<double>{1.0, 10.0, 100.0} : std::vector<double>{1.0, 10.0};
  const std::vector<double> vs = eps ? std::vector<double>{0.01, 0.1} : std::vector<double>{0.25, 0.473, 0.75};
  for (const char* kernel : {"rbf", "poly"})
    for (const double C : Cs)
      for (const double v : vs) {
        if (std::string(kernel) == "poly" && C != 1.0) continue;
        if (quick && (std::string(kernel) != "rbf" || C != 10.0 || (v != 0.1 && v != 0.473))) continue;
        LearnerSpec s = base;
        s.kernel = kernel;
        s.C = C;
        (eps ? s.epsilon : s.nu) = v;
        s.gamma = 0.5;
        s.kernel_degree = 3;
        grid.push_back(s);
      }
  return grid;
}

// ---- gpr -------------------------------------------------------------------------------

void describeGpr(const LearnerSpec& s, std::ostream& o) {
  o << " correlation=" << s.correlation << " nugget=" << s.nugget;
  if (s.optimize_theta)
    o << " theta=ml[" << s.theta_lower << "," << s.theta_upper << "] restarts=" << s.restarts << " seed=" << s.seed;
  else
    o << " theta=" << s.theta0 << "," << (s.theta0_kt > 0.0 ? s.theta0_kt : s.theta0);
}

void validateGpr(const LearnerSpec& s, const SpecFail& fail) {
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

std::unique_ptr<Learner> makeGpr(const LearnerSpec& s) { return std::make_unique<GprLearner>(gprOptions(s)); }

std::vector<LearnerSpec> gridGpr(const LearnerSpec& base, bool quick) {
  std::vector<LearnerSpec> grid;
  for (const char* c : {"squared_exponential", "absolute_exponential", "cubic", "linear"})
    for (const double nugget : {1e-3, 1e-2, 3e-2, 1e-1}) {
      if (quick && (std::string(c) != "squared_exponential" || nugget != 1e-2)) continue;
      LearnerSpec s = base;
      s.correlation = c;
      s.nugget = nugget;
      s.restarts = quick ? 0 : 2;
      grid.push_back(s);
    }
  return grid;
}

}  // namespace

const std::vector<LearnerKind>& learnerRegistry() {
  static const std::vector<LearnerKind> kinds{
      {"knn", "n nearest neighbours (--neighbors, --weights)", describeKnn, validateKnn, makeKnn,
       [] { return std::unique_ptr<Learner>(std::make_unique<KnnLearner>(1, KnnWeights::kUniform)); }, gridKnn},
      {"tree", "regression tree (--max-depth)", describeTree, validateTree, makeTree,
       [] { return std::unique_ptr<Learner>(std::make_unique<TreeLearner>(0)); }, gridTree},
      {"poly", "polynomial ridge (--degree, --alpha)", describePoly, validatePoly, makePoly,
       [] { return std::unique_ptr<Learner>(std::make_unique<PolyLearner>(1, 0.0)); }, gridPoly},
      {"epssvr", "epsilon-SVR (--kernel, --C, --epsilon, --gamma, ...)", describeSvr, validateSvr, makeSvr,
       [] { return std::unique_ptr<Learner>(std::make_unique<SvrLearner>(SvrOptions{})); }, gridSvr},
      {"nusvr", "nu-SVR (--kernel, --C, --nu, --gamma, ...)", describeSvr, validateSvr, makeSvr,
       [] { return std::unique_ptr<Learner>(std::make_unique<SvrLearner>(SvrOptions{})); }, gridSvr},
      {"gpr", "Gaussian process (--correlation, --nugget, --theta, ...)", describeGpr, validateGpr, makeGpr,
       [] { return std::unique_ptr<Learner>(std::make_unique<GprLearner>(GprOptions{})); }, gridGpr},
  };
  return kinds;
}

const LearnerKind* findLearnerKind(const std::string& name) {
  for (const LearnerKind& k : learnerRegistry())
    if (k.name == name) return &k;
  return nullptr;
}

const LearnerKind& learnerKind(const std::string& name) {
  if (const LearnerKind* k = findLearnerKind(name)) return *k;
  std::string allowed;
  for (const LearnerKind& k : learnerRegistry()) allowed += (allowed.empty() ? "" : ", ") + k.name;
  throw std::invalid_argument("learner = " + name + " (allowed: " + allowed + ")");
}

const std::vector<std::string>& learnerKinds() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const LearnerKind& k : learnerRegistry()) n.push_back(k.name);
    return n;
  }();
  return names;
}

std::string describe(const LearnerSpec& s) {
  std::ostringstream o;
  o.precision(6);
  o << s.kind;
  if (const LearnerKind* k = findLearnerKind(s.kind)) k->describe(s, o);
  return o.str();
}

void validate(const LearnerSpec& s) {
  const LearnerKind& kind = learnerKind(s.kind);
  kind.validate(s, [&](const std::string& field, const std::string& value, const std::string& allowed) {
    throw std::invalid_argument(s.kind + ": " + field + " = " + value + " (allowed: " + allowed + ")");
  });
}

std::unique_ptr<Learner> makeLearner(const LearnerSpec& s) {
  validate(s);
  return learnerKind(s.kind).make(s);
}

std::unique_ptr<Learner> restoreLearner(const LearnerState& s) {
  const LearnerKind* kind = findLearnerKind(s.kind);
  if (!kind) throw std::runtime_error("unknown learner kind '" + s.kind + "'");
  std::unique_ptr<Learner> l = kind->blank();
  l->restore(s);
  return l;
}

std::vector<LearnerSpec> hyperparameterGrid(const std::string& name, bool quick) {
  LearnerSpec base;
  base.kind = name;
  return learnerKind(name).grid(base, quick);
}

GprOptions gprOptions(const LearnerSpec& s) {
  GprOptions o;
  o.correlation = correlationFromName(s.correlation);
  o.nugget = s.nugget;
  o.theta0 = Eigen::Vector2d(s.theta0, s.theta0_kt > 0.0 ? s.theta0_kt : s.theta0);
  o.theta_lower = s.theta_lower;
  o.theta_upper = s.theta_upper;
  o.optimize = s.optimize_theta;
  o.restarts = s.restarts;
  o.seed = s.seed;
  return o;
}

}  // namespace gaitsweep::learn
