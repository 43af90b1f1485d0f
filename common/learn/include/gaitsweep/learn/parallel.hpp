#pragma once
/// \file
/// Independent cells on several threads (learners' outputs, evaluation cells).

#include <functional>

namespace gaitsweep::learn {

/// `requested` threads, or (0) one per core.
int threadCount(int requested);

/// fn(i) for every i in [0, n) on `threads` threads (1: in order, inline). Cells write only
/// their own slots; the first exception is rethrown once all threads have stopped.
void parallelFor(int n, int threads, const std::function<void(int)>& fn);

}  // namespace gaitsweep::learn
