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

void addRunCommand(CLI::App& app);
void addSolveCommand(CLI::App& app);
void addSweepCommands(CLI::App& app);

}  // namespace gaitsweep::cli

#include "gaitsweep/config/config.hpp"

namespace gaitsweep::cli {
/// An embedded coordinator on an ephemeral loopback port with `workers` local worker
/// processes, until the sweep completes (0) or a signal stops it (130).
int runEmbeddedSweep(const config::Config& cfg, const std::string& db_path, int workers, bool quiet,
                     int prefetch = 1);
void addRobotCommand(CLI::App& app);
void addLearnCommands(CLI::App& app);
/// Curation, evaluation and training of the best learner on a completed sweep database
/// (stored there, and written to `out` when given). `quick`: small grids.
int runLearningStages(const std::string& db_path, const std::string& out, bool quick, bool json, bool quiet,
                      const std::vector<std::string>& learners = {});

}  // namespace gaitsweep::cli
