// gaitsweep curate | evaluate | train | export | predict: the stages after the sweep. Each
// command parses its flags, calls one pipeline function and prints its report.

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/adaptive/adaptive.hpp"
#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/pipeline/predict.hpp"
#include "gaitsweep/pipeline/stages.hpp"
#include "progress.hpp"
#include "validators.hpp"

namespace gaitsweep::cli {

namespace {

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

nlohmann::json curationJson(const pipeline::CurationReport& r) {
  return {{"points", r.points}, {"components", r.components}, {"kept", r.kept}, {"switched", r.switched},
          {"continuity", r.continuity},
          {"dropped", r.dropped}, {"mse_before", r.mse_before}, {"mse_after", r.mse_after}};
}

/// The registered learner kinds, "knn, tree, ..." (with their summaries when `long_form`).
std::string learnerList(bool long_form) {
  std::string out;
  for (const learn::LearnerKind& k : learn::learnerRegistry())
    out += (out.empty() ? "" : long_form ? "; " : ",") + k.name + (long_form ? ": " + k.summary : "");
  return out;
}

/// The hyperparameter flags of `train`, into a LearnerSpec.
void addSpecOptions(CLI::App* cmd, learn::LearnerSpec& s) {
  cmd->add_option("--learner", s.kind, learnerList(true))->capture_default_str();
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
  cmd->add_option("--correlation", s.correlation, "gpr: squared_exponential, absolute_exponential, cubic or linear")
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

nlohmann::json learningJson(const pipeline::LearningReport& r, const std::string& out) {
  const pipeline::EvaluationReport& e = r.evaluation;
  nlohmann::json j = {{"curation", curationJson(r.curation)},
                      {"best", nlohmann::json::array()},
                      {"selected", learn::describe(e.overall.spec)},
                      {"selected_cv_mse", e.overall.cv_mse},
                      {"selected_by", e.selected_by},
                      {"selected_cv_max_violation_dense", number(e.overall.cv_max_violation_dense)}};
  for (const pipeline::LearnerResult& b : e.best)
    j["best"].push_back({{"learner", b.spec.kind},
                         {"spec", learn::describe(b.spec)},
                         {"cv_mse", b.cv_mse},
                         {"cv_max_violation_dense", number(b.cv_max_violation_dense)}});
  j["rows"] = nlohmann::json::array();
  for (const store::EvaluationRow& row : e.rows) j["rows"].push_back(rowJson(row));
  if (!out.empty()) j["model"] = out;
  return j;
}

void printLearningText(const pipeline::LearningReport& r, const std::string& out) {
  const pipeline::EvaluationReport& e = r.evaluation;
  std::printf("\nbest setting per learner (cross-validated MSE in p; max dense violation of its predictions):\n");
  for (const pipeline::LearnerResult& b : e.best)
    std::printf("  %-8s %-60s %.3e  %.3g\n", b.spec.kind.c_str(), learn::describe(b.spec).c_str(), b.cv_mse,
                b.cv_max_violation_dense);
  std::printf("selected by %s: %s (MSE %.3e, violation %.3g), stored in the database%s%s\n", e.selected_by.c_str(),
              learn::describe(e.overall.spec).c_str(), e.overall.cv_mse, e.overall.cv_max_violation_dense,
              out.empty() ? "" : " and written to ", out.c_str());
}

}  // namespace

void addSelectOption(CLI::App& cmd, std::string& select) {
  cmd.add_option("--select", select,
                 "How each learner's setting and the stored learner are chosen: mse (lowest cross-validated MSE in p, "
                 "the paper's) or violation (lowest max dense violation of the cross-validated predictions)")
      ->capture_default_str()
      ->check(CLI::IsMember({"mse", "violation"}));
}

namespace {

void addEvaluateCommand(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db";
    pipeline::LearningOptions o;
    bool json = false, verbose = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate", "Curate the results, grid-search and cross-validate every learner, measure runtime and "
                  "sampling density, train and store the best model");
  cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--out", a->o.model_path, "Also write the best model to this file");
  cmd->add_flag("--quick", a->o.quick, "Small hyperparameter grids (a smoke run)");
  cmd->add_option("--learners", a->o.learners,
                  "Only these learners (default all: " + learnerList(false) +
                      "); the others' stored rows are kept, and the model trained is the best of these")
      ->delimiter(',');
  cmd->add_option("--threads", a->o.threads, "Threads for the independent cells (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 256));
  addSelectOption(*cmd, a->o.select);
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->add_flag("--verbose", a->verbose, "Print every measured line (they are also in the evaluation table)");
  cmd->callback([a] {
    store::Store db(a->db);
    Progress bar("evaluate");
    if (!a->json && !a->verbose) a->o.progress = [&](int done, int total) { bar.update(done, total); };
    const pipeline::LearningReport r = pipeline::runLearningStages(db, a->o, [&](const std::string& s) {
      if (!a->json && a->verbose) std::printf("%s\n", s.c_str()), std::fflush(stdout);
    });
    printLearning(r, a->o.model_path, a->json);
  });
}

void addCurateCommand(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db";
    bool json = false;
    pipeline::CurateOptions o;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("curate", "Choose each point's result, separating local-minimum branches");
  cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--cost-slack", a->o.cost_slack, "Relative extra cost allowed to stay on the main branch")
      ->capture_default_str()
      ->check(finiteIn(0, 10));
  cmd->add_flag("--continuity-when-seeded", a->o.continuity_when_seeded,
                "Run the continuity step also on a sweep that ran neighbour seeding (off by default: seeding already moved "
                "points onto their neighbours' cheaper basins)");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->callback([a] {
    store::Store db(a->db);
    const pipeline::CurationReport r =
        pipeline::curate(db, pipeline::sweepDefinition(db), a->o, [&](const std::string& s) {
          if (!a->json) std::printf("%s\n", s.c_str());
        });
    if (a->json) std::cout << curationJson(r).dump() << "\n";
  });
}

void addTrainCommand(CLI::App& app) {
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
    const config::Definition problem = pipeline::sweepDefinition(db);
    const pipeline::TrainedModel t =
        pipeline::train(pipeline::loadDataset(db, problem), problem, a->spec, std::nan(""));
    learn::writeModelFile(a->out, *t.learner, t.info);
    pipeline::saveModel(db, t);
    if (a->json) std::cout << modelSummary(t.info, a->out).dump() << "\n";
    else std::printf("trained %s on %d points; wrote %s\n", t.info.spec.c_str(), t.info.train_samples, a->out.c_str());
  });
}

void addExportCommand(CLI::App& app) {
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

nlohmann::json predictionJson(const learn::Predictor& pred, const pipeline::Prediction& r, const Eigen::Vector2d& k,
                              const std::string& trajectory) {
  const learn::ModelInfo& info = pred.info();
  nlohmann::json j = {{"ks", k[0]}, {"kt", k[1]}, {"learner", info.spec}, {"in_range", r.in_range},
                      {"ks_range", {info.ks_min, info.ks_max}}, {"kt_range", {info.kt_min, info.kt_max}},
                      {"p", std::vector<double>(r.p.data(), r.p.data() + r.p.size())},
                      {"z", std::vector<double>(r.x.data(), r.x.data() + pred.zDim())},
                      {"w", std::vector<double>(r.x.data() + pred.zDim(), r.x.data() + r.x.size())}};
  if (r.score) {
    j["cost"] = r.score->cost;
    j["max_violation"] = r.score->max_violation;
    j["max_violation_dense"] = r.score->max_violation_dense;
    j["worst_constraint"] = r.score->worst.worst_block;
    j["worst_constraint_t"] = r.score->worst.worst_t;
  }
  if (r.polished) {
    const polish::PolishResult& q = *r.polished;
    j["p"] = std::vector<double>(q.p.data(), q.p.data() + q.p.size());
    j["z"] = std::vector<double>(q.x.data(), q.x.data() + pred.zDim());
    j["w"] = std::vector<double>(q.x.data() + pred.zDim(), q.x.data() + q.x.size());
    if (r.score) {  // the plain prediction's score stays, under its own keys
      j["predicted_cost"] = r.score->cost;
      j["predicted_max_violation_dense"] = r.score->max_violation_dense;
    }
    j["polished"] = q.success;
    j["polish_status"] = q.status;
    j["polish_method"] = q.fell_back ? "full_solve" : q.method;
    if (!q.sqp_stop.empty()) j["polish_sqp_stop"] = q.sqp_stop;
    j["polish_iterations"] = q.polish_iterations;
    j["polish_seconds"] = q.polish_seconds;
    j["refinements"] = q.refinements;
    j["fell_back"] = q.fell_back;
    j["polish_tries"] = q.tries;
    j["cost"] = q.cost;
    j["max_violation"] = q.max_violation;
    j["max_violation_dense"] = q.max_violation_dense;
    j["worst_constraint"] = q.worst_constraint;
    j.erase("worst_constraint_t");
  }
  if (!trajectory.empty()) j["trajectory"] = trajectory;
  return j;
}

void printPrediction(const learn::Predictor& pred, const pipeline::Prediction& r, const Eigen::Vector2d& k) {
  std::printf("%s at ks %.4g m, kt %.4g s%s\n", pred.info().spec.c_str(), k[0], k[1],
              r.in_range ? "" : " (extrapolated)");
  if (r.score)
    std::printf("%scost %.6g  max violation %.3e (dense %.3e)\n", r.polished ? "predicted: " : "", r.score->cost,
                r.score->max_violation, r.score->max_violation_dense);
  if (r.polished) {
    const polish::PolishResult& q = *r.polished;
    const std::string by = q.fell_back ? "full multi-start solve"
                                       : q.method + (q.sqp_stop.empty() ? "" : " after the SQP stopped: " + q.sqp_stop);
    std::printf("polish: %s by %s in %d iterations, %.3f s (%d refinements%s)\n", q.status.c_str(), by.c_str(),
                q.polish_iterations, q.polish_seconds, q.refinements, q.tries > 1 ? ", second try" : "");
    std::printf("polished: cost %.6g  max violation %.3e (dense %.3e, worst %s)\n", q.cost, q.max_violation,
                q.max_violation_dense, q.worst_constraint.c_str());
  }
  const Eigen::VectorXd& x = r.polished ? r.polished->x : r.x;
  const Eigen::VectorXd& p = r.polished ? r.polished->p : r.p;
  std::printf("p (%d, joint-major):", pred.pDim());
  for (int i = 0; i < p.size(); ++i) std::printf("%s%.6g", i % 8 == 0 ? "\n  " : " ", p[i]);
  std::printf("\nz (%d):", pred.zDim());
  for (int i = 0; i < pred.zDim(); ++i) std::printf("%s%.6g", i % 8 == 0 ? "\n  " : " ", x[i]);
  std::printf("\nw (%d):", pred.wDim());
  for (int i = pred.zDim(); i < x.size(); ++i) std::printf(" %.6g", x[i]);
  std::printf("\n");
}

void checkModelRobot(const learn::Predictor& pred, const std::string& urdf) {
  std::ifstream in(urdf);
  std::ostringstream text;
  text << in.rdbuf();
  try {
    pred.checkRobot(text.str());
  } catch (const learn::ModelFileError& e) {
    throw UsageError(e.what());
  }
}

void addPredictCommand(CLI::App& app) {
  struct Args {
    std::string model, urdf;
    double ks = 0.6, kt = 0.8;
    pipeline::PredictOptions o;
    bool json = false, fallback = false, no_second_try = false;
    std::string method = "auto";
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("predict", "Predict the optimal gait of a task point from a model file");
  cmd->add_option("--model", a->model, "Model file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--ks", a->ks, "Stride length k_s, m")->required()->check(finiteIn(gait::kKsMin, gait::kKsMax, "m"));
  cmd->add_option("--kt", a->kt, "Step time k_t, s")->required()->check(finiteIn(gait::kKtMin, gait::kKtMax, "s"));
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->add_option("--trajectory", a->o.trajectory_path, "Write the trajectory (q, q̇, q̈, torques, wrenches) as CSV");
  cmd->add_option("--dt", a->o.dt, "Time step of the trajectory CSV, s")
      ->capture_default_str()
      ->check(finiteIn(1e-5, 0.1, "s"));
  cmd->add_flag("--strict", a->o.strict, "Refuse task points outside the trained range (exit 2)");
  cmd->add_flag("--score", a->o.score, "Also evaluate the NLP's cost and constraints at the prediction");
  cmd->add_option("--urdf", a->urdf, "Check that the model was trained for this robot")->check(CLI::ExistingFile);
  cmd->add_flag("--polish", a->o.polish,
                "Polish the prediction into a dense-feasible optimum (SQP or warm-started Ipopt); exit 3 if it fails");
  cmd->add_flag("--fallback", a->fallback, "With --polish: a failed polish falls back to the full multi-start solve");
  cmd->add_flag("--no-second-try", a->no_second_try,
                "With --polish: no second try (Ipopt's own start from the prediction) after a failed first");
  cmd->add_option("--polish-iterations", a->o.polish_options.max_iterations,
                  "With --polish: iterations per round of the first try (the SQP's, at most 12, and Ipopt's)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--polish-method", a->method,
                  "With --polish: sqp (a dense SQP, Ipopt where it stops short), ipopt, or auto (the method "
                  "measured best for the model's cost: today sqp for both)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "sqp", "ipopt"}));
  cmd->add_option("--polish-cost-rise", a->o.polish_options.sqp_cost_rise,
                  "With --polish: an SQP polish whose cost ends more than this fraction above the prediction's is "
                  "polished by Ipopt too, and the cheaper kept (-1: always)")
      ->capture_default_str()
      ->check(CLI::Range(-1.0, 1e9));
  cmd->callback([a] {
    if (a->fallback && !a->o.polish) throw UsageError("--fallback needs --polish");
    if (a->no_second_try && !a->o.polish) throw UsageError("--no-second-try needs --polish");
    a->o.polish_options.second_try = !a->no_second_try;
    a->o.polish_options.fallback = a->fallback;
    a->o.polish_options.method = polish::parseMethod(a->method);
    const learn::Predictor pred = loadPredictor(a->model);
    if (!a->urdf.empty()) checkModelRobot(pred, a->urdf);
    const Eigen::Vector2d k(a->ks, a->kt);
    const pipeline::Prediction r = pipeline::predictGait(pred, k, a->o);
    if (!r.in_range) std::fprintf(stderr, "gaitsweep: warning: %s; extrapolating\n", r.range_note.c_str());
    if (a->json) std::cout << predictionJson(pred, r, k, a->o.trajectory_path).dump() << "\n";
    else printPrediction(pred, r, k);
    if (r.polished && !r.polished->success) throw ExitCode{3};
  });
}

void addAssessCommand(CLI::App& app) {
  struct Args {
    std::string model;
    int points = 200, threads = 0;
    std::uint64_t seed = 7;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "assess", "Score a model's predictions on the dense time grid at seeded held-out points of its task range");
  cmd->add_option("--model", a->model, "Model file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--points", a->points, "Held-out points, uniform in the trained range")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", a->seed, "Seed of the held-out points (the same seed, the same points)")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Scoring threads (0: all cores; the numbers do not depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--json", a->json, "Print one JSON object (with every point's score)");
  cmd->callback([a] {
    const learn::Predictor pred = loadPredictor(a->model);
    const learn::ModelInfo& info = pred.info();
    const config::Definition def = config::fromTexts(info.config_text, info.urdf_text, "the model's config");
    const adaptive::Box box{info.ks_min, info.ks_max, info.kt_min, info.kt_max};
    const adaptive::Assessment r = adaptive::assess(
        def,
        [&](const Eigen::Vector2d& k) {
          Eigen::VectorXd x(pred.outputs());
          pred.predict(k, x);
          return x;
        },
        adaptive::heldOutPoints(box, a->points, a->seed), a->threads);
    const auto worst = std::max_element(r.points.begin(), r.points.end(), [](const auto& x, const auto& y) {
      return x.max_violation_dense < y.max_violation_dense;
    });
    if (a->json) {
      nlohmann::json j{{"model", a->model}, {"learner", info.learner}, {"train_samples", info.train_samples},
                       {"points", a->points}, {"seed", a->seed}, {"max_violation_dense", r.max},
                       {"median_violation_dense", r.median}, {"p90_violation_dense", r.p90},
                       {"dense_feasible_share", r.feasible_share}, {"dense_tol", def.config.problem.dense_tol},
                       {"worst", {{"ks", worst->k[0]}, {"kt", worst->k[1]}, {"constraint", worst->worst_constraint}}}};
      nlohmann::json& all = j["scores"] = nlohmann::json::array();
      for (const adaptive::PointScore& p : r.points)
        all.push_back({{"ks", p.k[0]}, {"kt", p.k[1]}, {"max_violation_dense", p.max_violation_dense},
                       {"worst_constraint", p.worst_constraint}});
      std::cout << j.dump() << "\n";
      return;
    }
    std::printf("%s (%s, %d training points) at %d held-out points (seed %llu):\n", a->model.c_str(),
                info.learner.c_str(), info.train_samples, a->points, static_cast<unsigned long long>(a->seed));
    std::printf("  dense violation max %.3g, p90 %.3g, median %.3g; %.1f %% within dense_tol %.3g\n", r.max, r.p90,
                r.median, 100 * r.feasible_share, def.config.problem.dense_tol);
    std::printf("  worst at (ks, kt) = (%.3f, %.3f): %s\n", worst->k[0], worst->k[1], worst->worst_constraint.c_str());
  });
}

}  // namespace

learn::Predictor loadPredictor(const std::string& path) {
  try {
    return learn::Predictor::load(path);
  } catch (const learn::ModelFileError& e) {
    throw UsageError(e.what());
  }
}

void printLearning(const pipeline::LearningReport& r, const std::string& model_path, bool json) {
  if (json) std::cout << learningJson(r, model_path).dump() << "\n";
  else printLearningText(r, model_path);
}

void addLearnCommands(CLI::App& app) {
  addEvaluateCommand(app);
  addCurateCommand(app);
  addTrainCommand(app);
  addExportCommand(app);
  addPredictCommand(app);
  addAssessCommand(app);
}

}  // namespace gaitsweep::cli
