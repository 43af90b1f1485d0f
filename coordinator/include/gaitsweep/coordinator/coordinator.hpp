#pragma once
/// \file
/// The sweep coordinator: a ZeroMQ ROUTER that hands task leases to workers, takes their
/// heartbeats and results, and keeps every state change in the Store (results are
/// committed before they are acknowledged). It resumes from the database after a restart.
///
/// The rules it keeps (README, "The service's rules"):
///  - only a peer that completed the handshake (Hello → Welcome → Ready with the Welcome's
///    session token) is served;
///  - lease ids are random 64-bit numbers bound to the routing id of the peer that holds
///    them; a result or a renewal counts only from that holder, and anything else is dropped
///    without being stored (counted, by reason, in `dropped_message`);
///  - every heartbeat lists the leases its worker holds and renews exactly those;
///  - sends never block (a message to a peer whose queue is full is dropped; the lease rules
///    recover it), peers that go silent are forgotten, and one peer holds at most
///    `max_held` leases;
///  - the sweep's identity (config and URDF hashes) is checked on resume; a vanished
///    database stops the coordinator with an error.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::coordinator {

struct CoordinatorOptions {
  std::string bind = "tcp://127.0.0.1:*";  //!< ZeroMQ endpoint; "*" picks a free port
  double heartbeat_seconds = 1.0;          //!< Paranoid Pirate interval
  int liveness = 3;                        //!< missed heartbeats before a lease lapses
  int max_attempts = 3;                    //!< charged lapses (or rejected results) before a task fails
  std::string curve_dir;                   //!< CURVE keys (see gaitsweep::keys); empty: plain TCP
  int max_held = 1024;                     //!< leases one worker may hold at once
  std::size_t max_peers = 100000;          //!< peers remembered at once (the rest wait until some are forgotten)
  std::string urdf_text;                   //!< the robot; empty: read from the config's [robot] urdf
};

/// The [sweep] heartbeat, liveness and max_attempts of a config, with an endpoint and keys.
CoordinatorOptions optionsFrom(const config::Config& config, const std::string& bind,
                               const std::string& curve_dir = "");

/// A new CURVE key pair (Z85 public, Z85 secret).
std::pair<std::string, std::string> generateKeyPair();

/// How serving ended.
enum class Outcome {
  kComplete,    //!< every task is done
  kIncomplete,  //!< nothing is pending or leased, but some tasks failed for good (see retry)
  kStopped,     //!< `stop` was set (a signal)
};
const char* outcomeName(Outcome outcome);

/// Counters of what the coordinator took, dropped or rejected (for logs and tests; readable
/// from another thread while it serves).
struct Counters {
  std::atomic<long> messages{0};          //!< frames received
  std::atomic<long> dropped{0};           //!< frames that were not a valid message of the protocol
  std::atomic<long> unauthenticated{0};   //!< Ready without the session token of a completed handshake
  std::atomic<long> results_counted{0}, results_stale{0}, results_rejected{0};
  std::atomic<long> results_dropped{0};   //!< results from a peer that does not hold the lease
  std::atomic<long> handshakes_refused{0};  //!< CURVE clients whose key is not allowed
  std::atomic<long> sends_dropped{0};     //!< messages not sent because the peer's queue was full
  std::atomic<long> peers_forgotten{0};   //!< silent peers removed from memory
  std::atomic<long> peers_known{0};       //!< peers held in memory now (bounded: silent ones are forgotten)
};

class Coordinator {
 public:
  /// Loads the config's robot, reads the CURVE keys and binds the socket. Throws
  /// std::invalid_argument naming the endpoint (syntax, address in use) or the key file.
  Coordinator(const config::Config& config, CoordinatorOptions options);
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  /// The bound endpoint (with the port when "*" was given).
  const std::string& endpoint() const;
  /// The sweep's hashes (as workers can check them).
  const std::string& configHash() const;
  const std::string& urdfHash() const;
  /// Whether serve() sends the workers a Shutdown when no task is left (default). Off while a
  /// later stage (the validation's rollouts) will hand them more tasks: they stay connected,
  /// or reconnect when the coordinator serves again.
  void setShutdownWhenComplete(bool shutdown);

  /// Opens the sweep in `store` (checking its identity on resume), plans its tasks and
  /// serves until no task is pending or leased, or `stop` becomes true. `progress` is called
  /// about once per heartbeat interval. Throws store::StoreError when the database fails or
  /// vanishes (the batch in flight is rolled back and none of its replies is sent).
  Outcome serve(store::Store& store, const std::atomic<bool>& stop,
                const std::function<void(const store::Progress&)>& progress = {});

  /// One non-blocking turn of serving (messages, lease expiry, heartbeats), at most about
  /// twice per heartbeat interval: a long stage between two serve() calls (the learning)
  /// calls it now and then, so that the workers it keeps for the next stage stay connected.
  void pump(store::Store& store);

  const Counters& counters() const { return counters_; }
  /// Peers held in memory now (bounded: silent ones are forgotten); readable while it serves.
  std::size_t peersKnown() const { return static_cast<std::size_t>(counters_.peers_known.load()); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Counters counters_;
};

}  // namespace gaitsweep::coordinator
