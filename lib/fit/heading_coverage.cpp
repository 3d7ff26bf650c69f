#include "fit/heading_coverage.hpp"

#include <cmath>

namespace magcal {

void HeadingCoverage::add(double heading_deg) {
    if (!std::isfinite(heading_deg)) return;
    double h = std::fmod(heading_deg, 360.0);
    if (h < 0) h += 360.0;
    seen_[std::size_t(h) % 360] = true;
    if (have_last_) {
        double d = std::fmod(h - last_ + 540.0, 360.0) - 180.0;
        if (std::abs(d) < 90.0) turned_ += d;
    }
    last_ = h;
    have_last_ = true;
}

void HeadingCoverage::clear() { *this = HeadingCoverage{}; }

double HeadingCoverage::max_gap_deg() const {
    if (seen_.none()) return 360.0;
    int best = 0, run = 0;
    // Two laps so a gap across 0° is counted whole.
    for (int i = 0; i < 720; ++i) {
        if (seen_[i % 360]) {
            run = 0;
        } else if (++run > best) {
            best = run;
        }
    }
    // A gap of k empty bins lies between two seen bins k + 1 degrees apart (at most).
    return best >= 360 ? 360.0 : double(best + 1);
}

}  // namespace magcal
