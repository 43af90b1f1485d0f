// The model file and the Predictor: round trips for every learner, corrupt and mismatched
// files refused by name, predictions without allocation.

#include <fstream>

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/plan/planner.hpp"
#include "model.pb.h"

using gaitsweep::testing::g_allocations;

namespace gaitsweep::learn {
namespace {

struct Fixture {
  config::Config cfg = config::loadConfig(std::string(GAITSWEEP_SOURCE_DIR) + "/configs/default.toml");
  std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);
  Eigen::MatrixXd K, X;
  ModelInfo info;
  Fixture() {
    const int nz = setup->cyclic.dimension(), nw = 4;
    K.resize(30, 2);
    X.resize(30, nz + nw);
    for (int i = 0; i < 30; ++i) {
      K.row(i) << 0.2 * (i % 6), 0.5 + 0.12 * (i / 6);
      for (int j = 0; j < nz + nw; ++j) X(i, j) = std::sin(0.1 * j + K(i, 0)) * K(i, 1) + 0.01 * j;
    }
    info.learner = "knn";
    info.spec = "test";
    info.layout.joints = 6;
    info.layout.degree = cfg.spline.degree;
    info.layout.control_points = cfg.spline.control_points;
    info.layout.cyclic_orders = cfg.spline.cyclic_orders;
    info.layout.z_dim = nz;
    info.layout.w_dim = nw;
    info.layout.p_dim = static_cast<int>(setup->cyclic.P().rows());
    info.layout.leg_swap.assign(setup->model.leg_swap.begin(), setup->model.leg_swap.end());
    info.robot_hash = hashHex(setup->model.urdf_text);
    info.problem_hash = model::problemHash(cfg.text);
    info.cost = "velocity";
    info.ks_min = 0.0, info.ks_max = 1.0, info.kt_min = 0.5, info.kt_max = 0.98;
    info.train_samples = 30;
    info.urdf_text = setup->model.urdf_text;
    info.config_text = cfg.text;
    info.step = {cfg.problem.single_support_ratio, false, cfg.problem.load_share_points, cfg.robot.gravity};
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

std::string bytesFor(const std::string& kind) {
  const Fixture& f = fixture();
  LearnerSpec spec;
  spec.kind = kind;
  spec.C = 10.0;
  spec.restarts = 0;
  const std::unique_ptr<Learner> l = makeLearner(spec);
  l->fit(f.K, f.X);
  ModelInfo info = f.info;
  info.learner = kind;
  return serializeModel(*l, info);
}

class ModelFileRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(ModelFileRoundTrip, LoadsAndPredictsTheSameWithoutAllocating) {
  const Fixture& f = fixture();
  LearnerSpec spec;
  spec.kind = GetParam();
  spec.C = 10.0;
  spec.restarts = 0;
  const std::unique_ptr<Learner> l = makeLearner(spec);
  l->fit(f.K, f.X);
  ModelInfo info = f.info;
  info.learner = spec.kind;
  const std::string path = std::string("model_") + GetParam() + ".gsm";
  writeModelFile(path, *l, info);
  const Predictor p = Predictor::load(path);
  EXPECT_EQ(p.info().learner, spec.kind);
  EXPECT_EQ(p.info().robot_hash, f.info.robot_hash);
  EXPECT_EQ(p.zDim(), f.setup->cyclic.dimension());
  Eigen::VectorXd x(p.outputs()), expected(p.outputs()), pp(p.pDim());
  const Eigen::Vector2d k(0.37, 0.71);
  l->predict(k, expected);
  const long before = g_allocations.load();
  p.predict(k, x, pp);
  EXPECT_EQ(g_allocations.load() - before, 0) << "Predictor::predict allocated";
  EXPECT_EQ(x, expected);
  // p is the cyclic map of z, so the predicted trajectory is exactly cyclic.
  EXPECT_LT((pp - f.setup->cyclic.toP(x.head(p.zDim()))).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(p.inRange(k));
  EXPECT_FALSE(p.inRange(Eigen::Vector2d(1.5, 0.7)));
}

INSTANTIATE_TEST_SUITE_P(AllKinds, ModelFileRoundTrip,
                         ::testing::Values("knn", "tree", "poly", "epssvr", "nusvr", "gpr"));

TEST(ModelFile, StepLayoutRoundTripsAndThePlannerPlansAWalkWithoutAllocating) {
  const Predictor p = Predictor::fromBytes(bytesFor("knn"), "test");
  EXPECT_EQ(p.info().step.single_support_ratio, 0.8);
  EXPECT_FALSE(p.info().step.least_squares);
  EXPECT_EQ(p.info().step.load_share_points, 6);
  EXPECT_EQ(p.info().step.gravity, 9.81);
  plan::Planner planner(p);
  EXPECT_EQ(planner.phases().numW(), p.wDim());
  const std::vector<gait::Task> steps = {{0.2, 0.6}, {0.4, 0.7}, {0.4, 0.7}, {0.6, 0.8}};
  planner.reserve(4, p.info().kt_max);
  planner.plan(steps);  // warm
  const long before = g_allocations.load();
  const plan::WalkPlan& w = planner.plan(steps);
  EXPECT_EQ(g_allocations.load() - before, 0) << "Planner::plan allocated";
  ASSERT_EQ(w.steps.size(), 4u);
  EXPECT_TRUE(w.steps[1].blended);
  EXPECT_FALSE(w.steps[2].blended);
  Eigen::VectorXd x(p.outputs()), pp(p.pDim());
  p.predict(Eigen::Vector2d(0.4, 0.7), x, pp);
  EXPECT_EQ(planner.gait(1).p, pp);  // each step's gait is the prediction
  EXPECT_EQ(planner.check(steps, true).size(), 0u);
  EXPECT_EQ(planner.check({{1.2, 0.7}}, false).size(), 1u);
  EXPECT_THROW(planner.check({{1.2, 0.7}}, true), std::invalid_argument);

  // A file without the layout still predicts, but a planner asks for it to be trained again.
  ModelInfo old = fixture().info;
  old.step = {};
  const std::unique_ptr<Learner> l = makeLearner(LearnerSpec{});
  l->fit(fixture().K, fixture().X);
  const Predictor q = Predictor::fromBytes(serializeModel(*l, old), "old");
  try {
    plan::Planner refused(q);
    FAIL() << "planned without a step layout";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("records no step layout"), std::string::npos) << e.what();
  }
}

void expectRefused(const std::string& bytes, const std::string& why) {
  try {
    Predictor::fromBytes(bytes, "test");
    FAIL() << "accepted; expected: " << why;
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}

TEST(ModelFile, CorruptTruncatedAndForeignFilesAreRefused) {
  const std::string good = bytesFor("poly");
  EXPECT_NO_THROW(Predictor::fromBytes(good));
  expectRefused("", "empty");
  expectRefused("hello, not a model", "not a gaitsweep model file");
  expectRefused(good.substr(0, good.size() / 2), "not a gaitsweep model file");
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x20;
  try {
    Predictor::fromBytes(flipped);
    FAIL() << "a flipped byte was accepted";
  } catch (const ModelFileError&) {
  }
}

TEST(ModelFile, WrongVersionAndInconsistentBodiesAreRefusedByName) {
  modelfile::ModelEnvelope env;
  ASSERT_TRUE(env.ParseFromString(bytesFor("knn")));
  modelfile::ModelEnvelope v2 = env;
  v2.set_format_version(2);
  expectRefused(v2.SerializeAsString(), "format version 2");
  // A body whose layout does not match its learner, with a valid checksum.
  modelfile::ModelBody body;
  ASSERT_TRUE(body.ParseFromString(env.body()));
  body.mutable_layout()->set_z_dim(100);
  modelfile::ModelEnvelope bad = env;
  bad.set_body(body.SerializeAsString());
  bad.set_body_fnv1a64(model::fnv1a64(bad.body()));
  expectRefused(bad.SerializeAsString(), "z_dim 100");
  ASSERT_TRUE(body.ParseFromString(env.body()));
  body.mutable_arrays(0)->add_data(1.0);
  bad.set_body(body.SerializeAsString());
  bad.set_body_fnv1a64(model::fnv1a64(bad.body()));
  expectRefused(bad.SerializeAsString(), "values for");
  ASSERT_TRUE(body.ParseFromString(env.body()));
  body.set_learner("forest");
  bad.set_body(body.SerializeAsString());
  bad.set_body_fnv1a64(model::fnv1a64(bad.body()));
  expectRefused(bad.SerializeAsString(), "unknown learner kind 'forest'");
}

TEST(ModelFile, CollocationsOfTheTrainingSamplesRoundTripAndTheNearestIsGiven) {
  const Fixture& f = fixture();
  LearnerSpec spec;
  spec.kind = "knn";
  const std::unique_ptr<Learner> l = makeLearner(spec);
  l->fit(f.K, f.X);
  ModelInfo info = f.info;
  info.collocations = {{0.0, 0.5, {0.25, 0.5}, {3, -7, 1200}}, {1.0, 0.98, {0.125}, {}}, {0.4, 0.74, {}, {-1}}};
  const Predictor p = Predictor::fromBytes(serializeModel(*l, info));
  ASSERT_EQ(p.info().collocations.size(), 3u);
  EXPECT_EQ(p.collocation({0.1, 0.52}), (std::vector<double>{0.25, 0.5}));
  EXPECT_EQ(p.collocation({0.9, 0.9}), (std::vector<double>{0.125}));
  EXPECT_TRUE(p.collocation({0.45, 0.74}).empty());
  // The nearest sample's record, with its active constraints (signs and all).
  ASSERT_NE(p.nearestSample({0.1, 0.52}), nullptr);
  EXPECT_EQ(p.nearestSample({0.1, 0.52})->active, (std::vector<int>{3, -7, 1200}));
  EXPECT_EQ(p.nearestSample({0.45, 0.74})->active, (std::vector<int>{-1}));
  EXPECT_TRUE(p.nearestSample({0.9, 0.9})->active.empty());
  // A file without them (older files) gives none.
  const Predictor old = Predictor::fromBytes(bytesFor("knn"));
  EXPECT_TRUE(old.collocation({0.1, 0.52}).empty());
  EXPECT_EQ(old.nearestSample({0.1, 0.52}), nullptr);
  // A time outside (0, 1) and a constraint encoded as 0 are refused by name.
  info.collocations = {{0.0, 0.5, {1.5}, {}}};
  expectRefused(serializeModel(*l, info), "collocation time");
  info.collocations = {{0.0, 0.5, {0.5}, {4, 0}}};
  expectRefused(serializeModel(*l, info), "active constraint is 0");
}

TEST(ModelFile, RobotAndProblemHashesAreChecked) {
  const Predictor p = Predictor::fromBytes(bytesFor("tree"));
  EXPECT_NO_THROW(p.checkRobot(fixture().setup->model.urdf_text));
  EXPECT_NO_THROW(p.checkProblem(fixture().cfg.text));
  EXPECT_THROW(p.checkRobot(fixture().setup->model.urdf_text + " "), ModelFileError);
  EXPECT_THROW(p.checkProblem("[sweep]\n"), ModelFileError);
}

}  // namespace
}  // namespace gaitsweep::learn
