#include "mounting_text.hpp"

#include <cmath>

#include "heading/mounting_suspect.hpp"

namespace magcald::ctl {

std::string mounting_suspect_line(const std::vector<double>& v) {
    if (v.size() != 9) return "";
    magcal::Mat3 m;
    for (int k = 0; k < 9; ++k) {
        if (!std::isfinite(v[static_cast<std::size_t>(k)])) return "";
        m(k / 3, k % 3) = v[static_cast<std::size_t>(k)];
    }
    return magcal::mounting_config_line(m);
}

std::string mounting_suspect_advice(const std::string& sensor, const std::string& line) {
    return sensor + ": its configured mounting is wrong; in its file in sensors.d, in place of its mounting (or "
                    "mounting_rpy_deg), put\n    " + line;
}

}  // namespace magcald::ctl
