#include "gaitsweep/learn/svr.hpp"

#include <array>
#include <atomic>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <libsvm/svm.h>

namespace gaitsweep::learn {

namespace {

void quiet(const char*) {}

struct ModelDeleter {
  void operator()(svm_model* m) const { svm_free_and_destroy_model(&m); }
};

}  // namespace

SvrLearner::SvrLearner(const SvrOptions& options) : o_(options) {}

std::string SvrLearner::name() const {
  std::ostringstream o;
  o << (o_.type == SvrType::kEpsilon ? "epssvr(" : "nusvr(") << (o_.kernel == SvrKernel::kRbf ? "rbf" : "poly")
    << ", C=" << o_.C << ", " << (o_.type == SvrType::kEpsilon ? "epsilon=" : "nu=")
    << (o_.type == SvrType::kEpsilon ? o_.epsilon : o_.nu) << ", gamma=" << o_.gamma;
  if (o_.kernel == SvrKernel::kPoly) o << ", degree=" << o_.degree << ", coef0=" << o_.coef0;
  o << ")";
  return o.str();
}

double SvrLearner::kernel(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  if (o_.kernel == SvrKernel::kRbf) return std::exp(-o_.gamma * (a - b).squaredNorm());
  const double base = o_.gamma * a.dot(b) + o_.coef0;
  double r = 1.0;
  for (int i = 0; i < o_.degree; ++i) r *= base;
  return r;
}

void SvrLearner::fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  checkFitShapes(o_.type == SvrType::kEpsilon ? "epssvr" : "nusvr", K, Z, 2);
  const int n = static_cast<int>(K.rows()), m = static_cast<int>(Z.cols());
  scaler_.fit(K);
  Standardizer ys;
  ys.fit(Z);
  std::vector<std::array<svm_node, 3>> nodes(n);
  std::vector<svm_node*> rows(n);
  std::vector<Eigen::Vector2d> X(n);
  for (int i = 0; i < n; ++i) {
    X[i] = scaler_.apply(Eigen::Vector2d(K(i, 0), K(i, 1)));
    nodes[i] = {svm_node{1, X[i][0]}, svm_node{2, X[i][1]}, svm_node{-1, 0.0}};
    rows[i] = nodes[i].data();
  }
  svm_parameter param{};
  param.svm_type = o_.type == SvrType::kEpsilon ? EPSILON_SVR : NU_SVR;
  param.kernel_type = o_.kernel == SvrKernel::kRbf ? RBF : POLY;
  param.degree = o_.degree;
  param.gamma = o_.gamma;
  param.coef0 = o_.coef0;
  param.cache_size = 100;
  param.eps = o_.tolerance;
  param.C = o_.C;
  param.nu = o_.nu;
  param.p = o_.epsilon;
  param.shrinking = 1;
  param.probability = 0;
  svm_set_print_string_function(&quiet);

  // Dense dual coefficients per training point (n × m), filled by the output threads.
  Eigen::MatrixXd dual = Eigen::MatrixXd::Zero(n, m);
  Eigen::VectorXd rho(m);
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::string error;
  const auto work = [&] {
    std::vector<double> y(n);
    svm_problem prob{n, y.data(), rows.data()};
    for (int j = next++; j < m; j = next++) {
      for (int i = 0; i < n; ++i) y[i] = (Z(i, j) - ys.mean[j]) / ys.scale[j];
      if (const char* e = svm_check_parameter(&prob, &param)) {
        std::lock_guard<std::mutex> lock(error_mutex);
        error = e;
        return;
      }
      const std::unique_ptr<svm_model, ModelDeleter> model(svm_train(&prob, &param));
      for (int s = 0; s < model->l; ++s) dual(model->sv_indices[s] - 1, j) = model->sv_coef[0][s];
      rho[j] = model->rho[0];
    }
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::max(1, std::min<int>(m, o_.threads > 0 ? o_.threads : static_cast<int>(hw)));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (!error.empty()) throw std::invalid_argument("libsvm: " + error);

  std::vector<int> used;
  for (int i = 0; i < n; ++i)
    if ((dual.row(i).array() != 0.0).any()) used.push_back(i);
  S_.resize(static_cast<Eigen::Index>(used.size()), 2);
  A_.resize(static_cast<Eigen::Index>(used.size()), m);
  for (std::size_t s = 0; s < used.size(); ++s) {
    S_.row(static_cast<Eigen::Index>(s)) = X[used[s]].transpose();
    A_.row(static_cast<Eigen::Index>(s)) = dual.row(used[s]).cwiseProduct(ys.scale.transpose());
  }
  offset_ = ys.mean - ys.scale.cwiseProduct(rho);
}

void SvrLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  constexpr int kChunk = 256;  // kernel row in stack-sized chunks
  std::array<double, kChunk> row;
  const Eigen::Vector2d x = scaler_.apply(k);
  out = offset_;
  for (Eigen::Index begin = 0; begin < S_.rows(); begin += kChunk) {
    const Eigen::Index len = std::min<Eigen::Index>(kChunk, S_.rows() - begin);
    Eigen::Map<Eigen::ArrayXd> r(row.data(), len);
    if (o_.kernel == SvrKernel::kRbf)  // vectorized (Eigen's packet exp)
      r = (-o_.gamma * ((S_.col(0).segment(begin, len).array() - x[0]).square() +
                        (S_.col(1).segment(begin, len).array() - x[1]).square()))
              .exp();
    else
      for (Eigen::Index i = 0; i < len; ++i) row[i] = kernel(x, S_.row(begin + i).transpose());
    out.noalias() += A_.middleRows(begin, len).transpose() * Eigen::Map<const Eigen::VectorXd>(row.data(), len);
  }
}

LearnerState SvrLearner::state() const {
  LearnerState s;
  s.kind = o_.type == SvrType::kEpsilon ? "epssvr" : "nusvr";
  s.scalars["poly_kernel"] = o_.kernel == SvrKernel::kPoly ? 1.0 : 0.0;
  s.scalars["C"] = o_.C;
  s.scalars["epsilon"] = o_.epsilon;
  s.scalars["nu"] = o_.nu;
  s.scalars["gamma"] = o_.gamma;
  s.scalars["coef0"] = o_.coef0;
  s.scalars["degree"] = o_.degree;
  scaler_.store(s);
  s.arrays["support_vectors"] = S_;
  s.arrays["dual"] = A_;
  s.arrays["offset"] = offset_;
  return s;
}

void SvrLearner::restore(const LearnerState& s) {
  o_.type = s.kind == "epssvr" ? SvrType::kEpsilon : SvrType::kNu;
  o_.kernel = s.scalar("poly_kernel") != 0.0 ? SvrKernel::kPoly : SvrKernel::kRbf;
  o_.C = s.scalar("C");
  o_.epsilon = s.scalar("epsilon");
  o_.nu = s.scalar("nu");
  o_.gamma = s.scalar("gamma");
  o_.coef0 = s.scalar("coef0");
  const double degree = s.scalar("degree");
  if (!(degree >= 1 && degree <= 9)) throw std::runtime_error(s.kind + ": kernel degree out of range");
  o_.degree = static_cast<int>(degree);
  scaler_.load(s);
  S_ = s.array("support_vectors", -1, 2);
  A_ = s.array("dual", S_.rows(), -1);
  offset_ = s.array("offset", A_.cols(), 1);
}

}  // namespace gaitsweep::learn
