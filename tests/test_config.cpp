// The TOML configuration: the shipped default, the built-in defaults, grid axes, and
// rejection of bad input with messages naming the table, key and value.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/model/model.hpp"

namespace gaitsweep {
namespace {

using config::Config;
using config::GridAxis;
using config::loadConfig;
using config::parseConfig;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

/// The smallest valid configuration.
const char* const kMinimal = "[robot]\nurdf = \"models/biped6.urdf\"\n";

/// The message of the std::invalid_argument that parseConfig() throws for `text` (with
/// source name "test.toml"); records a test failure when it does not throw, or throws
/// something else.
std::string configError(const std::string& text) {
  try {
    parseConfig(text, "/base", "test.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "parseConfig threw a non-invalid_argument exception: " << e.what();
    return "<wrong exception type>";
  } catch (...) {
    ADD_FAILURE() << "parseConfig threw a non-std exception";
    return "<wrong exception type>";
  }
  ADD_FAILURE() << "parseConfig did not throw";
  return "<no exception>";
}

// ---------------------------------------------------------------------------------------
// Valid configurations.

TEST(Config, DefaultTomlHasTheDocumentedValues) {
  const std::string source = GAITSWEEP_SOURCE_DIR;
  const Config c = loadConfig(source + "/configs/default.toml");
  EXPECT_EQ(c.path, source + "/configs/default.toml");
  EXPECT_FALSE(c.text.empty());

  // The URDF path resolves relative to the config file, to an existing file.
  EXPECT_EQ(std::filesystem::path(c.robot.urdf).lexically_normal(),
            std::filesystem::path(source + "/models/biped6.urdf").lexically_normal());
  EXPECT_TRUE(std::filesystem::is_regular_file(c.robot.urdf)) << c.robot.urdf;
  EXPECT_DOUBLE_EQ(c.robot.gravity, 9.81);

  EXPECT_EQ(c.spline.degree, 5);
  EXPECT_EQ(c.spline.control_points, 32);
  EXPECT_EQ(c.spline.cyclic_orders, 3);
  EXPECT_DOUBLE_EQ(c.problem.single_support_ratio, 0.8);
  EXPECT_DOUBLE_EQ(c.start.base_height, 0.0);
  EXPECT_DOUBLE_EQ(c.start.swing_apex, 0.08);
  EXPECT_EQ(c.start.fit_samples, 200);

  // Grid 4 x 3.
  EXPECT_DOUBLE_EQ(c.grid.ks.min, 0.0);
  EXPECT_DOUBLE_EQ(c.grid.ks.max, 1.2);
  EXPECT_EQ(c.grid.ks.points, 4);
  EXPECT_DOUBLE_EQ(c.grid.kt.min, 0.5);
  EXPECT_DOUBLE_EQ(c.grid.kt.max, 1.08);
  EXPECT_EQ(c.grid.kt.points, 3);
  EXPECT_EQ(c.grid.ks.values().size(), 4u);
  EXPECT_EQ(c.grid.kt.values().size(), 3u);
}

TEST(Config, AbsoluteConfigPathGivesAnAbsoluteUrdfPath) {
  const std::string dir = GAITSWEEP_SOURCE_DIR;
  const Config c = loadConfig(dir + "/configs/default.toml");
  const std::filesystem::path urdf(c.robot.urdf);
  EXPECT_TRUE(urdf.is_absolute()) << c.robot.urdf;
  EXPECT_EQ(urdf, std::filesystem::path(dir + "/models/biped6.urdf").lexically_normal());
  EXPECT_TRUE(std::filesystem::is_regular_file(urdf)) << c.robot.urdf;
}

TEST(Config, UrdfPathResolution) {
  EXPECT_EQ(parseConfig(kMinimal, "/base/configs").robot.urdf,
            "/base/configs/models/biped6.urdf");
  EXPECT_EQ(parseConfig("[robot]\nurdf = \"../m.urdf\"\n", "/base/configs").robot.urdf,
            "/base/m.urdf");
  EXPECT_EQ(parseConfig("[robot]\nurdf = \"/abs/m.urdf\"\n", "/base/configs").robot.urdf,
            "/abs/m.urdf");
}

TEST(Config, MissingTablesTakeTheDefaults) {
  const Config c = parseConfig(kMinimal, "/base");
  EXPECT_EQ(c.path, "");
  EXPECT_EQ(c.text, kMinimal);
  EXPECT_EQ(c.robot.urdf, "/base/models/biped6.urdf");
  EXPECT_DOUBLE_EQ(c.robot.gravity, 9.81);
  EXPECT_EQ(c.spline.degree, 5);
  EXPECT_EQ(c.spline.control_points, 32);
  EXPECT_EQ(c.spline.cyclic_orders, 3);
  EXPECT_DOUBLE_EQ(c.problem.single_support_ratio, 0.8);
  EXPECT_DOUBLE_EQ(c.start.base_height, 0.0);
  EXPECT_DOUBLE_EQ(c.start.swing_apex, 0.08);
  EXPECT_EQ(c.start.fit_samples, 200);
  EXPECT_DOUBLE_EQ(c.grid.ks.min, 0.0);
  EXPECT_DOUBLE_EQ(c.grid.ks.max, 1.2);
  EXPECT_EQ(c.grid.ks.points, 4);
  EXPECT_DOUBLE_EQ(c.grid.kt.min, 0.5);
  EXPECT_DOUBLE_EQ(c.grid.kt.max, 1.08);
  EXPECT_EQ(c.grid.kt.points, 3);
}

TEST(Config, PartialTablesKeepTheOtherDefaults) {
  const Config c = parseConfig(std::string(kMinimal) +
                                   "[spline]\ndegree = 7\n"
                                   "[sweep.grid]\nkt = { points = 1, min = 0.9, max = 0.9 }\n",
                               "/base");
  EXPECT_EQ(c.spline.degree, 7);
  EXPECT_EQ(c.spline.control_points, 32);
  EXPECT_EQ(c.spline.cyclic_orders, 3);
  EXPECT_EQ(c.grid.ks.points, 4);
  EXPECT_DOUBLE_EQ(c.grid.kt.min, 0.9);
  EXPECT_EQ(c.grid.kt.points, 1);
}

TEST(Config, IntegerIsAcceptedForAFloatKey) {
  const Config c = parseConfig(std::string(kMinimal) + "gravity = 10\n", "/base");
  EXPECT_DOUBLE_EQ(c.robot.gravity, 10.0);
}

// ---------------------------------------------------------------------------------------
// GridAxis::values().

TEST(GridAxis, ValuesAreEvenlySpacedIncludingTheEndpoints) {
  const std::vector<double> v = GridAxis{0.0, 1.2, 4}.values();
  ASSERT_EQ(v.size(), 4u);
  EXPECT_DOUBLE_EQ(v[0], 0.0);
  EXPECT_DOUBLE_EQ(v[1], 0.4);
  EXPECT_DOUBLE_EQ(v[2], 0.8);
  EXPECT_DOUBLE_EQ(v[3], 1.2);

  const std::vector<double> w = GridAxis{0.5, 1.08, 3}.values();
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0], 0.5);
  EXPECT_DOUBLE_EQ(w[1], 0.79);
  EXPECT_DOUBLE_EQ(w[2], 1.08);

