#pragma once
// Heap allocations counted by replacing the global operator new in a
// benchmark binary (allocation_count.cpp, linked as an object library):
// allocations() before and after the timed loop gives allocations per call.

#include <cstdint>

namespace piconet::bench {

/// Calls of the global operator new (every form) so far in this process.
std::uint64_t allocations();

}  // namespace piconet::bench
