// gaitsweep curate | evaluate | train | export | predict: the stages after the sweep.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/gait/task.hpp"
#include "validators.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::cli {

namespace {

double wallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json rowJson(const store::EvaluationRow& r) {
  nlohmann::json j = {{"study", r.study}, {"learner", r.learner}, {"spec", r.spec},
                      {"train_samples", r.train_samples}, {"test_samples", r.test_samples},
                      {"mse", number(r.mse)}, {"optimality_loss", number(r.optimality_loss)},
                      {"max_violation", number(r.max_violation)},
                      {"max_violation_dense", number(r.max_violation_dense)},
                      {"predict_seconds", number(r.predict_seconds)}, {"selected", r.selected}};
  if (!r.axis.empty()) j["axis"] = r.axis, j["density"] = r.density;
  return j;
}

/// The hyperparameter flags of `train`, into a LearnerSpec.
void addSpecOptions(CLI::App* cmd, learn::LearnerSpec& s) {
  cmd->add_option("--learner", s.kind, "knn, tree, poly, epssvr, nusvr or gpr")->capture_default_str();
  cmd->add_option("--neighbors", s.neighbors, "knn: n")->capture_default_str();
  cmd->add_option("--weights", s.weights, "knn: uniform or distance")->capture_default_str();
  cmd->add_option("--max-depth", s.max_depth, "tree: maximum depth, 0 for unlimited")->capture_default_str();
  cmd->add_option("--degree", s.degree, "poly: total degree")->capture_default_str();
  cmd->add_option("--alpha", s.alpha, "poly: ridge penalty")->capture_default_str();
  cmd->add_option("--kernel", s.kernel, "svr: rbf or poly")->capture_default_str();
  cmd->add_option("--C", s.C, "svr: regularization C")->capture_default_str();
  cmd->add_option("--epsilon", s.epsilon, "epssvr: tube width (standardized outputs)")->capture_default_str();
  cmd->add_option("--nu", s.nu, "nusvr: nu")->capture_default_str();
  cmd->add_option("--gamma", s.gamma, "svr: kernel gamma (explicit)")->capture_default_str();
  cmd->add_option("--coef0", s.coef0, "svr poly kernel: coef0")->capture_default_str();
  cmd->add_option("--kernel-degree", s.kernel_degree, "svr poly kernel: degree")->capture_default_str();
  cmd->add_option("--correlation", s.correlation,
                  "gpr: squared_exponential, absolute_exponential, cubic or linear")
      ->capture_default_str();
  cmd->add_option("--nugget", s.nugget, "gpr: nugget (relative to the process variance)")->capture_default_str();
  cmd->add_option("--theta", s.theta0, "gpr: start of theta (or its value with --fixed-theta)")->capture_default_str();
  cmd->add_option("--theta-kt", s.theta0_kt, "gpr: theta of k_t if different (0: same as --theta)")
      ->capture_default_str();
  cmd->add_option("--theta-lower", s.theta_lower, "gpr: lower bound of theta")->capture_default_str();
  cmd->add_option("--theta-upper", s.theta_upper, "gpr: upper bound of theta")->capture_default_str();
  cmd->add_flag("!--fixed-theta", s.optimize_theta, "gpr: keep theta, no maximum-likelihood search");
  cmd->add_option("--restarts", s.restarts, "gpr: random restarts of the likelihood search")->capture_default_str();
  cmd->add_option("--seed", s.seed, "gpr: seed of the restarts")->capture_default_str();
  cmd->add_option("--threads", s.threads, "svr: training threads (0: all cores)")->capture_default_str();
}

learn::Predictor loadPredictor(const std::string& path) {
  try {
    return learn::Predictor::load(path);
  } catch (const learn::ModelFileError& e) {
    throw UsageError(e.what());
  }
}

nlohmann::json modelSummary(const learn::ModelInfo& info, const std::string& path) {
  return {{"model", path},
          {"learner", info.learner},
          {"spec", info.spec},
          {"cost", info.cost},
          {"train_samples", info.train_samples},
          {"cv_mse", number(info.cv_mse)},
          {"robot_hash", info.robot_hash},
          {"problem_hash", info.problem_hash},
          {"ks_range", {info.ks_min, info.ks_max}},
          {"kt_range", {info.kt_min, info.kt_max}},
          {"z_dim", info.layout.z_dim},
          {"w_dim", info.layout.w_dim},
          {"p_dim", info.layout.p_dim}};
}

}  // namespace

