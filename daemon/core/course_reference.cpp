#include "course_reference.hpp"

#include <cmath>

#include <fmt/format.h>

#include "errc.hpp"

namespace magcald {

magcal::Result<CourseReference> make_course_reference(double track_deg, double speed_mps, double sigma_deg,
                                                      std::int64_t t_ns) {
    if (!std::isfinite(track_deg) || !std::isfinite(speed_mps) || !std::isfinite(sigma_deg))
        return command_error(Errc::invalid_argument, fmt::format("track_deg, speed_mps and sigma_deg must be finite (got {}, {}, {})",
                                                                 track_deg, speed_mps, sigma_deg));
    if (speed_mps < 0)
        return command_error(Errc::invalid_argument, fmt::format("speed_mps must be 0 or more (got {})", speed_mps));
    if (!(sigma_deg > 0 && sigma_deg <= 180))
        return command_error(Errc::invalid_argument, fmt::format("sigma_deg must be above 0 and at most 180 degrees (got {})", sigma_deg));
    double t = std::fmod(track_deg, 360.0);
    if (t < 0) t += 360.0;
    if (t >= 360.0) t = 0.0;   // -1e-17 + 360 rounds to 360
    return CourseReference{t, speed_mps, sigma_deg, t_ns};
}

magcal::Status CourseReferenceSlot::set(double track_deg, double speed_mps, double sigma_deg, std::int64_t t_ns) {
    auto r = make_course_reference(track_deg, speed_mps, sigma_deg, t_ns);
    if (!r) return magcal::Status::fail(r.error().code, r.error().message);
    latest_ = *r;
    return {};
}

}  // namespace magcald
