#pragma once
// Subcommand registration. Each command parses its flags, calls the libraries and prints;
// it holds no domain logic.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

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
/// 130 stopped by SIGINT/SIGTERM.
constexpr int kExitIncomplete = 4;

void addRunCommand(CLI::App& app);
void addSolveCommand(CLI::App& app);
void addSweepCommands(CLI::App& app);

}  // namespace gaitsweep::cli

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::cli {
/// An embedded coordinator on an ephemeral loopback port with `workers` local worker
/// processes, until the sweep has finished (0; kExitIncomplete with failed tasks) or a
/// signal stops it (130).
int runEmbeddedSweep(const config::Config& cfg, store::Store& db, int workers, bool quiet, int prefetch = 1);
void addRobotCommand(CLI::App& app);
void addLearnCommands(CLI::App& app);
/// Curation, evaluation and training of the best learner on a finished sweep database
/// (stored there, and written to `out` when given). `quick`: small grids.
int runLearningStages(store::Store& db, const std::string& out, bool quick, bool json, bool quiet,
                      const std::vector<std::string>& learners = {});

}  // namespace gaitsweep::cli
