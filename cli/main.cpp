// gaitsweep: libraries of globally optimal walking trajectories for a planar biped.

#include <exception>
#include <iostream>

#include "commands.hpp"
#include "gaitsweep/store/store.hpp"

#ifndef GAITSWEEP_VERSION
#define GAITSWEEP_VERSION "unknown"
#endif

int main(int argc, char** argv) {
  CLI::App app{"gaitsweep: builds libraries of globally optimal walking trajectories for a "
               "planar biped and generalizes them with machine learning."};
  app.set_version_flag("--version", GAITSWEEP_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);
  gaitsweep::cli::addRunCommand(app);
  gaitsweep::cli::addScanCommand(app);
  gaitsweep::cli::addRobotCommand(app);
  gaitsweep::cli::addSolveCommand(app);
  gaitsweep::cli::addSweepCommands(app);
  gaitsweep::cli::addLearnCommands(app);
  gaitsweep::cli::addSimCommands(app);
  gaitsweep::cli::addWalkCommand(app);
  gaitsweep::cli::addReportCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const gaitsweep::cli::ExitCode& e) {
    return e.code;
  } catch (const std::invalid_argument& e) {
    std::cerr << "gaitsweep: error: " << e.what() << "\n";
    return 2;
  } catch (const gaitsweep::store::StoreError& e) {  // the database or its disk: named, not internal
    std::cerr << "gaitsweep: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "gaitsweep: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
