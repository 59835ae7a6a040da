#pragma once
// Heap allocations counted by a replaced global operator new (alloc_counter.cpp).
#include <cstddef>

namespace bench {
std::size_t allocations();  // operator new calls since the program started
}
