#pragma once
// Counts every global operator new of the test binary that includes this header (include it
// in exactly one source file per binary), so that tests can assert a hot path allocates nothing.
// GCC's mismatch analysis is confused by replaced operators in inlined gtest code.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <atomic>
#include <cstdlib>
#include <new>

namespace gaitsweep::testing {
inline std::atomic<long> g_allocations{0};
}  // namespace gaitsweep::testing

void* operator new(std::size_t size) {
  ++gaitsweep::testing::g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
