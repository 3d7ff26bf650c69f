#pragma once
// gpsd's TPV report (gpsd_json(5): one JSON object per line, "class":"TPV") and the course reference the
// bridge passes to magcald (Manager1.SetCourseReference) from it. Pure: no sockets, testable on recorded lines.
#include <optional>
#include <string_view>

namespace magcald::bridge {

// The fields of a TPV the course needs; absent ones are nullopt. mode: 0 unknown, 1 no fix, 2 2D, 3 3D.
struct Tpv {
    int mode = 0;
    std::optional<double> track_deg;   // course over ground, degrees true
    std::optional<double> speed_mps;   // speed over ground
    std::optional<double> epd_deg;     // gpsd's estimated track error
    std::optional<double> eps_mps;     // gpsd's estimated speed error
};

// nullopt: not JSON, not an object, not "class":"TPV", or no numeric "mode". A field of the wrong type
// (or not finite) counts as absent.
std::optional<Tpv> parse_tpv(std::string_view line);

struct CourseSample {
    double track_deg = 0;
    double speed_mps = 0;
    double sigma_deg = 0;
};

// The course's 1-σ error, degrees. From epd when gpsd gives it (gpsd does not state its confidence; taken as
// 1 σ, which overstates a 95 % figure: the safe side). Else from the speed error: a velocity error of eps
// across the track turns the course by atan(eps/speed) ≈ eps/speed rad; without eps, kDefaultEps_mps. Never
// below kSigmaFloor_deg (NMEA gives the course to 0.1°, and the antenna-to-hull alignment is no better than
// a few tenths), never above 180.
inline constexpr double kSigmaFloor_deg = 0.5;
inline constexpr double kDefaultEps_mps = 0.2;   // a plain single-frequency receiver's velocity error, 1 σ, generous
double course_sigma_deg(const Tpv& tpv);

// Why a TPV gives no course reference; none: it does.
enum class CourseSkip { none, no_fix, no_course, too_slow };

// The course reference of a TPV: mode ≥ 2, finite track and speed, speed ≥ min_speed_mps (below it the
// course over ground is noise: a vehicle at rest wanders in every direction). Track wrapped into [0, 360).
CourseSkip course_from_tpv(const Tpv& tpv, double min_speed_mps, CourseSample& out);

}  // namespace magcald::bridge