  const std::vector<double> two = GridAxis{-1.0, 3.0, 2}.values();
  EXPECT_EQ(two, (std::vector<double>{-1.0, 3.0}));
}

TEST(GridAxis, SinglePointIsTheMinimum) {
  EXPECT_EQ((GridAxis{0.7, 0.7, 1}.values()), std::vector<double>{0.7});
  EXPECT_EQ((GridAxis{0.3, 0.9, 1}.values()), std::vector<double>{0.3});
}

// ---------------------------------------------------------------------------------------
// Rejections.

TEST(Config, UnknownKeyNamesTableAndKey) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[spline]\ndegre = 5\n"),
              AllOf(StartsWith("test.toml: "), HasSubstr("[spline] degre = 5"),
                    HasSubstr("unknown key"), HasSubstr("degree")));
}

TEST(Config, UnknownKeyInAGridAxisNamesTheAxis) {
  EXPECT_THAT(configError(std::string(kMinimal) +
                          "[sweep.grid]\nks = { min = 0.0, max = 1.0, point = 3 }\n"),
              AllOf(HasSubstr("[sweep.grid.ks] point = 3"), HasSubstr("unknown key")));
}

TEST(Config, UnknownTableIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[splines]\ndegree = 5\n"),
              AllOf(HasSubstr("splines"), HasSubstr("unknown key")));
}

