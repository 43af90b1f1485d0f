// SIGINT and SIGTERM set one flag that long-running commands poll (ZeroMQ polls return early).

#include <signal.h>

#include <atomic>

#include "commands.hpp"

namespace gaitsweep::cli {
namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

}  // namespace

const std::atomic<bool>& stopFlag() {
  static const bool installed = [] {
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    return true;
  }();
  (void)installed;
  return g_stop;
}

}  // namespace gaitsweep::cli
