#pragma once
// Subcommand registration. Each command parses its flags, calls the libraries and prints;
// it holds no domain logic.

#include <atomic>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace gaitsweep::cli {

/// Raised for bad command-line input that CLI11 cannot check itself; exits with code 2.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// Thrown after a command printed its result, to end with a non-zero exit status (e.g. 3
/// when a solve did not converge) without an error message.
struct ExitCode {
  int code;
};

/// Exit codes (README, "Exit codes"): 0 done, 1 a fault (internal, or of the database or its
/// disk), 2 bad input, 3 a solve did not converge, 4 the sweep finished with failed tasks,
/// 130 stopped by SIGINT/SIGTERM. `rollout` ends with 3 when the gait did not walk.
constexpr int kExitIncomplete = 4;

void addRunCommand(CLI::App& app);
void addScanCommand(CLI::App& app);
void addSolveCommand(CLI::App& app);
void addSweepCommands(CLI::App& app);
/// `rollout` and `validate`: gaits walked in Simbody.
void addSimCommands(CLI::App& app);
/// `walk`: a sequence of steps from a model, blended and walked in Simbody.
void addWalkCommand(CLI::App& app);
/// `report` and `dashboard`: what people look at.
void addReportCommands(CLI::App& app);

}  // namespace gaitsweep::cli

#include "gaitsweep/coordinator/stages.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/pipeline/stages.hpp"
#include "gaitsweep/sim/rollout.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::cli {
void addRobotCommand(CLI::App& app);
void addLearnCommands(CLI::App& app);
/// Prints the learning stages' report: a summary, or (json) one object.
void printLearning(const pipeline::LearningReport& report, const std::string& model_path, bool json);
/// `--select mse|violation` (pipeline::EvaluateOptions::select) on a command that runs the
/// learning stages.
void addSelectOption(CLI::App& cmd, std::string& select);
/// The exit code of a sweep's outcome (0, kExitIncomplete or 130), saying what to do on stderr
/// when it finished with failed tasks.
int outcomeCode(coordinator::Outcome outcome, const std::string& db);
/// The best result per point as a table, a JSON list (`json`) or CSV (`csv`).
void printBest(const std::vector<store::BestRow>& rows, bool json, bool csv);
/// The rollout summary (view rollout_summary) of one settings hash ("" all) as JSON rows, and
/// as a table.
nlohmann::json rolloutSummaryJson(const store::Store& db, const std::string& settings_hash);
void printRolloutSummary(const nlohmann::json& rows);
/// A rollout's verdict and metrics as the JSON keys `rollout` prints (`walk` adds to them).
nlohmann::json rolloutMetricsJson(const sim::RolloutResult& r);
/// A model file, or a UsageError (exit 2) naming the file and what is wrong with it.
learn::Predictor loadPredictor(const std::string& path);

/// A file the CLI ships (configs/default.toml, models/biped6.urdf): the path in the working
/// directory when it exists there, else the installed copy under <prefix>/share/gaitsweep,
/// else the relative path unchanged.
std::string dataFile(const std::string& relative);
/// The stop flag that SIGINT and SIGTERM set (installed on first use).
const std::atomic<bool>& stopFlag();

}  // namespace gaitsweep::cli