TEST(Config, OutOfRangeValueNamesTableKeyAndValue) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\nsingle_support_ratio = 1.5\n"),
              AllOf(StartsWith("test.toml: "), HasSubstr("[problem] single_support_ratio = 1.5"),
                    HasSubstr("must be in [0.05, 0.95]")));
}

TEST(Config, DenseFeasibilityIsRequiredByDefaultAndItsKeysAreChecked) {
  const Config def = parseConfig(kMinimal, "/base");
  EXPECT_DOUBLE_EQ(def.problem.dense_tol, 1e-3);  // enforced by default
  EXPECT_FALSE(std::isfinite(parseConfig(std::string(kMinimal) + "[problem]\ndense_tol = inf\n", "/base").problem.dense_tol));
  EXPECT_EQ(def.problem.max_refinements, 3);
  const Config on = parseConfig(std::string(kMinimal) + "[problem]\ndense_tol = 1e-2\nmax_refinements = 5\n", "/base");
  EXPECT_DOUBLE_EQ(on.problem.dense_tol, 1e-2);
  EXPECT_EQ(on.problem.max_refinements, 5);
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\ndense_tol = -1\n"),
              AllOf(HasSubstr("[problem] dense_tol = -1"), HasSubstr("must be in [1e-9, 10], or inf (off)")));
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\ndense_tol = -inf\n"), HasSubstr("[problem] dense_tol"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\ndense_tol = nan\n"), HasSubstr("[problem] dense_tol"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\nmax_refinements = 21\n"),
              AllOf(HasSubstr("[problem] max_refinements = 21"), HasSubstr("[0, 20]")));
}

TEST(Config, TheLinearSolverIsCondensedByDefaultOrMumps) {
  EXPECT_EQ(parseConfig(kMinimal, "/base").problem.linear_solver, gaitsweep::gait::LinearSolver::kCondensed);
  EXPECT_EQ(parseConfig(std::string(kMinimal) + "[problem]\nlinear_solver = \"mumps\"\n", "/base").problem.linear_solver,
            gaitsweep::gait::LinearSolver::kMumps);
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\nlinear_solver = \"ma57\"\n"),
              AllOf(HasSubstr("[problem] linear_solver = \"ma57\""), HasSubstr("allowed: condensed, mumps")));
}

TEST(Config, HessianReuseDefaultsToOneHundredthAndIsChecked) {
  EXPECT_DOUBLE_EQ(parseConfig(kMinimal, "/base").problem.hessian_reuse, 1e-2);
  EXPECT_DOUBLE_EQ(parseConfig(std::string(kMinimal) + "[problem]\nhessian_reuse = 0\n", "/base").problem.hessian_reuse,
                   0.0);
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\nhessian_reuse = -0.1\n"),
              AllOf(HasSubstr("[problem] hessian_reuse = -0.1"), HasSubstr("must be in [0, 1]")));
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\nhessian_reuse = \"yes\"\n"),
              HasSubstr("[problem] hessian_reuse"));
}

TEST(Config, OutOfRangeIntegerNamesTheRange) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[spline]\ndegree = 12\n"),
              AllOf(HasSubstr("[spline] degree = 12"), HasSubstr("must be an integer in [3, 9]")));
}

TEST(Config, WrongTypeIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[spline]\ndegree = \"five\"\n"),
              AllOf(HasSubstr("[spline] degree = "), HasSubstr("five"),
                    HasSubstr("must be an integer")));
}

TEST(Config, FloatForAnIntegerKeyIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[spline]\ndegree = 5.0\n"),
              AllOf(HasSubstr("[spline] degree = 5"), HasSubstr("must be an integer")));
}

TEST(Config, StringForANumberKeyIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[problem]\nsingle_support_ratio = \"high\"\n"),
              AllOf(HasSubstr("[problem] single_support_ratio = "), HasSubstr("high"),
                    HasSubstr("must be a number")));
}

TEST(Config, GridAxisMaxBelowMinIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) +
                          "[sweep.grid]\nks = { min = 1.0, max = 0.5, points = 3 }\n"),
              AllOf(HasSubstr("[sweep.grid.ks] max = 0.5"), HasSubstr("must be >= min = 1")));
}

TEST(Config, GridAxisWithSeveralPointsOnAnEmptyRangeIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) +
                          "[sweep.grid]\nkt = { min = 0.8, max = 0.8, points = 3 }\n"),
              AllOf(HasSubstr("[sweep.grid.kt] points = 3"), HasSubstr("min == max")));
}

TEST(Config, GridAxisOutOfRangeIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) +
                          "[sweep.grid]\nkt = { min = 0.0, max = 1.0, points = 3 }\n"),
              AllOf(HasSubstr("[sweep.grid.kt] min = 0"), HasSubstr("must be in [0.3, 2]")));
  // The grid is the task space a solve accepts: a stride beyond it would fail every task.
  EXPECT_THAT(configError(std::string(kMinimal) + "[sweep.grid]\nks = { min = 0.0, max = 2.0, points = 3 }\n"),
              AllOf(HasSubstr("[sweep.grid.ks] max = 2"), HasSubstr("must be in [0, 1.5]")));
}

TEST(Config, SyntaxErrorReportsSourceLineAndColumn) {
  // Line 4, "degree = = 5": the second '=' (column 10) is where a value was expected.
  const std::string text = std::string(kMinimal) + "[spline]\ndegree = = 5\n";
  const std::string message = configError(text);
  EXPECT_THAT(message, StartsWith("test.toml:4:"));
  EXPECT_THAT(message, StartsWith("test.toml:4:10: "));
}

TEST(Config, SyntaxErrorInAFileNamesTheFile) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / "gaitsweep_test_config_syntax.toml";
  {
    std::ofstream out(file);
    out << "[robot\nurdf = \"x.urdf\"\n";
  }
  try {
    loadConfig(file.string());
    ADD_FAILURE() << "loadConfig did not throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), StartsWith(file.string() + ":1:"));
  }
  std::filesystem::remove(file);
}

TEST(Config, CyclicOrdersAboveDegreeIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) + "[spline]\ndegree = 3\ncyclic_orders = 4\n"),
              AllOf(HasSubstr("[spline] cyclic_orders = 4"),
                    HasSubstr("must not exceed degree = 3")));
}

TEST(Config, TooFewControlPointsIsRejected) {
  EXPECT_THAT(configError(std::string(kMinimal) +
                          "[spline]\ndegree = 9\ncyclic_orders = 5\ncontrol_points = 9\n"),
              AllOf(HasSubstr("[spline] control_points = 9"), HasSubstr("at least degree + 1")));
}

TEST(Config, MissingRobotUrdfIsRejected) {
  EXPECT_THAT(configError("[spline]\ndegree = 5\n"),
              AllOf(HasSubstr("[robot] urdf"), HasSubstr("URDF file is required")));
  EXPECT_THAT(configError("[robot]\ngravity = 9.81\n"),
              AllOf(HasSubstr("[robot] urdf"), HasSubstr("URDF file is required")));
  EXPECT_THAT(configError("[robot]\nurdf = \"\"\n"), HasSubstr("[robot] urdf"));
}

TEST(Config, MissingFileNamesThePath) {
  try {
    loadConfig("does/not/exist.toml");
    FAIL() << "loadConfig did not throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("does/not/exist.toml"), HasSubstr("cannot read")));
  }
}

}  // namespace
}  // namespace gaitsweep

