// The Python module `gaitsweep`: load a model file, predict and polish gaits.
//
//   import gaitsweep
//   m = gaitsweep.load("walk.model")
//   r = m.predict(0.6, 0.8)   # {"p", "z", "w"}: numpy arrays
//   s = m.polish(0.6, 0.8)    # the same, polished, plus its score and timing
//   w = m.walk([(0.4, 0.8), (0.6, 0.7)])  # the planned walk: t, q, qd, qdd, tau, base, zmp, steps

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <string>

#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/plan/planner.hpp"
#include "gaitsweep/polish/polish.hpp"

namespace py = pybind11;

namespace {

using gaitsweep::learn::Predictor;
using gaitsweep::polish::PolishOptions;
using gaitsweep::polish::Polisher;
using gaitsweep::polish::PolishResult;

/// The task space every command accepts; ValueError naming the argument otherwise.
void checkTask(double ks, double kt) {
  const auto check = [](const char* name, double v, double lo, double hi, const char* unit) {
    if (!(v >= lo && v <= hi))
      throw py::value_error(std::string(name) + " = " + std::to_string(v) + " " + unit + " is outside [" +
                            std::to_string(lo) + ", " + std::to_string(hi) + "] " + unit);
  };
  check("ks", ks, gaitsweep::gait::kKsMin, gaitsweep::gait::kKsMax, "m");
  check("kt", kt, gaitsweep::gait::kKtMin, gaitsweep::gait::kKtMax, "s");
}

/// A loaded model: the predictor and, built on the first polish, its polisher.
class Model {
 public:
  explicit Model(const std::string& path) : predictor_(Predictor::load(path)) {}

  py::dict predict(double ks, double kt) const {
    checkTask(ks, kt);
    Eigen::VectorXd x(predictor_.outputs()), p(predictor_.pDim());
    predictor_.predict({ks, kt}, x, p);
    return gait(x, p);
  }

  py::dict polish(double ks, double kt, bool fallback, int max_iterations, bool second_try, const std::string& method,
                  double cost_rise) {
    checkTask(ks, kt);
    if (max_iterations < 1) throw py::value_error("max_iterations must be at least 1, got " + std::to_string(max_iterations));
    if (!(cost_rise >= -1.0)) throw py::value_error("cost_rise must be at least -1, got " + std::to_string(cost_rise));
    PolishOptions o;
    try {
      o.method = gaitsweep::polish::parseMethod(method);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    PolishResult r;
    {
      py::gil_scoped_release release;
      o.fallback = fallback;
      o.max_iterations = max_iterations;
      o.second_try = second_try;
      o.sqp_cost_rise = cost_rise;
      r = polisher(o).polish({ks, kt});
    }
    py::dict d = gait(r.x, r.p);
    d["success"] = r.success;
    d["status"] = r.status;
    d["method"] = r.fell_back ? "full_solve" : r.method;
    d["sqp_stop"] = r.sqp_stop;
    d["polish_iterations"] = r.polish_iterations;
    d["polish_seconds"] = r.polish_seconds;
    d["refinements"] = r.refinements;
    d["fell_back"] = r.fell_back;
    d["tries"] = r.tries;
    d["cost"] = r.cost;
    d["max_violation"] = r.max_violation;
    d["max_violation_dense"] = r.max_violation_dense;
    d["worst_constraint"] = r.worst_constraint;
    return d;
  }

  /// The planned walk of a sequence of (ks, kt) steps, in the world and the model's joint order.
  py::dict walk(const std::vector<std::pair<double, double>>& steps, bool blend, bool strict) {
    std::vector<gaitsweep::gait::Task> tasks;
    for (const auto& [ks, kt] : steps) tasks.push_back({ks, kt});
    std::vector<std::string> warnings;
    gaitsweep::plan::Planner& planner = this->planner(blend);
    try {
      warnings = planner.check(tasks, strict);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    const gaitsweep::plan::WalkPlan& w = planner.plan(tasks);
    const Eigen::Index n = static_cast<Eigen::Index>(w.samples.size());
    Eigen::VectorXd t(n), zmp(n);
    Eigen::VectorXi step(n), ds(n);
    Eigen::MatrixXd q(n, 6), qd(n, 6), qdd(n, 6), tau(n, 6), base(n, 3);
    py::list step_list;
    for (int k = 0; k < static_cast<int>(w.steps.size()); ++k) {
      const gaitsweep::plan::WalkStep& s = w.steps[static_cast<std::size_t>(k)];
      for (int i = s.first; i < s.first + s.count; ++i) {
        const gaitsweep::plan::WorldSample x = gaitsweep::plan::worldSample(planner.model(), w, k, i);
        t[i] = x.t;
        step[i] = k;
        ds[i] = x.double_support ? 1 : 0;
        q.row(i) = x.q.transpose();
        qd.row(i) = x.qd.transpose();
        qdd.row(i) = x.qdd.transpose();
        tau.row(i) = x.tau.transpose();
        base.row(i) = x.base.transpose();
        zmp[i] = x.zmp;
      }
      py::dict sd;
      sd["ks"] = s.task.ks_m;
      sd["kt"] = s.task.kt_s;
      sd["start_s"] = s.start_s;
      sd["duration_s"] = s.duration_s;
      sd["touchdown_s"] = s.touchdown_s;
      sd["x0_m"] = s.x0_m;
      sd["stance_leg"] = s.stance_leg;
      sd["blended"] = s.blended;
      step_list.append(sd);
    }
    py::dict d;
    d["t"] = t;
    d["step"] = step;
    d["double_support"] = ds;
    d["q"] = q;
    d["qd"] = qd;
    d["qdd"] = qdd;
    d["tau"] = tau;
    d["base"] = base;
    d["zmp"] = zmp;
    d["steps"] = step_list;
    d["warnings"] = warnings;
    py::list names;
    for (const std::string& j : planner.model().joint_names) names.append(j);
    d["joint_names"] = names;
    return d;
  }

  bool inRange(double ks, double kt) const { return predictor_.inRange({ks, kt}); }

  py::dict info() const {
    const gaitsweep::learn::ModelInfo& i = predictor_.info();
    py::dict d;
    d["learner"] = i.learner;
    d["spec"] = i.spec;
    d["cost"] = i.cost;
    d["ks"] = py::make_tuple(i.ks_min, i.ks_max);
    d["kt"] = py::make_tuple(i.kt_min, i.kt_max);
    d["train_samples"] = i.train_samples;
    d["cv_mse"] = i.cv_mse;
    d["robot_hash"] = i.robot_hash;
    d["problem_hash"] = i.problem_hash;
    d["z_dim"] = predictor_.zDim();
    d["w_dim"] = predictor_.wDim();
    d["p_dim"] = predictor_.pDim();
    return d;
  }

 private:
  py::dict gait(const Eigen::VectorXd& x, const Eigen::VectorXd& p) const {
    py::dict d;
    d["p"] = Eigen::VectorXd(p);
    d["z"] = Eigen::VectorXd(x.head(predictor_.zDim()));
    d["w"] = Eigen::VectorXd(x.tail(predictor_.wDim()));
    return d;
  }

  /// The planner for this blend option (rebuilt only when it changes). ModelFileError for a file
  /// without a step layout.
  gaitsweep::plan::Planner& planner(bool blend) {
    if (!planner_ || planner_->options().blend != blend) planner_ = std::make_unique<gaitsweep::plan::Planner>(predictor_, gaitsweep::plan::PlanOptions{0.001, blend});
    return *planner_;
  }

  /// The polisher for these options (rebuilt only when they change).
  const Polisher& polisher(const PolishOptions& o) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!polisher_ || polisher_->options().fallback != o.fallback ||
        polisher_->options().max_iterations != o.max_iterations || polisher_->options().second_try != o.second_try ||
        polisher_->options().method != o.method || polisher_->options().sqp_cost_rise != o.sqp_cost_rise)
      polisher_ = std::make_unique<Polisher>(predictor_, o);
    return *polisher_;
  }

