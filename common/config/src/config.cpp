#include "gaitsweep/config/config.hpp"
#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/model/model.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <toml++/toml.h>

namespace gaitsweep::config {
namespace {

/// Reads typed values from one TOML table, remembering which keys were used so that
/// unknown (misspelt) keys can be reported.
class Table {
 public:
  Table(const toml::table* t, std::string name, std::string source)
      : table_(t), name_(std::move(name)), source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& allowed) const {
    if (name_.empty())  // top level: a table or key outside the known tables
      throw std::invalid_argument(source_ + ": [" + key + "]: " + allowed);
    throw std::invalid_argument(source_ + ": [" + name_ + "] " + key + " = " + value + ": " +
                                allowed);
  }

  double number(const std::string& key, double fallback, double lo, double hi,
                const std::string& allowed) {
    used_.insert(key);
    if (!table_) return fallback;
    const toml::node* node = table_->get(key);
    if (!node) return fallback;
    const auto v = node->value<double>();
    if (!v) fail(key, describe(*node), "must be a number; " + allowed);
    if (!std::isfinite(*v) || *v < lo || *v > hi) fail(key, format(*v), allowed);
    return *v;
  }

  /// As number(), and also +inf (TOML `inf`): a bound that is switched off.
  double numberOrInf(const std::string& key, double fallback, double lo, double hi, const std::string& allowed) {
    if (table_)
      if (const toml::node* node = table_->get(key))
        if (const auto v = node->value<double>(); v && std::isinf(*v) && *v > 0) {
          used_.insert(key);
          return *v;
        }
    return number(key, fallback, lo, hi, allowed);
  }

  int integer(const std::string& key, int fallback, int lo, int hi) {
    used_.insert(key);
    if (!table_) return fallback;
    const toml::node* node = table_->get(key);
    if (!node) return fallback;
    const auto v = node->value_exact<int64_t>();
    const std::string allowed =
        "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v) fail(key, describe(*node), allowed);
    if (*v < lo || *v > hi) fail(key, std::to_string(*v), allowed);
    return static_cast<int>(*v);
  }

  /// An array of three numbers, each in [lo, hi].
  std::array<double, 3> numbers3(const std::string& key, const std::array<double, 3>& fallback, double lo, double hi,
                                 const std::string& allowed) {
    used_.insert(key);
    if (!table_) return fallback;
    const toml::node* node = table_->get(key);
    if (!node) return fallback;
    const toml::array* a = node->as_array();
    if (!a || a->size() != 3) fail(key, describe(*node), "must be an array of 3 numbers; " + allowed);
    std::array<double, 3> out{};
    for (int i = 0; i < 3; ++i) {
      const auto v = (*a)[i].value<double>();
      if (!v || !std::isfinite(*v) || *v < lo || *v > hi) fail(key, describe(*node), allowed);
      out[i] = *v;
    }
    return out;
  }

  std::string string(const std::string& key, const std::string& fallback) {
    used_.insert(key);
    if (!table_) return fallback;
    const toml::node* node = table_->get(key);
    if (!node) return fallback;
    const auto v = node->value_exact<std::string>();
    if (!v) fail(key, describe(*node), "must be a string");
    return *v;
  }

  bool boolean(const std::string& key, bool fallback) {
    used_.insert(key);
    if (!table_) return fallback;
    const toml::node* node = table_->get(key);
    if (!node) return fallback;
    const auto v = node->value_exact<bool>();
    if (!v) fail(key, describe(*node), "must be true or false");
    return *v;
  }

  const toml::table* subtable(const std::string& key) {
    used_.insert(key);
    if (!table_) return nullptr;
    const toml::node* node = table_->get(key);
    if (!node) return nullptr;
    if (!node->is_table()) fail(key, describe(*node), "must be a table");
    return node->as_table();
  }

  /// Fails on any key that was never asked for.
  void rejectUnknown() const {
    if (!table_) return;
    for (const auto& [key, node] : *table_) {
      const std::string k(key.str());
      if (!used_.count(k)) {
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        fail(k, describe(node), "unknown key; known keys: " + known);
      }
    }
  }

