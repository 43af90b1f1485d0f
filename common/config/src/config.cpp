#include "gaitsweep/config/config.hpp"
#include "gaitsweep/gait/task.hpp"

#include <cmath>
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
  p.tol = problem.number("tol", d.tol, 1e-12, 1e-2, "must be in [1e-12, 1e-2]");
  p.constr_viol_tol =
      problem.number("constr_viol_tol", d.constr_viol_tol, 1e-12, 1e-2, "must be in [1e-12, 1e-2]");
  p.refine_tol = problem.number("refine_tol", d.refine_tol, 1e-14, 1e-2, "must be in [1e-14, 1e-2]");
  p.max_iter = problem.integer("max_iter", d.max_iter, 1, 100000);
  p.lbfgs_memory = problem.integer("lbfgs_memory", d.lbfgs_memory, 1, 500);
  p.hessian = choice(problem, "hessian", gait::hessianName(d.hessian), "limited-memory, finite-difference",
                     gait::parseHessian);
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
  sweep.rejectUnknown();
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
  top.rejectUnknown();
  return c;
}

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