  Predictor predictor_;
  std::mutex mutex_;
  std::unique_ptr<Polisher> polisher_;
  std::unique_ptr<gaitsweep::plan::Planner> planner_;
};

}  // namespace

PYBIND11_MODULE(gaitsweep, m) {
  m.doc() = "gaitsweep: optimal biped gaits from a trained model file (predict, polish)";
  py::register_exception<gaitsweep::learn::ModelFileError>(m, "ModelFileError", PyExc_ValueError);
  py::class_<Model>(m, "Model", "A loaded gaitsweep model file")
      .def("predict", &Model::predict, py::arg("ks"), py::arg("kt"),
           "The predicted gait at stride ks (m) and step time kt (s): a dict of numpy arrays p, z, w")
      .def("polish", &Model::polish, py::arg("ks"), py::arg("kt"), py::arg("fallback") = false,
           py::arg("max_iterations") = PolishOptions{}.max_iterations, py::arg("second_try") = true,
           py::arg("method") = "auto", py::arg("cost_rise") = PolishOptions{}.sqp_cost_rise,
           "The prediction polished into a dense-feasible optimum (method: sqp, ipopt, or auto: the method measured "
           "best for the model's cost, today sqp for both; cost_rise: an SQP polish whose cost ends more than this "
           "fraction above the prediction's is polished by Ipopt too, the cheaper kept, -1: always): p, z, w, success, "
           "status, method (what produced it: sqp, ipopt, full_solve), sqp_stop (why the SQP handed over, or empty), cost, max_violation, max_violation_dense, "
           "polish_iterations, polish_seconds, refinements, tries, fell_back")
      .def("walk", &Model::walk, py::arg("steps"), py::arg("blend") = true, py::arg("strict") = false,
           "The planned walk of a sequence of (ks, kt) steps, the switches blended (eq. 10): numpy arrays t, step, "
           "double_support (per sample, every 1 ms; each step's samples include both its ends), q, qd, qdd, tau "
           "(samples x 6, joint_names order), base (world x, z, pitch), zmp (world x); steps (per step: ks, kt, "
           "start_s, duration_s, touchdown_s, x0_m, stance_leg, blended); warnings (steps outside the trained "
           "range; strict=True raises ValueError instead)")
      .def("in_range", &Model::inRange, py::arg("ks"), py::arg("kt"), "Whether (ks, kt) lies in the trained range")
      .def_property_readonly("info", &Model::info, "What the model file says: learner, cost, range, hashes, sizes");
  m.def("load", [](const std::string& path) { return std::make_unique<Model>(path); }, py::arg("path"),
        "Load and check a model file (raises gaitsweep.ModelFileError naming the file and the defect)");
}
