#pragma once
// A one-line progress bar with an ETA on stderr (only when stderr is a terminal, so logs
// and pipes stay clean).

#include <chrono>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace gaitsweep::cli {

class Progress {
 public:
  explicit Progress(std::string label)
      : label_(std::move(label)), start_(std::chrono::steady_clock::now()),
        tty_(isatty(fileno(stderr)) != 0) {}

  void update(int done, int total) {
    if (!tty_ || total <= 0) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = done > 0 ? elapsed * (total - done) / done : 0.0;
    const int width = 30, filled = width * done / total;
    std::fprintf(stderr, "\r%s [%s%s] %d/%d  %.0f%%  ETA %.0f s ", label_.c_str(),
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done,
                 total, 100.0 * done / total, eta);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::string label_;
  std::chrono::steady_clock::time_point start_;
  bool tty_;
};

}  // namespace gaitsweep::cli