  static std::string format(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  static std::string describe(const toml::node& node) {
    std::ostringstream s;
    node.visit([&s](auto&& v) { s << v; });
    return s.str();
  }

 private:
  const toml::table* table_;
  std::string name_;
  std::string source_;
  std::set<std::string> used_;
};

GridAxis readAxis(Table& grid, const std::string& key, GridAxis fallback, double lo, double hi,
                  const std::string& source) {
  Table axis(grid.subtable(key), "sweep.grid." + key, source);
  const std::string range = "must be in [" + Table::format(lo) + ", " + Table::format(hi) + "]";
  GridAxis a;
  a.min = axis.number("min", fallback.min, lo, hi, range);
  a.max = axis.number("max", fallback.max, lo, hi, range);
  a.points = axis.integer("points", fallback.points, 1, 10000);
  axis.rejectUnknown();
  if (a.max < a.min) axis.fail("max", Table::format(a.max), "must be >= min = " + Table::format(a.min));
  if (a.points > 1 && a.max == a.min)
    axis.fail("points", std::to_string(a.points), "must be 1 when min == max");
  return a;
}

}  // namespace

std::vector<double> GridAxis::values() const {
  std::vector<double> v(points);
  for (int i = 0; i < points; ++i)
    v[i] = points == 1 ? min : min + (max - min) * static_cast<double>(i) / (points - 1);
  return v;
}

namespace {

void readRobot(Table& top, const std::string& base_dir, const std::string& source_name, Config& c) {
  Table robot(top.subtable("robot"), "robot", source_name);
  const std::string urdf = robot.string("urdf", "");
  if (urdf.empty()) robot.fail("urdf", "\"\"", "the robot's URDF file is required");
  const std::filesystem::path urdf_path(urdf);
  c.robot.urdf = urdf_path.is_absolute() ? urdf
                                         : (std::filesystem::path(base_dir) / urdf_path)
                                               .lexically_normal()
                                               .string();
  c.robot.gravity = robot.number("gravity", 9.81, 0.1, 100.0, "must be in [0.1, 100] m/s^2");
  robot.rejectUnknown();
}

void readSpline(Table& top, const std::string& source_name, Config& c) {
  Table spline(top.subtable("spline"), "spline", source_name);
  c.spline.degree = spline.integer("degree", 5, 3, 9);
  c.spline.control_points = spline.integer("control_points", 32, 8, 200);
  c.spline.cyclic_orders = spline.integer("cyclic_orders", 3, 3, 5);
  spline.rejectUnknown();
  if (c.spline.cyclic_orders > c.spline.degree)
    spline.fail("cyclic_orders", std::to_string(c.spline.cyclic_orders),
                "must not exceed degree = " + std::to_string(c.spline.degree));
  if (c.spline.control_points < 2 * c.spline.cyclic_orders + 1 ||
      c.spline.control_points < c.spline.degree + 1)
    spline.fail("control_points", std::to_string(c.spline.control_points),
                "must be at least degree + 1 and 2 * cyclic_orders + 1");
}

/// A named choice ("split", "hessian", "cost"): parse(value), or fail naming what is allowed.
template <class Parse>
auto choice(Table& table, const std::string& key, const std::string& fallback, const char* allowed, Parse parse)
    -> decltype(parse(std::string())) {
  const std::string value = table.string(key, fallback);
  try {
    return parse(value);
  } catch (const std::invalid_argument&) {
    table.fail(key, "\"" + value + "\"", std::string("allowed: ") + allowed);
  }
}

void readProblem(Table& top, const std::string& source_name, Config& c) {
  Table problem(top.subtable("problem"), "problem", source_name);
  gait::ProblemOptions& p = c.problem;
  const gait::ProblemOptions d;
  p.single_support_ratio = problem.number("single_support_ratio", d.single_support_ratio, 0.05,
                                          0.95, "must be in [0.05, 0.95]");
  p.collocation_single = problem.integer("collocation_single", d.collocation_single, 4, 1000);
  p.collocation_double = problem.integer("collocation_double", d.collocation_double, 1, 1000);
  p.planted_every = problem.integer("planted_every", d.planted_every, 1, 1000);
  if (p.collocation_double % p.planted_every != 0)
    problem.fail("planted_every", std::to_string(p.planted_every),
                 "must divide collocation_double = " + std::to_string(p.collocation_double));
  p.split = choice(problem, "split", gait::splitName(d.split), "load_share, least_squares", gait::parseSplit);
  p.load_share_points = problem.integer("load_share_points", d.load_share_points, 3, 50);
  p.friction = problem.number("friction", d.friction, 0.01, 5.0, "must be in [0.01, 5]");
  p.zmp_margin = problem.number("zmp_margin", d.zmp_margin, 0.0, 0.1, "must be in [0, 0.1] m");
  p.min_normal_force =
      problem.number("min_normal_force", d.min_normal_force, 0.0, 1e4, "must be in [0, 1e4] N");
  p.limit_margin =
      problem.number("limit_margin", d.limit_margin, 0.0, 0.45, "must be in [0, 0.45]");
  p.max_base_pitch =
      problem.number("max_base_pitch", d.max_base_pitch, 0.0, 1.5, "must be in [0, 1.5] rad");
  p.min_base_height = problem.number("min_base_height", d.min_base_height, 0.0, 3.0,
                                     "must be in [0, 3] m (0: no bound)");
  p.clearance_height =
      problem.number("clearance_height", d.clearance_height, 0.0, 0.5, "must be in [0, 0.5] m");
  p.clearance_window =
      problem.number("clearance_window", d.clearance_window, 0.0, 1.0, "must be in [0, 1]");
  p.clearance_jerk = problem.number("clearance_jerk", d.clearance_jerk, 0.0, 1e4, "must be in [0, 1e4] m/s^3");
  p.tol = problem.number("tol", d.tol, 1e-12, 1e-2, "must be in [1e-12, 1e-2]");
  p.constr_viol_tol =
      problem.number("constr_viol_tol", d.constr_viol_tol, 1e-12, 1e-2, "must be in [1e-12, 1e-2]");
  p.refine_tol = problem.number("refine_tol", d.refine_tol, 1e-14, 1e-2, "must be in [1e-14, 1e-2]");
  p.max_iter = problem.integer("max_iter", d.max_iter, 1, 100000);
  p.lbfgs_memory = problem.integer("lbfgs_memory", d.lbfgs_memory, 1, 500);
  p.hessian = choice(problem, "hessian", gait::hessianName(d.hessian), "limited-memory, finite-difference",
                     gait::parseHessian);
  p.linear_solver = choice(problem, "linear_solver", gait::linearSolverName(d.linear_solver), "condensed, mumps",
                           gait::parseLinearSolver);
  p.hessian_reuse = problem.number("hessian_reuse", d.hessian_reuse, 0.0, 1.0, "must be in [0, 1]");
  p.max_seconds =
      problem.number("max_seconds", d.max_seconds, 0.01, 1e6, "must be in [0.01, 1e6] s");
  p.print_level = problem.integer("print_level", d.print_level, 0, 12);
  p.dense_dt = problem.number("dense_dt", d.dense_dt, 1e-5, 0.05, "must be in [1e-5, 0.05] s");
  p.dense_tol = problem.numberOrInf("dense_tol", d.dense_tol, 1e-9, 10.0, "must be in [1e-9, 10], or inf (off)");
  p.max_refinements = problem.integer("max_refinements", d.max_refinements, 0, 20);
  problem.rejectUnknown();
}

void readStart(Table& top, const std::string& source_name, Config& c) {
  Table start(top.subtable("start"), "start", source_name);
  const gait::StartOptions ds;
  c.start.base_height = start.number("base_height", ds.base_height, 0.0, 2.0,
                                     "must be in [0, 2] m (0 chooses it from the stride)");
  c.start.swing_apex = start.number("swing_apex", ds.swing_apex, 0.0, 0.5, "must be in [0, 0.5] m");
  c.start.fit_samples = start.integer("fit_samples", ds.fit_samples, 50, 100000);
  c.start.noise = start.number("noise", ds.noise, 0.0, 1.0, "must be in [0, 1] rad");
  c.start.noise_modes = start.integer("noise_modes", ds.noise_modes, 1, 20);
  start.rejectUnknown();
}

void readAdaptive(Table& sweep, const std::string& source_name, Config& c) {
  Table t(sweep.subtable("adaptive"), "sweep.adaptive", source_name);
  const AdaptiveOptions d;
  AdaptiveOptions& a = c.sweep.adaptive;
  a.rounds = t.integer("rounds", d.rounds, 0, 1000);
  a.points_per_round = t.integer("points_per_round", d.points_per_round, 1, 10000);
  a.budget_points = t.integer("budget_points", d.budget_points, 0, 1000000);
  a.target_violation = t.number("target_violation", d.target_violation, 0.0, 1e3,
                                "must be in [0, 1000] (0: no target)");
  a.criterion = t.string("criterion", d.criterion);
  if (a.criterion != "variance" && a.criterion != "cv_error" && a.criterion != "violation" &&
      a.criterion != "violation_distance")
    t.fail("criterion", "\"" + a.criterion + "\"", "allowed: variance, cv_error, violation, violation_distance");
  a.learner = t.string("learner", d.learner);
  if (a.learner != "knn" && a.learner != "tree" && a.learner != "poly" && a.learner != "epssvr" &&
      a.learner != "nusvr" && a.learner != "gpr")
    t.fail("learner", "\"" + a.learner + "\"", "allowed: knn, tree, poly, epssvr, nusvr, gpr");
  a.neighbors = t.integer("neighbors", d.neighbors, 1, 100);
  if (a.criterion == "variance" && a.learner != "gpr")
    t.fail("criterion", "\"variance\"", "needs learner = \"gpr\" (the only learner with a predictive variance)");
  a.candidates = t.integer("candidates", d.candidates, 1, 100000);
  a.min_spacing = t.number("min_spacing", d.min_spacing, 0.0, 0.5,
                           "must be in [0, 0.5] (a distance in the task box scaled to the unit square; 0: derived)");
  const int grid_points = c.grid.ks.points * c.grid.kt.points;
  if (a.enabled() && a.budget_points > 0 && a.budget_points <= grid_points)
    t.fail("budget_points", std::to_string(a.budget_points),
           "must exceed the initial grid's " + std::to_string(grid_points) + " points (or be 0: no cap)");
  t.rejectUnknown();
}

void readSeeding(Table& sweep, const std::string& source_name, Config& c) {
  Table t(sweep.subtable("seeding"), "sweep.seeding", source_name);
  const SeedingOptions d;
  SeedingOptions& s = c.sweep.seeding;
  s.rounds = t.integer("rounds", d.rounds, 0, 100);
  s.min_gain = t.number("min_gain", d.min_gain, 0.0, 0.5, "must be in [0, 0.5] (a fraction of the point's best cost)");
  t.rejectUnknown();
}

void readSweep(Table& top, const std::string& source_name, Config& c) {
  Table sweep(top.subtable("sweep"), "sweep", source_name);
  c.sweep.cost = choice(sweep, "cost", "velocity", "velocity, torque", gait::parseCost);
  c.sweep.starts_per_point = sweep.integer("starts_per_point", 2, 1, 10000);
  c.sweep.seed = static_cast<std::uint64_t>(sweep.integer("seed", 1, 0, 2147483647));
  c.sweep.max_attempts = sweep.integer("max_attempts", 3, 1, 1000);
  c.sweep.solver = sweep.string("solver", "ipopt");
  if (c.sweep.solver != "ipopt" && c.sweep.solver != "synthetic")
    sweep.fail("solver", "\"" + c.sweep.solver + "\"", "allowed: ipopt, synthetic");
  c.sweep.synthetic_seconds =
      sweep.number("synthetic_seconds", 0.0, 0.0, 3600.0, "must be in [0, 3600] s");
  c.sweep.heartbeat_seconds =
      sweep.number("heartbeat_seconds", 1.0, 0.01, 60.0, "must be in [0.01, 60] s");
  c.sweep.liveness = sweep.integer("liveness", 3, 1, 100);
  Table grid(sweep.subtable("grid"), "sweep.grid", source_name);
  // The task space every solve accepts (a grid beyond it would fail every task).
  c.grid.ks = readAxis(grid, "ks", c.grid.ks, gait::kKsMin, gait::kKsMax, source_name);
  c.grid.kt = readAxis(grid, "kt", c.grid.kt, gait::kKtMin, gait::kKtMax, source_name);
  grid.rejectUnknown();
  readAdaptive(sweep, source_name, c);
  readSeeding(sweep, source_name, c);
  sweep.rejectUnknown();
}

void readRollout(Table& top, const std::string& source_name, Config& c) {
  Table rollout(top.subtable("rollout"), "rollout", source_name);
  const sim::RolloutOptions d;
  sim::RolloutOptions& r = c.rollout;
  r.steps = rollout.integer("steps", d.steps, 1, 1000);
  r.integrator = choice(rollout, "integrator", sim::integratorName(d.integrator),
                        "rkm, rk3, rkf, semi_explicit_euler2, verlet", sim::parseIntegrator);
  r.accuracy = rollout.number("accuracy", d.accuracy, 1e-12, 0.1, "must be in [1e-12, 0.1]");
  r.max_step_s = rollout.number("max_step_s", d.max_step_s, 0.0, 0.1,
                                "must be in [0, 0.1] s (0: the control period)");

  Table contact(rollout.subtable("contact"), "rollout.contact", source_name);
  const sim::ContactOptions dc;
  r.contact.model = choice(contact, "model", sim::contactModelName(dc.model), "anchored, stribeck",
                           sim::parseContactModel);
  r.contact.stiffness = contact.number("stiffness", dc.stiffness, 1e3, 1e10, "must be in [1e3, 1e10] N/m");
  r.contact.dissipation = contact.number("dissipation", dc.dissipation, 0.0, 100.0, "must be in [0, 100] s/m");
  r.contact.mu_static = contact.number("mu_static", dc.mu_static, 0.0, 5.0, "must be in [0, 5]");
  r.contact.mu_dynamic = contact.number("mu_dynamic", dc.mu_dynamic, 0.0, 5.0, "must be in [0, 5]");
  r.contact.mu_viscous = contact.number("mu_viscous", dc.mu_viscous, 0.0, 100.0, "must be in [0, 100] s/m");
  r.contact.transition_velocity = contact.number("transition_velocity", dc.transition_velocity, 1e-5, 1.0,
                                                 "must be in [1e-5, 1] m/s");
  r.contact.friction_stiffness = contact.number("friction_stiffness", dc.friction_stiffness, 1e2, 1e9,
                                                "must be in [1e2, 1e9] N/m");
  r.contact.friction_damping = contact.number("friction_damping", dc.friction_damping, 0.0, 1e6,
                                              "must be in [0, 1e6] N s/m");
  r.contact.friction_update_s = contact.number("friction_update_s", dc.friction_update_s, 1e-5, 0.01,
                                               "must be in [1e-5, 0.01] s");
  contact.rejectUnknown();
  if (r.contact.mu_dynamic > r.contact.mu_static)
    contact.fail("mu_dynamic", Table::format(r.contact.mu_dynamic),
                 "must not exceed mu_static = " + Table::format(r.contact.mu_static));

  Table controller(rollout.subtable("controller"), "rollout.controller", source_name);
  const sim::ControllerOptions dk;
  auto& k = r.controller;
  k.kp = controller.numbers3("joint_kp", dk.kp, 0.0, 1e6, "hip, knee, ankle, each in [0, 1e6] N m/rad");
  k.kd = controller.numbers3("joint_kd", dk.kd, 0.0, 1e5, "hip, knee, ankle, each in [0, 1e5] N m s/rad");
  k.base_kp = controller.numbers3("base_kp", dk.base_kp, 0.0, 1e7, "x, z (N/m), pitch (N m/rad), each in [0, 1e7]");
  k.base_kd = controller.numbers3("base_kd", dk.base_kd, 0.0, 1e6, "x, z (N s/m), pitch (N m s/rad), each in [0, 1e6]");
  k.feedforward_scale = controller.number("feedforward_scale", dk.feedforward_scale, 0.0, 2.0, "must be in [0, 2]");
  k.balance = controller.boolean("balance", dk.balance);
  k.control_rate_hz = controller.number("control_rate_hz", dk.control_rate_hz, 10.0, 1e5, "must be in [10, 1e5] Hz");
  k.touchdown_ankle_gain = controller.number("touchdown_ankle_gain", dk.touchdown_ankle_gain, 0.0, 1.0, "must be in [0, 1]");
  k.touchdown_lead_s = controller.number("touchdown_lead_s", dk.touchdown_lead_s, 0.0, 1.0, "must be in [0, 1] s");
  k.anchor = choice(controller, "anchor", sim::anchorName(dk.anchor), "stance_foot, plan", sim::parseAnchor);
  controller.rejectUnknown();

  Table thresholds(rollout.subtable("thresholds"), "rollout.thresholds", source_name);
  const sim::Thresholds dt;
  auto& t = r.thresholds;
  t.fall_pitch_rad = thresholds.number("fall_pitch_rad", dt.fall_pitch_rad, 0.01, 3.2, "must be in [0.01, 3.2] rad");
  t.fall_height_m = thresholds.number("fall_height_m", dt.fall_height_m, 0.01, 2.0, "must be in [0.01, 2] m");
  t.fall_contact_m = thresholds.number("fall_contact_m", dt.fall_contact_m, 0.0, 0.5, "must be in [0, 0.5] m");
  t.walk_touchdown_m = thresholds.number("walk_touchdown_m", dt.walk_touchdown_m, 1e-4, 1.0, "must be in [1e-4, 1] m");
  t.walk_slip_m = thresholds.number("walk_slip_m", dt.walk_slip_m, 1e-4, 1.0, "must be in [1e-4, 1] m");
  t.walk_pitch_rad = thresholds.number("walk_pitch_rad", dt.walk_pitch_rad, 1e-3, 3.2, "must be in [1e-3, 3.2] rad");
  thresholds.rejectUnknown();
  rollout.rejectUnknown();
  const double hold = 1.0 / k.control_rate_hz;
  if (r.max_step_s > hold)
    rollout.fail("max_step_s", Table::format(r.max_step_s),
                 "must not exceed the control period 1 / control_rate_hz = " + Table::format(hold) + " s");
}

void readValidation(Table& top, const std::string& source_name, Config& c) {
  Table v(top.subtable("validation"), "validation", source_name);
  const ValidationSettings d;
  c.validation.predicted = v.boolean("predicted", d.predicted);
  c.validation.off_grid_points = v.integer("off_grid_points", d.off_grid_points, 0, 100000);
  c.validation.seed = static_cast<std::uint64_t>(v.integer("seed", static_cast<int>(d.seed), 0, 2147483647));
  v.rejectUnknown();
}

}  // namespace

Config parseConfig(const std::string& text, const std::string& base_dir,
                   const std::string& source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
      << e.description();
    throw std::invalid_argument(s.str());
  }
  Config c;
  c.text = text;
  Table top(&root, "", source_name);
  readRobot(top, base_dir, source_name, c);
  readSpline(top, source_name, c);
  readProblem(top, source_name, c);
  readStart(top, source_name, c);
  readSweep(top, source_name, c);
  readRollout(top, source_name, c);
  readValidation(top, source_name, c);
  top.rejectUnknown();
  return c;
}

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s(buf);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a TOML float, not an integer
  return s;
}