namespace {

TEST(ShippedConfigs, PaperGridsHave242PointsForBothCosts) {
  for (const char* name : {"configs/paper.toml", "configs/paper-torque.toml"}) {
    const gaitsweep::config::Config c =
        gaitsweep::config::loadConfig(std::string(GAITSWEEP_SOURCE_DIR) + "/" + name);
    EXPECT_EQ(c.grid.ks.points * c.grid.kt.points, 242) << name;
    EXPECT_DOUBLE_EQ(c.grid.ks.max, 1.2) << name;
    EXPECT_DOUBLE_EQ(c.grid.kt.min, 0.5) << name;
    EXPECT_DOUBLE_EQ(c.grid.kt.max, 1.08) << name;
  }
  EXPECT_EQ(gaitsweep::config::loadConfig(std::string(GAITSWEEP_SOURCE_DIR) + "/configs/paper-torque.toml")
                .sweep.cost,
            gaitsweep::gait::Cost::kTorque);
}

TEST(ShippedConfigs, SweepKeysAreValidated) {
  const std::string base = "[robot]\nurdf = \"x.urdf\"\n[sweep]\n";
  EXPECT_THROW(gaitsweep::config::parseConfig(base + "solver = \"magic\"\n", "."), std::invalid_argument);
  EXPECT_THROW(gaitsweep::config::parseConfig(base + "max_attempts = 0\n", "."), std::invalid_argument);
  EXPECT_THROW(gaitsweep::config::parseConfig(base + "cost = \"energy\"\n", "."), std::invalid_argument);
  EXPECT_EQ(gaitsweep::config::parseConfig(base + "solver = \"synthetic\"\n", ".").sweep.solver, "synthetic");
}

}  // namespace

namespace gaitsweep {
namespace {

TEST(RolloutConfig, TheDefaultTomlSpellsOutTheBuiltInDefaults) {
  const Config c = loadConfig(std::string(GAITSWEEP_SOURCE_DIR) + "/configs/default.toml");
  EXPECT_EQ(config::rolloutToml(c.rollout), config::rolloutToml(sim::RolloutOptions{}));
  EXPECT_EQ(c.validation.off_grid_points, 10);
  EXPECT_TRUE(c.validation.predicted);
}

TEST(RolloutConfig, KeysAreReadAndCheckedNamingTheTable) {
  const Config c = parseConfig(std::string(kMinimal) +
                                   "[rollout]\nsteps = 4\nintegrator = \"semi_explicit_euler2\"\naccuracy = 1e-2\n"
                                   "[rollout.contact]\nstiffness = 2e6\n[rollout.controller]\njoint_kp = [1, 2, 3]\n"
                                   "balance = false\nanchor = \"plan\"\n[rollout.thresholds]\nwalk_slip_m = 0.05\n",
                               "/base", "test.toml");
  EXPECT_EQ(c.rollout.steps, 4);
  EXPECT_EQ(c.rollout.integrator, sim::Integrator::kSemiExplicitEuler2);
  EXPECT_EQ(c.rollout.contact.stiffness, 2e6);
  EXPECT_EQ(c.rollout.controller.kp, (std::array<double, 3>{1, 2, 3}));
  EXPECT_FALSE(c.rollout.controller.balance);
  EXPECT_EQ(c.rollout.controller.anchor, sim::Anchor::kPlan);
  EXPECT_EQ(parseConfig(kMinimal, "/base", "test.toml").rollout.controller.anchor, sim::Anchor::kStanceFoot);
  EXPECT_EQ(c.rollout.thresholds.walk_slip_m, 0.05);
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.controller]\nanchor = \"world\"\n"),
              AllOf(HasSubstr("[rollout.controller] anchor = \"world\""), HasSubstr("stance_foot, plan")));
  // The contact model and its keys.
  const Config stribeck = parseConfig(std::string(kMinimal) +
                                          "[rollout.contact]\nmodel = \"stribeck\"\nfriction_stiffness = 2e5\n"
                                          "friction_damping = 800\nfriction_update_s = 5e-4\n",
                                      "/base", "test.toml");
  EXPECT_EQ(stribeck.rollout.contact.model, sim::ContactModel::kStribeck);
  EXPECT_EQ(stribeck.rollout.contact.friction_stiffness, 2e5);
  EXPECT_EQ(stribeck.rollout.contact.friction_damping, 800.0);
  EXPECT_EQ(stribeck.rollout.contact.friction_update_s, 5e-4);
  EXPECT_EQ(parseConfig(kMinimal, "/base", "test.toml").rollout.contact.model, sim::ContactModel::kAnchored);
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.contact]\nmodel = \"coulomb\"\n"),
              AllOf(HasSubstr("[rollout.contact] model = \"coulomb\""), HasSubstr("anchored, stribeck")));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.contact]\nfriction_damping = -1\n"),
              HasSubstr("[rollout.contact] friction_damping = -1: must be in [0, 1e6] N s/m"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.contact]\nfriction_update_s = 0.1\n"),
              HasSubstr("[rollout.contact] friction_update_s = 0.1: must be in [1e-5, 0.01] s"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout]\nintegrator = \"euler\"\n"),
              AllOf(HasSubstr("[rollout] integrator = \"euler\""), HasSubstr("semi_explicit_euler2")));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.controller]\njoint_kp = [1, 2]\n"),
              HasSubstr("[rollout.controller] joint_kp = [ 1, 2 ]: must be an array of 3 numbers"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.contact]\nmu_static = 0.5\nmu_dynamic = 0.7\n"),
              HasSubstr("[rollout.contact] mu_dynamic = 0.7: must not exceed mu_static = 0.5"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout]\nmax_step_s = 0.005\n"),
              HasSubstr("must not exceed the control period"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[rollout.thresholds]\nfall_pitch = 1\n"),
              HasSubstr("[rollout.thresholds] fall_pitch = 1: unknown key"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[validation]\noff_grid_points = -1\n"),
              HasSubstr("[validation] off_grid_points = -1"));
}

