#pragma once
/// \file
/// A sweep on this machine: an embedded coordinator on an ephemeral loopback port and local
/// worker processes that it spawns, supervises and reaps (the main job of `gaitsweep run`).

#include <atomic>
#include <functional>
#include <string>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/coordinator/coordinator.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::coordinator {

struct LocalSweepOptions {
  int workers = 2;                             //!< local worker processes
  int prefetch = 1;                            //!< leases each worker holds
  std::string worker_binary = "/proc/self/exe";  //!< a `gaitsweep` binary (run as `BINARY worker ...`)
  std::string urdf_text;  //!< the robot, when not read from [robot] urdf (a database's own, for validate)
};

/// Serves the sweep of `config` in `store` to `workers` local processes until it has
/// finished or `stop` is set; the workers are stopped and reaped before it returns.
Outcome runLocalSweep(store::Store& store, const config::Config& config, const LocalSweepOptions& options,
                      const std::atomic<bool>& stop,
                      const std::function<void(const store::Progress&)>& progress = {});

}  // namespace gaitsweep::coordinator
