#include "gnss_tpv.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

namespace magcald::bridge {
namespace {

std::optional<double> number(const nlohmann::json& o, const char* key) {
    auto it = o.find(key);
    if (it == o.end() || !it->is_number()) return std::nullopt;
    const double v = it->get<double>();
    if (!std::isfinite(v)) return std::nullopt;
    return v;
}

}  // namespace

std::optional<Tpv> parse_tpv(std::string_view line) {
    const nlohmann::json j = nlohmann::json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) return std::nullopt;
    auto cls = j.find("class");
    if (cls == j.end() || !cls->is_string() || cls->get_ref<const std::string&>() != "TPV") return std::nullopt;
    auto mode = j.find("mode");
    if (mode == j.end() || !mode->is_number_integer()) return std::nullopt;
    Tpv t;
    t.mode = mode->get<int>();
    t.track_deg = number(j, "track");
    t.speed_mps = number(j, "speed");
    t.epd_deg = number(j, "epd");
    t.eps_mps = number(j, "eps");
    return t;
}

double course_sigma_deg(const Tpv& tpv) {
    double sigma;
    if (tpv.epd_deg && *tpv.epd_deg > 0) {
        sigma = *tpv.epd_deg;
    } else {
        const double eps = tpv.eps_mps && *tpv.eps_mps > 0 ? *tpv.eps_mps : kDefaultEps_mps;
        const double speed = tpv.speed_mps.value_or(0);
        sigma = speed > 0 ? std::atan2(eps, speed) * 180.0 / std::numbers::pi : 180.0;
    }
    return std::clamp(sigma, kSigmaFloor_deg, 180.0);
}

CourseSkip course_from_tpv(const Tpv& tpv, double min_speed_mps, CourseSample& out) {
    if (tpv.mode < 2) return CourseSkip::no_fix;
    if (!tpv.track_deg || !tpv.speed_mps || *tpv.speed_mps < 0) return CourseSkip::no_course;
    if (*tpv.speed_mps < min_speed_mps) return CourseSkip::too_slow;
    double track = std::fmod(*tpv.track_deg, 360.0);
    if (track < 0) track += 360.0;
    if (track >= 360.0) track = 0.0;
    out = {track, *tpv.speed_mps, course_sigma_deg(tpv)};
    return CourseSkip::none;
}

}  // namespace magcald::bridge