/// Evaluation, then the best learner trained and stored (and written to `out` if given).
int runLearningStages(store::Store& db, const std::string& out, bool quick, bool json, bool quiet,
                      const std::vector<std::string>& learners) {
  const pipeline::Problem problem = pipeline::problemFromStore(db);
  const pipeline::Log log = [&](const std::string& s) {
    if (!quiet && !json) std::printf("%s\n", s.c_str()), std::fflush(stdout);
  };
  const pipeline::CurationReport cur = pipeline::curate(db, problem, pipeline::CurateOptions{}, log);
  pipeline::EvaluateOptions eo;
  eo.quick = quick;
  if (!learners.empty()) {
    for (const std::string& l : learners) {
      learn::LearnerSpec s;
      s.kind = l;
      learn::validate(s);  // names an unknown learner
    }
    eo.learners = learners;
  }
  const pipeline::EvaluationReport rep = pipeline::evaluate(db, problem, eo, log);
  const pipeline::Dataset data = pipeline::loadDataset(db, problem);
  const pipeline::TrainedModel t = pipeline::train(data, problem, rep.overall.spec, rep.overall.cv_mse);
  store::ModelRow m;
  m.learner = t.info.learner;
  m.spec = t.info.spec;
  m.cv_mse = t.info.cv_mse;
  m.train_samples = t.info.train_samples;
  m.bytes = learn::serializeModel(*t.learner, t.info);
  db.saveModel(m, wallNow());
  if (!out.empty()) learn::writeModelFile(out, *t.learner, t.info);
  if (json) {
    nlohmann::json j = {{"curation", {{"points", cur.points}, {"components", cur.components}, {"kept", cur.kept},
                                      {"switched", cur.switched}, {"dropped", cur.dropped},
                                      {"mse_before", cur.mse_before}, {"mse_after", cur.mse_after}}},
                        {"best", nlohmann::json::array()},
                        {"selected", learn::describe(rep.overall.spec)},
                        {"selected_cv_mse", rep.overall.cv_mse}};
    for (const pipeline::LearnerResult& b : rep.best)
      j["best"].push_back({{"learner", b.spec.kind}, {"spec", learn::describe(b.spec)}, {"cv_mse", b.cv_mse}});
    j["rows"] = nlohmann::json::array();
    for (const store::EvaluationRow& r : rep.rows) j["rows"].push_back(rowJson(r));
    if (!out.empty()) j["model"] = out;
    std::cout << j.dump() << "\n";
  } else if (!quiet) {
    std::printf("\nbest setting per learner (%d-fold CV, MSE in p):\n", eo.folds);
    for (const pipeline::LearnerResult& b : rep.best)
      std::printf("  %-8s %-60s %.3e\n", b.spec.kind.c_str(), learn::describe(b.spec).c_str(), b.cv_mse);
    std::printf("selected: %s (MSE %.3e), stored in the database%s%s\n", learn::describe(rep.overall.spec).c_str(),
                rep.overall.cv_mse, out.empty() ? "" : " and written to ", out.c_str());
  }
  return 0;
}

