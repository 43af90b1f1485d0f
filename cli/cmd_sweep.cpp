// The sweep service commands: `coordinator`, `worker`, `status`, `best`, `retry`, `keygen`,
// and the sweep part of `run` (an embedded coordinator with local worker processes).

#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <iostream>
#include <limits>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/coordinator/coordinator.hpp"
#include "gaitsweep/coordinator/local_sweep.hpp"
#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/keys/keys.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/pipeline/status.hpp"
#include "gaitsweep/store/store.hpp"
#include "gaitsweep/worker/worker.hpp"
#include "progress.hpp"
#include "validators.hpp"

namespace gaitsweep::cli {
namespace {

nlohmann::json statusJson(const pipeline::SweepStatus& s) {
  const store::Progress& p = s.progress;
  nlohmann::json failed = nlohmann::json::array();
  for (const store::FailedTask& f : s.failed_tasks)
    failed.push_back({{"task_id", f.task_id}, {"ks", f.ks}, {"kt", f.kt}, {"kind", f.kind},
                      {"attempts", f.attempts}, {"reason", f.reason}});
  nlohmann::json dropped = nlohmann::json::object();
  for (const store::DroppedCount& d : s.dropped_messages) dropped[d.reason] = d.count;
  nlohmann::json j{{"points_total", p.points_total},
                   {"points_with_best", s.points_with_best},
                   {"tasks_total", p.tasks_total},
                   {"tasks_pending", p.tasks_pending},
                   {"tasks_leased", p.tasks_leased},
                   {"tasks_done", p.tasks_done},
                   {"tasks_failed", p.tasks_failed},
                   {"failed_tasks", failed},
                   {"rollouts_total", p.rollouts_total},
                   {"rollouts_pending", p.rollouts_pending},
                   {"rollouts_leased", p.rollouts_leased},
                   {"rollouts_done", p.rollouts_done},
                   {"rollouts_failed", p.rollouts_failed},
                   {"rollouts_walked", p.rollouts_walked},
                   {"results_total", p.results_total},
                   {"converged_fraction", s.converged_fraction},
                   {"workers_total", p.workers_total},
                   {"workers_alive", s.workers_alive},
                   {"throughput_per_second", s.throughput_per_second},
                   {"eta_seconds", s.eta_seconds},
                   {"complete", s.complete},
                   {"finished", s.finished},
                   {"dropped_messages", dropped},
                   {"config_hash", s.config_hash},
                   {"urdf_hash", s.urdf_hash}};
  if (s.best_cost_range) j["best_cost_range"] = {s.best_cost_range->first, s.best_cost_range->second};
  j["points_grid"] = s.points_grid;
  j["points_adaptive"] = s.points_adaptive;
  j["adaptive_ended"] = s.adaptive_ended;
  nlohmann::json rounds = nlohmann::json::array();
  for (const store::AdaptiveRoundRow& r : s.adaptive_rounds) {
    nlohmann::json row{{"round", r.round},
                       {"criterion", r.criterion},
                       {"learner", r.learner},
                       {"training_points", r.training_points},
                       {"held_out_points", r.held_out_points},
                       {"points", r.points},
                       {"stop_reason", r.stop_reason}};
    row["held_out_max_violation"] = r.held_out_max_violation ? nlohmann::json(*r.held_out_max_violation) : nullptr;
    row["held_out_median_violation"] =
        r.held_out_median_violation ? nlohmann::json(*r.held_out_median_violation) : nullptr;
    rounds.push_back(row);
  }
  j["adaptive_rounds"] = rounds;
  j["seeding_rounds"] = s.seeding_rounds;
  j["points_best_from_seeding"] = s.points_best_from_seeding;
  return j;
}

/// The neighbour seeding rounds, one line (nothing without them).
void printSeeding(const nlohmann::json& j) {
  if (j["seeding_rounds"].get<int>() == 0) return;
  std::printf("seeding rounds %d: %d of %zu bests from a neighbour's start\n", j["seeding_rounds"].get<int>(),
              j["points_best_from_seeding"].get<int>(), j["points_with_best"].get<std::size_t>());
}

/// The adaptive rounds, one line each (nothing for a uniform sweep).
void printRounds(const nlohmann::json& j) {
  const nlohmann::json& rounds = j["adaptive_rounds"];
  if (rounds.empty() && j["points_adaptive"].get<int>() == 0) return;
  std::printf("adaptive rounds (%d grid + %d adaptive points)%s:\n", j["points_grid"].get<int>(),
              j["points_adaptive"].get<int>(), j["adaptive_ended"].get<bool>() ? ", ended" : "");
  for (const nlohmann::json& r : rounds) {
    const auto number = [&](const char* key) {
      return r[key].is_null() ? std::string("-") : (std::ostringstream() << r[key].get<double>()).str();
    };
    std::printf("  round %2d  %s on %3d points: held-out max %-10s median %-10s  %s\n", r["round"].get<int>(),
                r["learner"].get<std::string>().c_str(), r["training_points"].get<int>(),
                number("held_out_max_violation").c_str(), number("held_out_median_violation").c_str(),
                r["points"].get<int>() > 0 ? ("+" + std::to_string(r["points"].get<int>()) + " points (" +
                                              r["criterion"].get<std::string>() + ")").c_str()
                                           : ("ended: " + r["stop_reason"].get<std::string>()).c_str());
  }
}

void printStatus(const nlohmann::json& j) {
  const double eta = j["eta_seconds"].get<double>();
  std::printf("points %d (%zu with a best result)  tasks %d: %d pending, %d leased, %d done, %d failed\n"
              "results %d, converged %.0f %%  workers alive %d of %d  throughput %.2f/s  ETA %s\n",
              j["points_total"].get<int>(), j["points_with_best"].get<std::size_t>(), j["tasks_total"].get<int>(),
              j["tasks_pending"].get<int>(), j["tasks_leased"].get<int>(), j["tasks_done"].get<int>(),
              j["tasks_failed"].get<int>(), j["results_total"].get<int>(),
              100 * j["converged_fraction"].get<double>(), j["workers_alive"].get<int>(),
              j["workers_total"].get<int>(), j["throughput_per_second"].get<double>(),
              eta < 0 ? "unknown" : (std::to_string(static_cast<int>(eta)) + " s").c_str());
  if (j["rollouts_total"].get<int>() > 0)
    std::printf("rollouts %d: %d pending, %d leased, %d done (%d walked), %d failed\n", j["rollouts_total"].get<int>(),
                j["rollouts_pending"].get<int>(), j["rollouts_leased"].get<int>(), j["rollouts_done"].get<int>(),
                j["rollouts_walked"].get<int>(), j["rollouts_failed"].get<int>());
  if (j.contains("best_cost_range"))
    std::printf("best cost range [%g, %g]\n", j["best_cost_range"][0].get<double>(),
                j["best_cost_range"][1].get<double>());
  printRounds(j);
  printSeeding(j);
  const nlohmann::json& failed = j["failed_tasks"];
  if (!failed.empty()) {
    std::printf("failed tasks (put them back with `gaitsweep retry`):\n");
    for (std::size_t i = 0; i < failed.size() && i < 20; ++i)
      std::printf("  task %lld  %-8s ks %.4g kt %.4g  %d attempt(s): %s\n", failed[i]["task_id"].get<long long>(),
                  failed[i]["kind"].get<std::string>().c_str(), failed[i]["ks"].get<double>(),
                  failed[i]["kt"].get<double>(), failed[i]["attempts"].get<int>(),
                  failed[i]["reason"].get<std::string>().c_str());
    if (failed.size() > 20) std::printf("  ... and %zu more (--json lists all)\n", failed.size() - 20);
  }
  if (!j["dropped_messages"].empty()) {
    std::printf("messages dropped:");
    for (const auto& [reason, n] : j["dropped_messages"].items()) std::printf(" %s x%lld;", reason.c_str(), n.get<long long>());
    std::printf("\n");
  }
}

void printBestTable(const std::vector<store::BestRow>& rows) {
  std::printf("%6s %6s %-8s %12s %10s %10s %9s\n", "ks_m", "kt_s", "kind", "cost", "max_viol",
              "dense", "result_id");
  for (const store::BestRow& b : rows)
    std::printf("%6.3f %6.3f %-8s %12.6g %10.2e %10.2e %9lld\n", b.ks, b.kt, b.kind.c_str(), b.cost,
                b.max_violation, b.max_violation_dense, static_cast<long long>(b.result_id));
}

void addCoordinatorCommand(CLI::App& app) {
  struct Args {
    std::string config = dataFile("configs/default.toml"), db = "gaitsweep.db", bind = "tcp://0.0.0.0:5555";
    std::string curve_dir, model = "gaitsweep.model", select = "mse";
    bool no_learn = false, no_validate = false, no_report = false;
    int threads = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "coordinator", "Serve a sweep to remote workers over ZeroMQ; when it has finished, curate, evaluate and "
                     "train the best learner, then serve the validation's rollouts (Simbody) to the same workers. "
                     "Exit 0 complete, 4 incomplete (failed tasks), 130 stopped");
  cmd->add_flag("--no-validate", a->no_validate, "Stop before the validation (no rollouts)");
  cmd->add_flag("--no-report", a->no_report, "Do not write the report (<db>.report/) at the end");
  cmd->add_option("--threads", a->threads, "Threads of the learning stages and the validation's planning (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--model", a->model, "Where the best learner's model file goes")->capture_default_str();
  cmd->add_flag("--no-learn", a->no_learn, "Stop after the sweep (no curation, evaluation or training)");
  addSelectOption(*cmd, a->select);
  cmd->add_option("--config", a->config, "Config file")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--db", a->db, "Sweep database (created or resumed; one coordinator per database)")
      ->capture_default_str();
  cmd->add_option("--bind", a->bind, "ZeroMQ endpoint to bind, tcp://ADDR:PORT (PORT * for a free one)")
      ->capture_default_str();
  cmd->add_option("--curve-dir", a->curve_dir,
                  "CURVE keys: coordinator.key, and the allowed workers' *.pub (see keygen)");
  cmd->callback([a] {
    const std::atomic<bool>& stop = stopFlag();
    const config::Config cfg = config::loadConfig(a->config);
    // Endpoint and keys first: a bad --bind or --curve-dir fails before the database exists.
    coordinator::Coordinator coord(cfg, coordinator::optionsFrom(cfg, a->bind, a->curve_dir));
    store::Store db(a->db);
    std::fprintf(stderr, "coordinator: serving %s on %s\n", a->db.c_str(), coord.endpoint().c_str());
    std::fprintf(stderr, "coordinator: sweep of config hash %s, URDF hash %s\n", coord.configHash().c_str(),
                 coord.urdfHash().c_str());
    coordinator::StageOptions stages;
    stages.learn = !a->no_learn;
    stages.validate = !a->no_validate;
    stages.report = !a->no_report;
    stages.learning.threads = a->threads;
    stages.learning.model_path = a->model;
    stages.learning.select = a->select;
    stages.log = [](const std::string& line) { std::fprintf(stderr, "coordinator: %s\n", line.c_str()); };
    const coordinator::StageReport r = coordinator::serveStages(coord, db, cfg, stages, stop, [](const store::Progress&) {});
    std::fprintf(stderr, "coordinator: sweep %s\n", coordinator::outcomeName(r.sweep));
    if (r.learning)
      std::fprintf(stderr, "coordinator: model %s written to %s\n", r.learning->model.spec.c_str(), a->model.c_str());
    if (r.validation) {
      const store::Progress p = db.progress();
      std::fprintf(stderr, "coordinator: validation %s: %d rollouts done, %d walked, %d failed\n",
                   coordinator::outcomeName(r.validated), p.rollouts_done, p.rollouts_walked, p.rollouts_failed);
    }
    if (r.report)
      std::fprintf(stderr, "coordinator: report %s (%zu figure files)\n", r.report->index.c_str(), r.report->figures.size());
    else if (stages.report && r.overall() != coordinator::Outcome::kStopped)
      std::fprintf(stderr, "coordinator: report not written: %s\n", r.not_reported.c_str());
    if (const int code = outcomeCode(r.overall(), a->db)) throw ExitCode{code};
  });
}

void addWorkerCommand(CLI::App& app) {
  struct Args {
    worker::WorkerOptions o;
    std::string config;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("worker", "Solve tasks for a coordinator (needs no files)");
  cmd->add_option("--connect", a->o.connect, "Coordinator endpoint, tcp://HOST:PORT")->required();
  cmd->add_option("--id", a->o.id, "Worker id (default host:pid)");
  cmd->add_option("--curve-dir", a->o.curve_dir, "CURVE keys: coordinator.pub and this worker's KEY.key / KEY.pub");
  cmd->add_option("--key", a->o.curve_key, "Name of this worker's key pair in --curve-dir")->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "No summary line on exit");
  cmd->add_option("--prefetch", a->o.prefetch, "Tasks held at once (more hides the round trip of very short tasks)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--give-up", a->o.give_up_seconds, "Exit after this many seconds without a coordinator (0: never)")
      ->capture_default_str()
      ->check(finiteIn(0, 1e6, "s"));
  auto* config = cmd->add_option("--config", a->config,
                                 "Serve only the sweep of this config and its URDF (checks both hashes)")
                     ->check(CLI::ExistingFile);
  cmd->add_option("--config-hash", a->o.expect_config_hash, "Serve only the sweep of this config hash")
      ->check(hexHash())
      ->excludes(config);
  cmd->add_option("--urdf-hash", a->o.expect_urdf_hash, "Serve only the sweep of this URDF hash")
      ->check(hexHash())
      ->excludes(config);
  cmd->callback([a] {
    const std::atomic<bool>& stop = stopFlag();
    if (!a->config.empty()) {
      const config::Config cfg = config::loadConfig(a->config);
      a->o.expect_config_hash = model::problemHash(cfg.text);
      a->o.expect_urdf_hash = model::hashHex(model::loadModel(cfg.robot.urdf, cfg.robot.gravity).urdf_text);
    }
    const worker::WorkerReport r = worker::runWorker(a->o, stop);
    if (!a->quiet) {
      const char* how = r.exit == worker::WorkerExit::kShutdown ? "shut down" :
                        r.exit == worker::WorkerExit::kGaveUp ? "gave up" : "stopped";
      std::fprintf(stderr, "worker: %s (%s); %d result(s) sent\n", how, r.reason.c_str(), r.results_sent);
    }
    // Exit 0 also when stopped by a signal: stopping a worker is how pools shrink (systemd,
    // Kubernetes, Slurm); its leases simply lapse.
  });
}

void addKeygenCommand(CLI::App& app) {
  struct Args {
    std::string out;
    std::vector<std::string> names{"coordinator", "worker"};
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "keygen", "Create CURVE key pairs (NAME.pub, NAME.key) for coordinator and workers");
  cmd->add_option("--out", a->out, "Folder for the keys")->required();
  cmd->add_option("--name", a->names, "Key pair names")->capture_default_str();
  cmd->callback([a] {
    for (const std::string& name : a->names) {
      const auto [pub, sec] = coordinator::generateKeyPair();
      keys::writeKeyPair(a->out, name, pub, sec);
      std::printf("%s/%s.pub  %s\n", a->out.c_str(), name.c_str(), pub.c_str());
    }
  });
}

void addStatusCommand(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db";
    bool json = false, watch = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("status", "Progress of a sweep (readable while it runs; opens it read-only)");
  cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->add_flag("--watch", a->watch, "Refresh every 2 s until the sweep has finished");
  cmd->callback([a] {
    const std::atomic<bool>& stop = stopFlag();
    store::Store db(a->db, store::Access::kRead);
    do {
      const nlohmann::json j = statusJson(pipeline::sweepStatus(db));
      if (a->json) std::cout << j.dump() << std::endl;
      else printStatus(j);
      if (!a->watch || j["finished"].get<bool>()) break;
      for (int i = 0; i < 20 && !stop.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    } while (!stop.load());
  });
}

void addBestCommand(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db";
    std::optional<double> ks, kt;
    bool json = false, csv = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("best", "Best solution per grid point (or of the nearest point)");
  cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--ks", a->ks, "Stride length of the point wanted, m")->check(finiteIn(gait::kKsMin, gait::kKsMax, "m"));
  cmd->add_option("--kt", a->kt, "Step time of the point wanted, s")->check(finiteIn(gait::kKtMin, gait::kKtMax, "s"));
  auto* json = cmd->add_flag("--json", a->json, "Print a JSON list of objects");
  cmd->add_flag("--csv", a->csv, "Print CSV")->excludes(json);
  cmd->callback([a] {
    if (a->ks.has_value() != a->kt.has_value()) throw UsageError("--ks and --kt go together");
    store::Store db(a->db, store::Access::kRead);
    std::vector<store::BestRow> rows = db.bestPerPoint();
    if (a->ks) {
      const auto near = pipeline::nearest(rows, *a->ks, *a->kt);
      if (!near) throw UsageError("database '" + a->db + "' has no converged result yet");
      const std::size_t k = near->first;
      if (near->second > 1e-9)
        std::fprintf(stderr, "best: (%g, %g) is not a grid point; the nearest is (%g, %g)\n", *a->ks, *a->kt,
                     rows[k].ks, rows[k].kt);
      rows = {rows[k]};
    }
    printBest(rows, a->json, a->csv);
  });
}

void addRetryCommand(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db";
    std::optional<std::int64_t> task;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "retry", "Put the tasks that failed for good back to pending (attempts reset); a resumed coordinator or "
               "`run` serves them");
  cmd->add_option("--db", a->db, "Sweep database (not while a coordinator serves it)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  cmd->add_option("--task", a->task, "Only this task id (see `status`)")->check(wholeIn(INT64_MAX));
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->callback([a] {
    store::Store db(a->db);
    const int n = db.retryFailed(a->task);
    if (a->json) {
      std::cout << nlohmann::json{{"retried", n}, {"db", a->db}}.dump() << "\n";
      return;
    }
    std::printf("%d failed task(s) put back to pending in %s; resume the sweep to solve them\n", n, a->db.c_str());
  });
}

}  // namespace

int outcomeCode(coordinator::Outcome o, const std::string& db) {
  if (o == coordinator::Outcome::kStopped) return 130;
  if (o == coordinator::Outcome::kIncomplete) {
    std::fprintf(stderr,
                 "gaitsweep: sweep incomplete: some tasks failed for good (`gaitsweep status --db %s` lists them; "
                 "`gaitsweep retry --db %s` puts them back)\n",
                 db.c_str(), db.c_str());
    return kExitIncomplete;
  }
  return 0;
}

void printBest(const std::vector<store::BestRow>& rows, bool json, bool csv) {
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const store::BestRow& b : rows)
      out.push_back({{"ks", b.ks}, {"kt", b.kt}, {"cost", b.cost}, {"max_violation", b.max_violation},
                     {"max_violation_dense", b.max_violation_dense}, {"kind", b.kind},
                     {"result_id", b.result_id}, {"p", b.p}, {"w", b.w}});
    std::cout << out.dump() << "\n";
  } else if (csv) {
    std::printf("ks,kt,cost,max_violation,max_violation_dense,kind,result_id");
    const std::size_t np = rows.empty() ? 0 : rows[0].p.size(), nw = rows.empty() ? 0 : rows[0].w.size();
    for (std::size_t i = 0; i < np; ++i) std::printf(",p%zu", i);
    for (std::size_t i = 0; i < nw; ++i) std::printf(",w%zu", i);
    std::printf("\n");
    for (const store::BestRow& b : rows) {
      std::printf("%.17g,%.17g,%.17g,%.17g,%.17g,%s,%lld", b.ks, b.kt, b.cost, b.max_violation,
                  b.max_violation_dense, b.kind.c_str(), static_cast<long long>(b.result_id));
      for (const double v : b.p) std::printf(",%.17g", v);
      for (const double v : b.w) std::printf(",%.17g", v);
      std::printf("\n");
    }
  } else {
    printBestTable(rows);
  }
}

void addSweepCommands(CLI::App& app) {
  addCoordinatorCommand(app);
  addWorkerCommand(app);
  addKeygenCommand(app);
  addStatusCommand(app);
  addBestCommand(app);
  addRetryCommand(app);
}

}  // namespace gaitsweep::cli
