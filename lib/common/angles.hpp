#pragma once
// Angles in degrees wrapped into one turn, the one place the rules are written:
//   wrap_360: [0, 360), so a heading never reads 360 (nor −0: −0.0 becomes +0.0)
//   wrap_180: (−180, 180], a signed difference of two headings (180 stays 180, −180 becomes 180)
// NaN and ±∞ give NaN.
#include <cmath>

namespace magcal {

inline double wrap_360(double deg) {
    double w = std::fmod(deg, 360.0);
    if (w < 0) w += 360.0;
    return w >= 360.0 ? 0.0 : w + 0.0;   // −1e-17 + 360 rounds to 360; + 0.0 turns −0.0 into +0.0
}

inline double wrap_180(double deg) {
    const double w = wrap_360(deg);
    return w > 180.0 ? w - 360.0 : w;
}

}  // namespace magcal