void addLearnCommands(CLI::App& app) {
  {
    struct Args {
      std::string db = "gaitsweep.db", out;
      bool json = false, quick = false;
      std::vector<std::string> learners;
    };
    auto a = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "evaluate", "Curate the results, grid-search and cross-validate every learner, measure runtime and "
                    "sampling density, train and store the best model");
    cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
    cmd->add_option("--out", a->out, "Also write the best model to this file");
    cmd->add_flag("--quick", a->quick, "Small hyperparameter grids (a smoke run)");
    cmd->add_option("--learners", a->learners, "Only these learners (default all: knn,tree,poly,epssvr,nusvr,gpr); "
                                               "the others' stored rows are kept, and the model trained is the best "
                                               "of these")
        ->delimiter(',');
    cmd->add_flag("--json", a->json, "Print one JSON object");
    cmd->callback([a] {
      store::Store db(a->db);
      runLearningStages(db, a->out, a->quick, a->json, false, a->learners);
    });
  }
  {
    struct Args {
      std::string db = "gaitsweep.db";
      bool json = false;
      pipeline::CurateOptions o;
    };
    auto a = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("curate", "Choose each point's result, separating local-minimum branches");
    cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
    cmd->add_option("--cost-slack", a->o.cost_slack, "Relative extra cost allowed to stay on the main branch")
        ->capture_default_str();
    cmd->add_flag("--json", a->json, "Print one JSON object");
    cmd->callback([a] {
      store::Store db(a->db);
      const pipeline::Problem problem = pipeline::problemFromStore(db);
      const pipeline::CurationReport r = pipeline::curate(db, problem, a->o, [&](const std::string& s) {
        if (!a->json) std::printf("%s\n", s.c_str());
      });
      if (a->json)
        std::cout << nlohmann::json{{"points", r.points}, {"components", r.components}, {"kept", r.kept},
                                    {"switched", r.switched}, {"dropped", r.dropped}, {"mse_before", r.mse_before},
                                    {"mse_after", r.mse_after}}
                         .dump()
                  << "\n";
    });
  }
  {
    struct Args {
      std::string db = "gaitsweep.db", out;
      bool json = false;
      learn::LearnerSpec spec;
    };
    auto a = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("train", "Train one learner on the curated results and write a model file");
    cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
    cmd->add_option("--out", a->out, "Model file to write")->required();
    cmd->add_flag("--json", a->json, "Print one JSON object");
    addSpecOptions(cmd, a->spec);
    cmd->callback([a] {
      learn::validate(a->spec);
      store::Store db(a->db);
      const pipeline::Problem problem = pipeline::problemFromStore(db);
      const pipeline::Dataset data = pipeline::loadDataset(db, problem);
      const pipeline::TrainedModel t = pipeline::train(data, problem, a->spec, std::nan(""));
      learn::writeModelFile(a->out, *t.learner, t.info);
      store::ModelRow m{0, t.info.learner, t.info.spec, t.info.cv_mse, t.info.train_samples,
                        learn::serializeModel(*t.learner, t.info)};
      db.saveModel(m, wallNow());
      if (a->json) std::cout << modelSummary(t.info, a->out).dump() << "\n";
      else
        std::printf("trained %s on %d points; wrote %s\n", t.info.spec.c_str(), t.info.train_samples, a->out.c_str());
    });
  }
  {
    struct Args {
      std::string db = "gaitsweep.db", out;
      bool json = false;
    };
    auto a = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("export", "Write the database's latest model (from evaluate or train) to a file");
    cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
    cmd->add_option("--out", a->out, "Model file to write")->required();
    cmd->add_flag("--json", a->json, "Print one JSON object");
    cmd->callback([a] {
      store::Store db(a->db, store::Access::kRead);
      const std::optional<store::ModelRow> m = db.latestModel();
      if (!m) throw UsageError("the database '" + a->db + "' holds no model; run `gaitsweep evaluate` or `train` first");
      const learn::Predictor p = [&] {
        try {
          return learn::Predictor::fromBytes(m->bytes, "the database's model " + std::to_string(m->id));
        } catch (const learn::ModelFileError& e) {
          throw UsageError(e.what());
        }
      }();
      std::ofstream out(a->out, std::ios::binary | std::ios::trunc);
      out.write(m->bytes.data(), static_cast<std::streamsize>(m->bytes.size()));
      if (!out) throw UsageError("--out: cannot write '" + a->out + "'");
      if (a->json) std::cout << modelSummary(p.info(), a->out).dump() << "\n";
      else std::printf("exported model %lld (%s) to %s\n", static_cast<long long>(m->id), m->spec.c_str(), a->out.c_str());
    });
  }
  {
    struct Args {
      std::string model, trajectory, urdf;
      double ks = 0.6, kt = 0.8, dt = 0.01;
      bool json = false, strict = false, score = false;
    };
    auto a = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand("predict", "Predict the optimal gait of a task point from a model file");
    cmd->add_option("--model", a->model, "Model file")->required()->check(CLI::ExistingFile);
    cmd->add_option("--ks", a->ks, "Stride length k_s, m")->required()->check(finiteIn(gait::kKsMin, gait::kKsMax, "m"));
    cmd->add_option("--kt", a->kt, "Step time k_t, s")->required()->check(finiteIn(gait::kKtMin, gait::kKtMax, "s"));
    cmd->add_flag("--json", a->json, "Print one JSON object");
    cmd->add_option("--trajectory", a->trajectory, "Write the trajectory (q, q̇, q̈, torques, wrenches) as CSV");
    cmd->add_option("--dt", a->dt, "Time step of the trajectory CSV, s")->capture_default_str()->check(finiteIn(1e-5, 0.1, "s"));
    cmd->add_flag("--strict", a->strict, "Refuse task points outside the trained range (exit 2)");
    cmd->add_flag("--score", a->score, "Also evaluate the NLP's cost and constraints at the prediction");
    cmd->add_option("--urdf", a->urdf, "Check that the model was trained for this robot")->check(CLI::ExistingFile);
    cmd->callback([a] {
      const learn::Predictor pred = loadPredictor(a->model);
      const learn::ModelInfo& info = pred.info();
      if (!a->urdf.empty()) {
        std::ifstream in(a->urdf);
        std::ostringstream text;
        text << in.rdbuf();
        try {
          pred.checkRobot(text.str());
        } catch (const learn::ModelFileError& e) {
          throw UsageError(e.what());
        }
      }
      if (!std::isfinite(a->ks) || !std::isfinite(a->kt) || a->kt <= 0.0)
        throw UsageError("--ks, --kt: need finite values and kt > 0");
      const Eigen::Vector2d k(a->ks, a->kt);
      const bool inside = pred.inRange(k);
      char range[200];
      std::snprintf(range, sizeof range, "(ks, kt) = (%g, %g) is outside the trained range ks [%g, %g], kt [%g, %g]",
                    a->ks, a->kt, info.ks_min, info.ks_max, info.kt_min, info.kt_max);
      if (!inside && a->strict) throw UsageError(std::string(range) + "; --strict refuses to extrapolate");
      if (!inside) std::fprintf(stderr, "gaitsweep: warning: %s; extrapolating\n", range);
      Eigen::VectorXd x(pred.outputs()), p(pred.pDim());
      pred.predict(k, x, p);
      nlohmann::json j = {{"ks", a->ks}, {"kt", a->kt}, {"learner", info.spec}, {"in_range", inside},
                          {"p", std::vector<double>(p.data(), p.data() + p.size())},
                          {"z", std::vector<double>(x.data(), x.data() + pred.zDim())},
                          {"w", std::vector<double>(x.data() + pred.zDim(), x.data() + x.size())}};
      if (a->score || !a->trajectory.empty()) {
        const config::Config cfg = config::parseConfig(info.config_text, ".", "the model's config");
        const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg, &info.urdf_text);
        const gait::GaitProblem nlp(setup->model, setup->trajectory, setup->cyclic, cfg.problem, {a->ks, a->kt},
                                    gait::parseCost(info.cost));
        if (a->score) {
          const gait::Score s = gait::score(nlp, x);
          j["cost"] = s.cost;
          j["max_violation"] = s.max_violation;
          j["max_violation_dense"] = s.max_violation_dense;
          j["worst_constraint"] = s.worst.worst_block;
          j["worst_constraint_t"] = s.worst.worst_t;
        }
        if (!a->trajectory.empty()) {
          std::ofstream csv(a->trajectory);
          if (!csv) throw UsageError("--trajectory: cannot write '" + a->trajectory + "'");
          const gait::ContactSchedule schedule = [&](double s) { return nlp.contactAt(x, s); };
          gait::writeTrajectoryCsv(csv, setup->model,
                                   gait::sampleTrajectory(setup->model, setup->trajectory, p, nlp.task(),
                                                          cfg.problem.single_support_ratio, a->dt, schedule));
          j["trajectory"] = a->trajectory;
        }
      }
      if (a->json) {
        std::cout << j.dump() << "\n";
        return;
      }
      std::printf("%s at ks %.4g m, kt %.4g s%s\n", info.spec.c_str(), a->ks, a->kt, inside ? "" : " (extrapolated)");
      if (j.contains("cost"))
        std::printf("cost %.6g  max violation %.3e (dense %.3e)\n", j["cost"].get<double>(),
                    j["max_violation"].get<double>(), j["max_violation_dense"].get<double>());
      std::printf("p (%d, joint-major):", pred.pDim());
      for (int i = 0; i < p.size(); ++i) std::printf("%s%.6g", i % 8 == 0 ? "\n  " : " ", p[i]);
      std::printf("\nz (%d):", pred.zDim());
      for (int i = 0; i < pred.zDim(); ++i) std::printf("%s%.6g", i % 8 == 0 ? "\n  " : " ", x[i]);
      std::printf("\nw (%d):", pred.wDim());
      for (int i = pred.zDim(); i < x.size(); ++i) std::printf(" %.6g", x[i]);
      std::printf("\n");
    });
  }
}

}  // namespace gaitsweep::cli
