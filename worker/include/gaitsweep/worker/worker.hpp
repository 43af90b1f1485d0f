#pragma once
/// \file
/// A sweep worker: a ZeroMQ DEALER that says hello, receives the problem definition (no
/// files needed), then asks for tasks, solves them while heartbeating, and reports results.
/// It reconnects with exponential back-off when the coordinator goes silent and stops on
/// Shutdown or when `stop` is set (an abandoned task's lease simply expires).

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
};

/// Runs until Shutdown, `stop`, or give_up_seconds without a coordinator. Returns the number
/// of results sent.
int runWorker(const WorkerOptions& options, const std::atomic<bool>& stop);

}  // namespace gaitsweep::worker
