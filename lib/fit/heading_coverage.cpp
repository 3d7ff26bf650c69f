#include "fit/heading_coverage.hpp"

#include <cmath>

#include "common/angles.hpp"

namespace magcal {

void HeadingCoverage::add(double heading_deg) {
    if (!std::isfinite(heading_deg)) return;
    const double h = wrap_360(heading_deg);
    seen_[std::size_t(h)] = true;
    if (have_last_) {
        const double d = wrap_180(h - last_);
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
