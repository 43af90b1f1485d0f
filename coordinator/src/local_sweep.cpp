#include "gaitsweep/coordinator/local_sweep.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

namespace gaitsweep::coordinator {
namespace {

/// Waits up to `seconds` for a child, then kills it.
void reap(pid_t pid, double seconds) {
  int status = 0;
  for (double waited = 0; waited < seconds; waited += 0.05) {
    if (waitpid(pid, &status, WNOHANG) != 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (waitpid(pid, &status, WNOHANG) == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
}

}  // namespace

Outcome runLocalSweep(store::Store& store, const config::Config& config, const LocalSweepOptions& options,
                      const std::atomic<bool>& stop, const std::function<void(const store::Progress&)>& progress) {
  CoordinatorOptions co = optionsFrom(config, "tcp://127.0.0.1:*");
  co.urdf_text = options.urdf_text;
  Coordinator coord(config, co);
  const std::string endpoint = coord.endpoint();
  const std::string prefetch = std::to_string(options.prefetch);
  std::vector<pid_t> children;
  for (int i = 0; i < options.workers; ++i) {
    const std::string id = "local-" + std::to_string(i);
    const pid_t pid = fork();
    if (pid == 0) {
      execl(options.worker_binary.c_str(), "gaitsweep", "worker", "--connect", endpoint.c_str(), "--id", id.c_str(),
            "--give-up", "30", "--prefetch", prefetch.c_str(), "--config-hash", coord.configHash().c_str(),
            "--urdf-hash", coord.urdfHash().c_str(), "--quiet", static_cast<char*>(nullptr));
      _exit(127);
    }
    if (pid > 0) children.push_back(pid);
  }
  Outcome outcome = Outcome::kStopped;
  try {
    outcome = coord.serve(store, stop, progress);
  } catch (...) {
    for (const pid_t pid : children) kill(pid, SIGTERM);
    for (const pid_t pid : children) reap(pid, 5.0);
    throw;
  }
  // Finished: the workers got a Shutdown and exit by themselves; stopped: tell them.
  if (outcome == Outcome::kStopped)
    for (const pid_t pid : children) kill(pid, SIGTERM);
  for (const pid_t pid : children) reap(pid, 5.0);
  return outcome;
}

}  // namespace gaitsweep::coordinator