TEST(RolloutConfig, TheCanonicalTomlRoundTripsAndItsHashFollowsTheSettings) {
  sim::RolloutOptions o;
  o.accuracy = 1.0 / 30.0;
  o.controller.base_kp = {1.5, 2.25, 1e-7};
  o.integrator = sim::Integrator::kRungeKutta3;
  const sim::RolloutOptions back = config::parseRolloutToml(config::rolloutToml(o), "canonical");
  EXPECT_EQ(config::rolloutToml(back), config::rolloutToml(o));
  EXPECT_EQ(back.accuracy, o.accuracy) << "full precision";
  EXPECT_EQ(config::rolloutSettingsHash(back), config::rolloutSettingsHash(o));
  o.steps = 11;
  EXPECT_NE(config::rolloutSettingsHash(back), config::rolloutSettingsHash(o));
  sim::RolloutOptions at_plan;
  at_plan.controller.anchor = sim::Anchor::kPlan;
  EXPECT_EQ(config::parseRolloutToml(config::rolloutToml(at_plan), "canonical").controller.anchor, sim::Anchor::kPlan);
  EXPECT_NE(config::rolloutSettingsHash(at_plan), config::rolloutSettingsHash(sim::RolloutOptions{}));
  sim::RolloutOptions stribeck;
  stribeck.contact.model = sim::ContactModel::kStribeck;
  stribeck.contact.friction_damping = 123.5;
  const sim::RolloutOptions stribeck_back = config::parseRolloutToml(config::rolloutToml(stribeck), "canonical");
  EXPECT_EQ(stribeck_back.contact.model, sim::ContactModel::kStribeck);
  EXPECT_EQ(stribeck_back.contact.friction_damping, 123.5);
  EXPECT_NE(config::rolloutSettingsHash(stribeck), config::rolloutSettingsHash(sim::RolloutOptions{}));
  EXPECT_THROW(config::parseRolloutToml("[problem]\ntol = 1e-3\n", "x"), std::invalid_argument);
  // An empty text (a settings row that is missing) is refused, not read as the oldest settings.
  EXPECT_THROW(config::parseRolloutToml("", "x"), std::invalid_argument);
}