std::string nums(const std::array<double, 3>& a) { return "[" + num(a[0]) + ", " + num(a[1]) + ", " + num(a[2]) + "]"; }

}  // namespace

std::string rolloutToml(const sim::RolloutOptions& r) {
  std::ostringstream s;
  s << "[rollout]\nsteps = " << r.steps << "\nintegrator = \"" << sim::integratorName(r.integrator)
    << "\"\naccuracy = " << num(r.accuracy) << "\nmax_step_s = " << num(r.max_step_s) << "\n";
  const auto& c = r.contact;
  s << "\n[rollout.contact]\nmodel = \"" << sim::contactModelName(c.model) << "\"\nstiffness = " << num(c.stiffness) << "\ndissipation = " << num(c.dissipation)
    << "\nmu_static = " << num(c.mu_static) << "\nmu_dynamic = " << num(c.mu_dynamic)
    << "\nmu_viscous = " << num(c.mu_viscous) << "\ntransition_velocity = " << num(c.transition_velocity)
    << "\nfriction_stiffness = " << num(c.friction_stiffness) << "\nfriction_damping = " << num(c.friction_damping)
    << "\nfriction_update_s = " << num(c.friction_update_s) << "\n";
  const auto& k = r.controller;
  s << "\n[rollout.controller]\njoint_kp = " << nums(k.kp) << "\njoint_kd = " << nums(k.kd)
    << "\nbase_kp = " << nums(k.base_kp) << "\nbase_kd = " << nums(k.base_kd)
    << "\nfeedforward_scale = " << num(k.feedforward_scale) << "\nbalance = " << (k.balance ? "true" : "false")
    << "\ncontrol_rate_hz = " << num(k.control_rate_hz) << "\ntouchdown_ankle_gain = " << num(k.touchdown_ankle_gain)
    << "\ntouchdown_lead_s = " << num(k.touchdown_lead_s) << "\nanchor = \"" << sim::anchorName(k.anchor) << "\"\n";
  const auto& t = r.thresholds;
  s << "\n[rollout.thresholds]\nfall_pitch_rad = " << num(t.fall_pitch_rad) << "\nfall_height_m = "
    << num(t.fall_height_m) << "\nfall_contact_m = " << num(t.fall_contact_m)
    << "\nwalk_touchdown_m = " << num(t.walk_touchdown_m) << "\nwalk_slip_m = " << num(t.walk_slip_m)
    << "\nwalk_pitch_rad = " << num(t.walk_pitch_rad) << "\n";
  return s.str();
}

sim::RolloutOptions parseRolloutToml(const std::string& text, const std::string& source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw std::invalid_argument(s.str());
  }
  if (!root.contains("rollout"))  // not a text of settings at all (an empty or missing row)
    throw std::invalid_argument(source_name + ": no [rollout] table");
  Config c;
  Table top(&root, "", source_name);
  readRollout(top, source_name, c);
  top.rejectUnknown();
  // Settings stored before a key existed keep the meaning their hash was made for: the
  // contact model came with the anchored soles (before it, Simbody's regularized friction),
  // the anchor with the stance-foot anchor (before it, the planned footholds).
  if (!root.at_path("rollout.contact.model")) c.rollout.contact.model = sim::ContactModel::kStribeck;
  if (!root.at_path("rollout.controller.anchor")) c.rollout.controller.anchor = sim::Anchor::kPlan;
  return c.rollout;
}

std::string rolloutSettingsHash(const sim::RolloutOptions& options) { return model::hashHex(rolloutToml(options)); }

Config loadConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("config: cannot read file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  Config c = parseConfig(text.str(), dir.empty() ? "." : dir, path);
  c.path = path;
  return c;
}

}  // namespace gaitsweep::config
