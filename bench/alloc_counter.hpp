#pragma once
// Heap allocations counted by interposing glibc's malloc family (alloc_counter.cpp).
#include <cstddef>

#include <benchmark/benchmark.h>

namespace bench {

std::size_t allocations();  // allocations since the program started

/// Runs `body` once per benchmark iteration and reports the heap allocations per call as the
/// counter `allocs_per_call`.
template <class Body>
void with_allocation_counter(benchmark::State& state, Body body) {
  const std::size_t before = allocations();
  for (auto _ : state) body();
  state.counters["allocs_per_call"] =
      benchmark::Counter(static_cast<double>(allocations() - before), benchmark::Counter::kAvgIterations);
}

}  // namespace bench