TEST(RolloutConfig, SettingsStoredBeforeAKeyExistedKeepTheirMeaning) {
  // A database's rollout_settings (and the assignments of its pending rollouts) hold the
  // canonical text of their time: without `model` it was Simbody's regularized friction,
  // without `anchor` the planned footholds. Parsed today, they run the physics their hash names.
  const sim::RolloutOptions old = config::parseRolloutToml(
      "[rollout]\nsteps = 10\n[rollout.contact]\ndissipation = 1.0\n[rollout.controller]\nbalance = true\n", "stored");
  EXPECT_EQ(old.contact.model, sim::ContactModel::kStribeck);
  EXPECT_EQ(old.controller.anchor, sim::Anchor::kPlan);
  EXPECT_EQ(old.contact.dissipation, 1.0);
  // Today's canonical text names both, so it parses back to today's defaults.
  const sim::RolloutOptions now = config::parseRolloutToml(config::rolloutToml(sim::RolloutOptions{}), "canonical");
  EXPECT_EQ(now.contact.model, sim::ContactModel::kAnchored);
  EXPECT_EQ(now.controller.anchor, sim::Anchor::kStanceFoot);
  // A user's config file is not a stored text: there the defaults apply.
  EXPECT_EQ(parseConfig(std::string(kMinimal) + "[rollout.contact]\ndissipation = 1.0\n", "/base", "t.toml").rollout.contact.model,
            sim::ContactModel::kAnchored);
}

TEST(RolloutConfig, TheSweepsIdentityLeavesRolloutAndValidationOut) {
  const std::string base = std::string(kMinimal) + "[sweep]\ncost = \"torque\"\n";
  const std::string with = base + "\n[rollout]\nsteps = 3\n\n[rollout.contact]\nstiffness = 1e7\n[validation]\nseed = 4\n";
  EXPECT_EQ(model::problemHash(with), model::problemHash(base));
  EXPECT_EQ(model::problemHash(base), model::hashHex(base)) << "a text without them hashes as before";
  EXPECT_NE(model::problemHash(with + "[problem]\ntol = 1e-5\n"), model::problemHash(base));
  EXPECT_NE(model::problemHash(std::string(kMinimal) + "[sweep]\ncost = \"velocity\"\n"), model::problemHash(base));
}

TEST(Config, SeedingRoundsAreCheckedAndOutsideTheSweepsIdentity) {
  const Config off = parseConfig(kMinimal, "/base");
  EXPECT_FALSE(off.sweep.seeding.enabled());
  EXPECT_DOUBLE_EQ(off.sweep.seeding.min_gain, 1e-3);
  const std::string seeded = std::string(kMinimal) + "[sweep.seeding]\nrounds = 3\nmin_gain = 0.01\n";
  const Config on = parseConfig(seeded, "/base");
  EXPECT_TRUE(on.sweep.seeding.enabled());
  EXPECT_EQ(on.sweep.seeding.rounds, 3);
  EXPECT_DOUBLE_EQ(on.sweep.seeding.min_gain, 0.01);
  EXPECT_THAT(configError(std::string(kMinimal) + "[sweep.seeding]\nrounds = -1\n"),
              HasSubstr("[sweep.seeding] rounds = -1"));
  EXPECT_THAT(configError(std::string(kMinimal) + "[sweep.seeding]\nmin_gain = 0.9\n"),
              AllOf(HasSubstr("[sweep.seeding] min_gain = 0.9"), HasSubstr("must be in [0, 0.5]")));
  EXPECT_THAT(configError(std::string(kMinimal) + "[sweep.seeding]\nround = 2\n"), HasSubstr("unknown key"));
  EXPECT_EQ(model::problemHash(kMinimal), model::problemHash(seeded)) << "seeding only adds refine tasks";
}

}  // namespace
}  // namespace gaitsweep
