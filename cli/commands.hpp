#pragma once
// Subcommand registration. Each command parses its flags, calls the libraries and prints;
// it holds no domain logic.

#include <CLI/CLI.hpp>

namespace gaitsweep::cli {

/// Raised for bad command-line input that CLI11 cannot check itself; exits with code 2.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

void addRunCommand(CLI::App& app);
void addRobotCommand(CLI::App& app);

}  // namespace gaitsweep::cli
