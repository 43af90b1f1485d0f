#pragma once
/// \file
/// The `main` of a bench program that reads user input (a model file, a task point): an
/// exception it cannot handle is one line on stderr and exit 2, not an abort.

#include <cstdio>
#include <exception>

namespace gaitsweep::bench {

inline int guardedMain(int argc, char** argv, int (*run)(int, char**)) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
    return 2;
  }
}

}  // namespace gaitsweep::bench
