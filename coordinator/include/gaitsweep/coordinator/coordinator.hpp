#pragma once
/// \file
/// The sweep coordinator: a ZeroMQ ROUTER that hands task leases to workers, takes their
/// heartbeats and results, and keeps every state change in the Store (results are
/// committed before they are acknowledged). It resumes from the database after a restart.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::coordinator {

struct CoordinatorOptions {
  std::string bind = "tcp://127.0.0.1:*";  //!< ZeroMQ endpoint; "*" picks a free port
  double heartbeat_seconds = 1.0;          //!< Paranoid Pirate interval
  int liveness = 3;                        //!< missed heartbeats before a lease expires
  int max_attempts = 3;                    //!< expired leases before a task fails
  std::string curve_dir;                   //!< CURVE keys (see gaitsweep::keys); empty: plain TCP
};

/// The [sweep] heartbeat, liveness and max_attempts of a config, with an endpoint and keys.
CoordinatorOptions optionsFrom(const config::Config& config, const std::string& bind,
                               const std::string& curve_dir = "");

/// A new CURVE key pair (Z85 public, Z85 secret).
std::pair<std::string, std::string> generateKeyPair();

/// Counters of what the coordinator dropped or rejected (for logs and tests; readable from
/// another thread while it serves).
struct Counters {
  std::atomic<long> messages{0}, dropped{0}, results_counted{0}, results_stale{0},
      results_rejected{0};
  std::atomic<long> handshakes_refused{0};  //!< CURVE clients whose key is not allowed
};

class Coordinator {
 public:
  /// Opens the sweep in the store (checking the config hash on resume) and plans its tasks.
  Coordinator(store::Store& store, const config::Config& config, CoordinatorOptions options);
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  /// Binds the socket; returns the actual endpoint (with the port when "*" was given).
  std::string bind();
  /// Serves until the sweep is complete (returns true) or `stop` becomes true (false).
  /// `progress` is called about once per heartbeat interval.
  bool serve(const std::atomic<bool>& stop,
             const std::function<void(const store::Progress&)>& progress = {});
  const Counters& counters() const { return counters_; }

 private:
  struct Impl;
  Impl* impl_;
  Counters counters_;
};

/// Seconds since the epoch (the store's clock).
double now();

}  // namespace gaitsweep::coordinator
