#pragma once
// The sample period of the emulated 50 Hz sensors in the daemon tests, in nanoseconds (one definition
// for the test files that step sessions and workers by hand).
#include <cstdint>

namespace magcald::test {
inline constexpr std::int64_t kPeriod = 20'000'000;   // 50 Hz
}  // namespace magcald::test
