#pragma once
// The latest GNSS course reference (Manager1.SetCourseReference, sent by magcald-bridge from gpsd): course
// over ground, speed and the course's 1-σ error, with the monotonic time it arrived. Only recorded here;
// the GNSS-learning collector reads it (course ≈ heading only on straight, fast legs: docs/gnss.md).
#include <cstdint>
#include <optional>

#include "common/result.hpp"

namespace magcald {

struct CourseReference {
    double track_deg = 0;    // [0, 360), true, clockwise from north
    double speed_mps = 0;    // ≥ 0
    double sigma_deg = 0;    // (0, 180]
    std::int64_t t_ns = 0;   // CLOCK_MONOTONIC when it arrived (the clock of sample stamps)
};

// Checks and normalises one reference: invalid_argument (the message names the argument and its range)
// for a non-finite number, speed < 0, sigma outside (0, 180]; track is wrapped into [0, 360).
magcal::Result<CourseReference> make_course_reference(double track_deg, double speed_mps, double sigma_deg,
                                                      std::int64_t t_ns);

// Holds the latest reference; the D-Bus loop thread writes and reads it (no lock).
class CourseReferenceSlot {
public:
    magcal::Status set(double track_deg, double speed_mps, double sigma_deg, std::int64_t t_ns);
    const std::optional<CourseReference>& latest() const { return latest_; }

private:
    std::optional<CourseReference> latest_;
};

}  // namespace magcald
