#include "gaitsweep/learn/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/SparseCore>

#include "gaitsweep/identity/identity.hpp"
#include "model.pb.h"

namespace gaitsweep::learn {

namespace {

constexpr std::uint32_t kMagic = 0x4C444D47;  // "GMDL"
constexpr std::size_t kMaxModelBytes = 256u << 20;

namespace pb = gaitsweep::modelfile;

}  // namespace

std::string hashHex(const std::string& text) { return identity::hashHex(text); }

std::string serializeModel(const Learner& learner, const ModelInfo& info) {
  if (learner.outputs() != info.layout.z_dim + info.layout.w_dim)
    throw std::invalid_argument("model file: the learner has " + std::to_string(learner.outputs()) +
                                " outputs, the layout z_dim + w_dim = " +
                                std::to_string(info.layout.z_dim + info.layout.w_dim));
  const LearnerState state = learner.state();
  pb::ModelBody body;
  body.set_learner(state.kind);
  body.set_spec(info.spec);
  for (const auto& [name, value] : state.scalars) {
    pb::Scalar* s = body.add_scalars();
    s->set_name(name);
    s->set_value(value);
  }
  for (const auto& [name, a] : state.arrays) {
    pb::Array* out = body.add_arrays();
    out->set_name(name);
    out->set_rows(static_cast<std::uint32_t>(a.rows()));
    out->set_cols(static_cast<std::uint32_t>(a.cols()));
    out->mutable_data()->Reserve(static_cast<int>(a.size()));
    for (Eigen::Index i = 0; i < a.size(); ++i) out->add_data(a.data()[i]);
  }
  pb::SplineLayout* l = body.mutable_layout();
  l->set_joints(info.layout.joints);
  l->set_degree(info.layout.degree);
  l->set_control_points(info.layout.control_points);
  l->set_cyclic_orders(info.layout.cyclic_orders);
  l->set_z_dim(info.layout.z_dim);
  l->set_w_dim(info.layout.w_dim);
  l->set_p_dim(info.layout.p_dim);
  for (const int j : info.layout.leg_swap) l->add_leg_swap(static_cast<std::uint32_t>(j));
  body.set_robot_hash(info.robot_hash);
  body.set_problem_hash(info.problem_hash);
  body.set_cost(info.cost);
  body.mutable_ks()->set_min(info.ks_min);
  body.mutable_ks()->set_max(info.ks_max);
  body.mutable_kt()->set_min(info.kt_min);
  body.mutable_kt()->set_max(info.kt_max);
  body.set_train_samples(static_cast<std::uint32_t>(info.train_samples));
  body.set_cv_mse(info.cv_mse);
  body.set_urdf_text(info.urdf_text);
  body.set_config_text(info.config_text);
  body.set_created_by(info.created_by);
  for (const SampleCollocation& c : info.collocations) {
    pb::SampleCollocation* out = body.add_collocations();
    out->set_ks(c.ks);
    out->set_kt(c.kt);
    for (const double t : c.times) out->add_times(t);
    for (const int a : c.active) out->add_active(a);
  }
  pb::StepLayout* step = body.mutable_step();
  step->set_single_support_ratio(info.step.single_support_ratio);
  step->set_least_squares(info.step.least_squares);
  step->set_load_share_points(static_cast<std::uint32_t>(info.step.load_share_points));
  step->set_gravity(info.step.gravity);
  pb::ModelEnvelope env;
  env.set_magic(kMagic);
  env.set_format_version(kModelFormatVersion);
  env.set_body(body.SerializeAsString());
  env.set_body_fnv1a64(identity::fnv1a64(env.body()));
  return env.SerializeAsString();
}

void writeModelFile(const std::string& path, const Learner& learner, const ModelInfo& info) {
  const std::string bytes = serializeModel(learner, info);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::invalid_argument("model file '" + path + "': cannot write");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::invalid_argument("model file '" + path + "': write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::invalid_argument("model file '" + path + "': cannot replace");
}

Predictor Predictor::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError("model file '" + path + "': cannot open");
  std::ostringstream buf;
  buf << in.rdbuf();
  return fromBytes(buf.str(), "model file '" + path + "'");
}

Predictor Predictor::fromBytes(const std::string& bytes, const std::string& source) {
  const auto fail = [&](const std::string& why) { throw ModelFileError(source + ": " + why); };
  if (bytes.empty()) fail("empty");
  if (bytes.size() > kMaxModelBytes) fail("larger than 256 MiB");
  pb::ModelEnvelope env;
  if (!env.ParseFromString(bytes) || env.magic() != kMagic) fail("not a gaitsweep model file (bad magic or framing)");
  if (env.format_version() != kModelFormatVersion)
    fail("format version " + std::to_string(env.format_version()) + "; this build reads " +
         std::to_string(kModelFormatVersion));
  if (identity::fnv1a64(env.body()) != env.body_fnv1a64()) fail("corrupt (checksum mismatch)");
  pb::ModelBody body;
  if (!body.ParseFromString(env.body())) fail("corrupt body");

  Predictor p;
  ModelInfo& info = p.info_;
  info.learner = body.learner();
  info.spec = body.spec();
  const pb::SplineLayout& l = body.layout();
  info.layout.joints = static_cast<int>(l.joints());
  info.layout.degree = static_cast<int>(l.degree());
  info.layout.control_points = static_cast<int>(l.control_points());
  info.layout.cyclic_orders = static_cast<int>(l.cyclic_orders());
  info.layout.z_dim = static_cast<int>(l.z_dim());
  info.layout.w_dim = static_cast<int>(l.w_dim());
  info.layout.p_dim = static_cast<int>(l.p_dim());
  for (const std::uint32_t j : l.leg_swap()) info.layout.leg_swap.push_back(static_cast<int>(j));
  info.robot_hash = body.robot_hash();
  info.problem_hash = body.problem_hash();
  info.cost = body.cost();
  info.ks_min = body.ks().min();
  info.ks_max = body.ks().max();
  info.kt_min = body.kt().min();
  info.kt_max = body.kt().max();
  info.train_samples = static_cast<int>(body.train_samples());
  info.cv_mse = body.cv_mse();
  info.urdf_text = body.urdf_text();
  info.config_text = body.config_text();
  info.created_by = body.created_by();
  for (const pb::SampleCollocation& c : body.collocations()) {
    SampleCollocation sc{c.ks(), c.kt(), {c.times().begin(), c.times().end()}, {c.active().begin(), c.active().end()}};
    if (!std::isfinite(sc.ks) || !std::isfinite(sc.kt)) fail("a collocation's task point is not finite");
    for (const double t : sc.times)
      if (!(t > 0.0 && t < 1.0)) fail("a collocation time is outside (0, 1)");
    // A constraint index beyond the problem is ignored where it is used; 0 encodes nothing.
    for (const int a : sc.active)
      if (a == 0) fail("a sample's active constraint is 0 (constraints are encoded from ±1)");
    info.collocations.push_back(std::move(sc));
  }

  if (body.has_step()) {
    const pb::StepLayout& st = body.step();
    info.step.single_support_ratio = st.single_support_ratio();
    info.step.least_squares = st.least_squares();
    info.step.load_share_points = static_cast<int>(std::min<std::uint32_t>(st.load_share_points(), 4096));
    info.step.gravity = st.gravity();
    if (!(info.step.single_support_ratio >= 0.0 && info.step.single_support_ratio < 1.0) ||
        !(std::isfinite(info.step.gravity) && info.step.gravity > 0.0))
      fail("invalid step layout (single_support_ratio, gravity)");
  }

  // The layout must rebuild the same cyclic subspace.
  const SplineLayout& L = info.layout;
  if (L.joints < 1 || L.joints > 64 || L.degree < 1 || L.degree > 9 || L.control_points < 2 ||
      L.control_points > 4096 || L.cyclic_orders < 1 || L.cyclic_orders > L.degree ||
      static_cast<int>(L.leg_swap.size()) != L.joints)
    fail("invalid spline layout");
  for (int j = 0; j < L.joints; ++j)
    if (L.leg_swap[j] < 0 || L.leg_swap[j] >= L.joints || L.leg_swap[L.leg_swap[j]] != j)
      fail("invalid leg swap in the spline layout");
  if (L.p_dim != L.joints * L.control_points) fail("p_dim does not match joints x control_points");
  try {
    p.trajectory_ = std::make_shared<const spline::SplineTrajectory>(spline::BSpline(L.degree, L.control_points), L.joints);
    p.cyclic_ = std::make_shared<const spline::CyclicSubspace>(*p.trajectory_, L.leg_swap, L.cyclic_orders);
  } catch (const std::exception& e) {
    fail(std::string("spline layout: ") + e.what());
  }
  if (p.cyclic_->dimension() != L.z_dim)
    fail("z_dim " + std::to_string(L.z_dim) + " but the layout's cyclic subspace has " +
         std::to_string(p.cyclic_->dimension()));

  LearnerState state;
  state.kind = body.learner();
  for (const pb::Scalar& s : body.scalars()) state.scalars[s.name()] = s.value();
  for (const pb::Array& a : body.arrays()) {
    if (static_cast<std::uint64_t>(a.rows()) * a.cols() != static_cast<std::uint64_t>(a.data_size()))
      fail("array '" + a.name() + "' has " + std::to_string(a.data_size()) + " values for " +
           std::to_string(a.rows()) + " x " + std::to_string(a.cols()));
    state.arrays[a.name()] = Eigen::Map<const Eigen::MatrixXd>(a.data().data(), a.rows(), a.cols());
  }
  try {
    p.learner_ = restoreLearner(state);
  } catch (const std::exception& e) {
    fail(std::string("learner: ") + e.what());
  }
  if (p.learner_->outputs() != p.outputs())
    fail("the learner has " + std::to_string(p.learner_->outputs()) + " outputs, the layout " +
         std::to_string(p.outputs()));
  if (!(info.ks_min <= info.ks_max && info.kt_min <= info.kt_max)) fail("invalid task range");
  return p;
}

const std::vector<double>& Predictor::collocation(const Eigen::Vector2d& k) const {
  static const std::vector<double> kNone;
  const SampleCollocation* best = nearestSample(k);
  return best ? best->times : kNone;
}

const SampleCollocation* Predictor::nearestSample(const Eigen::Vector2d& k) const {
  const double ds = std::max(info_.ks_max - info_.ks_min, 1e-9), dt = std::max(info_.kt_max - info_.kt_min, 1e-9);
  const SampleCollocation* best = nullptr;
  double best_d = 0.0;
  for (const SampleCollocation& c : info_.collocations) {
    const double d = std::pow((c.ks - k[0]) / ds, 2) + std::pow((c.kt - k[1]) / dt, 2);
    if (!best || d < best_d) {
      best = &c;
      best_d = d;
    }
  }
  return best;
}

bool Predictor::inRange(const Eigen::Vector2d& k, double slack) const {
  return k[0] >= info_.ks_min - slack && k[0] <= info_.ks_max + slack && k[1] >= info_.kt_min - slack &&
         k[1] <= info_.kt_max + slack;
}

void Predictor::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> x) const { learner_->predict(k, x); }

void Predictor::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> p) const {
  learner_->predict(k, x);
  // p = P z + p0 through the sparse columns (no temporaries).
  p = cyclic_->p0();
  const Eigen::SparseMatrix<double>& P = cyclic_->P();
  for (int c = 0; c < P.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(P, c); it; ++it) p[it.row()] += it.value() * x[c];
}

void Predictor::checkRobot(const std::string& urdf_text) const {
  const std::string h = hashHex(urdf_text);
  if (h != info_.robot_hash)
    throw ModelFileError("the model was trained for robot " + info_.robot_hash + ", this URDF hashes to " + h);
}

void Predictor::checkProblem(const std::string& config_text) const {
  const std::string h = identity::problemHash(config_text);
  if (h != info_.problem_hash)
    throw ModelFileError("the model was trained for problem " + info_.problem_hash + ", this config hashes to " + h);
}

}  // namespace gaitsweep::learn
