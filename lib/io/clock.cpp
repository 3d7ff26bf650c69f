#include "io/clock.hpp"

#include <time.h>

#include <cerrno>
#include <cmath>

namespace magcal::io {

DriverClock DriverClock::system() {
    return DriverClock{
        [] {
            timespec ts{};
            clock_gettime(CLOCK_MONOTONIC, &ts);
            return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
        },
        [](double s) {
            if (!(s > 0)) return;
            timespec req{static_cast<time_t>(s), static_cast<long>(std::fmod(s, 1.0) * 1e9)};
            while (nanosleep(&req, &req) != 0 && errno == EINTR) {
            }
        }};
}

}  // namespace magcal::io
