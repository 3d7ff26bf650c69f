#pragma once
// The time a driver sees: monotonic seconds and a sleep. Injectable so tests against the emulated
// chips run on a manual clock (no real waiting, deterministic).
#include <functional>

namespace magcal::io {

struct DriverClock {
    std::function<double()> now_s;            // monotonic seconds
    std::function<void(double)> sleep_s;      // wait this long
    static DriverClock system();              // CLOCK_MONOTONIC and nanosleep
};

}  // namespace magcal::io
