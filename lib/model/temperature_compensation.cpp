#include "model/temperature_compensation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace magcal {

TemperatureFit fit_temperature_coefficients(std::span<const TemperaturePoint> points, const TemperatureOptions& o) {
    TemperatureFit out;
    bool all_sigma = true;
    double tmin = 0, tmax = 0;
    for (const auto& p : points) {
        if (!std::isfinite(p.temperature_c) || !p.bias_uT.allFinite()) continue;
        if (out.points == 0) tmin = tmax = p.temperature_c;
        tmin = std::min(tmin, p.temperature_c);
        tmax = std::max(tmax, p.temperature_c);
        all_sigma = all_sigma && p.bias_sigma_uT > 0 && std::isfinite(p.bias_sigma_uT);
        ++out.points;
    }
    out.span_c = tmax - tmin;
    char buf[240];
    if (out.points < 2 || out.span_c < o.min_span_c) {
        std::snprintf(buf, sizeof buf,
                      "temperature coefficients need calibrations at least %.0f degC apart (have %d, spanning %.1f degC)",
                      o.min_span_c, out.points, out.span_c);
        out.message = buf;
        return out;
    }
    auto weight = [&](const TemperaturePoint& p) { return all_sigma ? 1.0 / (p.bias_sigma_uT * p.bias_sigma_uT) : 1.0; };
    auto usable = [](const TemperaturePoint& p) { return std::isfinite(p.temperature_c) && p.bias_uT.allFinite(); };
    double wsum = 0, tw = 0;
    Vec3 bw = Vec3::Zero();
    for (const auto& p : points) {
        if (!usable(p)) continue;
        const double w = weight(p);
        wsum += w;
        tw += w * p.temperature_c;
        bw += w * p.bias_uT;
    }
    out.t0_c = tw / wsum;
    out.bias_t0_uT = bw / wsum;
    double stt = 0, stt_plain = 0;
    Vec3 stb = Vec3::Zero();
    for (const auto& p : points) {
        if (!usable(p)) continue;
        const double w = weight(p), dt = p.temperature_c - out.t0_c;
        stt += w * dt * dt;
        stt_plain += dt * dt;
        stb += w * dt * (p.bias_uT - out.bias_t0_uT);
    }
    out.coefficient_uT_per_c = stb / stt;
    if (all_sigma) {
        out.coefficient_sigma = Vec3::Constant(1.0 / std::sqrt(stt));
    } else if (out.points >= 3) {
        Vec3 rss = Vec3::Zero();
        for (const auto& p : points) {
            if (!usable(p)) continue;
            rss += (p.bias_uT - out.bias_at(p.temperature_c)).cwiseAbs2();
        }
        out.coefficient_sigma = (rss / (out.points - 2) / stt_plain).cwiseSqrt();
    }
    out.determined = true;
    const Vec3& c = out.coefficient_uT_per_c;
    std::snprintf(buf, sizeof buf, "c = (%.4f, %.4f, %.4f) uT/degC about T0 = %.1f degC, from %d calibrations over %.1f degC",
                  c.x(), c.y(), c.z(), out.t0_c, out.points, out.span_c);
    out.message = buf;
    return out;
}

Calibration calibration_at_temperature(const Calibration& c, double t_cal, const Vec3& coeff, double t_c) {
    Calibration out = c;
    if (std::isfinite(t_c) && std::isfinite(t_cal) && coeff.allFinite()) out.bias_uT = c.bias_uT + coeff * (t_c - t_cal);
    return out;
}

}  // namespace magcal
