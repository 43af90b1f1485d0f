#pragma once
/// \file
/// A sweep worker: a ZeroMQ DEALER that says hello, receives the problem definition (no
/// files needed) and a session token, then asks for tasks and solves them in the order it
/// received them. Every heartbeat interval, solving or idle, it sends a heartbeat listing
/// every lease it holds (running and queued). It reconnects with exponential back-off when
/// the coordinator goes silent (keeping the task it is solving, and its queue when the new
/// Welcome is for the same sweep), and stops on Shutdown or when `stop` is set (an abandoned
/// task's lease simply lapses).

#include <atomic>
#include <string>

namespace gaitsweep::worker {

struct WorkerOptions {
  std::string connect;               //!< coordinator endpoint, tcp://HOST:PORT
  std::string id;                    //!< worker id; default host:pid
  double reconnect_initial = 0.25;   //!< s, first back-off
  double reconnect_max = 8.0;        //!< s, back-off ceiling
  double give_up_seconds = 0.0;      //!< stop after this long without a coordinator (0: never)
  std::string curve_dir;             //!< CURVE keys: KEY.key, KEY.pub and coordinator.pub
  std::string curve_key = "worker";  //!< name of this worker's key pair in curve_dir
  int prefetch = 1;                  //!< tasks held at once (more hides the round trip of short tasks)
  std::string expect_config_hash;    //!< refuse a coordinator serving another config ("" : any)
  std::string expect_urdf_hash;      //!< refuse a coordinator serving another robot ("" : any)
};

/// How a worker ended.
enum class WorkerExit {
  kShutdown,  //!< the coordinator said the sweep has finished
  kStopped,   //!< `stop` was set (a signal)
  kGaveUp,    //!< give_up_seconds without a coordinator
};

struct WorkerReport {
  WorkerExit exit = WorkerExit::kStopped;
  int results_sent = 0;
  std::string reason;  //!< the Shutdown's reason, or why it gave up
};

/// Runs until Shutdown, `stop`, or give_up_seconds without a coordinator. Throws
/// std::invalid_argument when the coordinator refuses this worker's CURVE key, when the
/// CURVE handshake fails, or when the coordinator serves another sweep than the expected
/// hashes name (each names the endpoint and what differs).
WorkerReport runWorker(const WorkerOptions& options, const std::atomic<bool>& stop);

}  // namespace gaitsweep::worker
