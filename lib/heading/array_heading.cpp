#include "heading/array_heading.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "heading/heading.hpp"

namespace magcal {
namespace {

constexpr double kMedianChi3 = 0.888;   // median of √(χ²₃/3): typical z of a sensor that is only noisy

// Median of the first n entries of buf (reordered).
double median(std::vector<double>& buf, std::size_t n) {
    auto mid = buf.begin() + static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(buf.begin(), mid, buf.begin() + static_cast<std::ptrdiff_t>(n));
    const double hi = *mid;
    if (n % 2 == 1) return hi;
    const double lo = *std::max_element(buf.begin(), mid);
    return 0.5 * (lo + hi);
}

double heading_of(const Vec3& v, const Vec3* g) {
    return g != nullptr ? magnetic_heading_tilted(v, *g) : magnetic_heading_level(v);
}

}  // namespace

ArrayHeadingEstimator::ArrayHeadingEstimator(std::vector<ArraySensor> sensors, FieldReference reference,
                                             ArrayOptions options)
    : sensors_(std::move(sensors)), reference_(reference), options_(options) {
    const std::size_t n = sensors_.size();
    covariance_.resize(n);
    for (std::size_t i = 0; i < n; ++i) covariance_[i] = effective_covariance(sensors_[i].calibration, sensors_[i].quality);
    sigma_.resize(n);
    scale2_.resize(n);
    w_.resize(n);
    scratch_.resize(n);
    healthy_.resize(n);
}

void ArrayHeadingEstimator::set_sensor(std::size_t i, ArraySensor s) {
    sensors_.at(i) = std::move(s);
    covariance_[i] = effective_covariance(sensors_[i].calibration, sensors_[i].quality);
}

ArrayHeading ArrayHeadingEstimator::estimate(std::span<const SensorReading> readings, const Vec3* gravity) {
    ArrayHeading out;
    estimate(readings, gravity, out);
    return out;
}

void ArrayHeadingEstimator::estimate(std::span<const SensorReading> readings, const Vec3* gravity,
                                     ArrayHeading& out) {
    const std::size_t n = sensors_.size();
    out.sensors.resize(n);
    out.valid = false;
    out.magnetic_deg = out.true_deg = out.sigma_deg = out.sigma_model_deg = out.sigma_spread_deg = kNaN;
    out.field_platform_uT = Vec3::Constant(kNaN);
    out.sensors_used = 0;
    out.tilt_compensated = gravity != nullptr;
    out.reference_valid = reference_.valid;
    out.scope = DisturbanceScope::none;
    out.disturbance = SensorDisturbance{};
    if (readings.size() != n) return;

    // A sensor votes when its reading is healthy and not excluded (w_ is 0 for the excluded ones).
    auto votes = [&](std::size_t i) { return healthy_[i] && !out.sensors[i].excluded; };

    // 1. Platform-frame vectors and covariances of the healthy sensors.
    std::size_t healthy = 0;
    for (std::size_t i = 0; i < n; ++i) {
        SensorHeadingResult& r = out.sensors[i];
        r = SensorHeadingResult{};
        healthy_[i] = readings[i].healthy && readings[i].field_sensor_uT.allFinite();
        w_[i] = 0.0;
        if (!healthy_[i]) continue;
        const Mat3 rot = sensors_[i].to_platform();
        const Vec3& h = readings[i].field_sensor_uT;
        r.field_platform_uT = rot * h;
        sigma_[i] = rot * field_covariance(sensors_[i].calibration, covariance_[i], h).total() * rot.transpose();
        r.covariance_platform = sigma_[i];
        scale2_[i] = std::max(1e-12, sigma_[i].trace() + options_.agreement_floor_uT * options_.agreement_floor_uT);
        r.excluded = readings[i].excluded;
        if (r.excluded) continue;
        w_[i] = 1.0;
        ++healthy;
    }
    if (healthy == 0) return;

    // 2. Robust location: coordinate-wise median, then Huber IRLS with rejection.
    Vec3 m;
    for (int axis = 0; axis < 3; ++axis) {
        std::size_t k = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (votes(i)) scratch_[k++] = out.sensors[i].field_platform_uT(axis);
        m(axis) = median(scratch_, k);
    }
    for (int it = 0; it < options_.max_iterations; ++it) {
        std::size_t k = 0;
        for (std::size_t i = 0; i < n; ++i) {
            if (!votes(i)) continue;
            auto& r = out.sensors[i];
            r.z = (r.field_platform_uT - m).norm() / std::sqrt(scale2_[i]);
            scratch_[k++] = r.z;
        }
        const double c = std::max(1.0, median(scratch_, k) / kMedianChi3);
        Vec3 sum = Vec3::Zero();
        double wsum = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            if (!votes(i)) continue;
            auto& r = out.sensors[i];
            r.z /= c;
            w_[i] = r.z <= options_.huber_k ? 1.0 : r.z <= options_.reject_z ? options_.huber_k / r.z : 0.0;
            sum += (w_[i] / scale2_[i]) * r.field_platform_uT;
            wsum += w_[i] / scale2_[i];
        }
        if (!(wsum > 0)) return;   // unreachable: c ≥ median scale keeps at least half the sensors
        const Vec3 next = sum / wsum;
        const double step = (next - m).norm();
        m = next;
        if (step < 1e-9) break;
    }

    // 3. Consensus heading, per-sensor results, uncertainty.
    double wsum = 0.0;
    for (std::size_t i = 0; i < n; ++i)
        if (votes(i)) wsum += w_[i] / scale2_[i];
    out.field_platform_uT = m;
    out.magnetic_deg = heading_of(m, gravity);
    out.true_deg = true_heading(out.magnetic_deg, reference_.declination_deg);
    Mat3 sigma_m = Mat3::Zero();
    double spread_num = 0.0, a2sum = 0.0;
    bool accuracy_unknown = false;   // a used sensor's σ̂ is not known
    for (std::size_t i = 0; i < n; ++i) {
        if (!healthy_[i]) continue;
        auto& r = out.sensors[i];
        r.used = w_[i] > 0;
        r.weight = (w_[i] / scale2_[i]) / wsum;
        r.heading_deg = heading_of(r.field_platform_uT, gravity);
        // σ̂ unknown: Σ_i lacks the noise (0), so this sensor's σ, and any consensus it votes in, is unknown.
        const bool known = accuracy_known(sensors_[i].calibration);
        r.sigma_deg = known ? heading_sigma_deg(r.field_platform_uT, sigma_[i], gravity) : kNaN;
        r.disagreement_deg = wrap_180(r.heading_deg - out.magnetic_deg);
        r.residual_uT = (r.field_platform_uT - m).norm();
        r.disturbance = check_disturbance(r.field_platform_uT, sigma_[i], gravity, reference_, options_.disturbance);
        if (!r.used) {
            r.disturbance.flags |= kDisturbOutlier;
            continue;
        }
        ++out.sensors_used;
        if (!known) accuracy_unknown = true;
        sigma_m += r.weight * r.weight * sigma_[i];
        a2sum += r.weight * r.weight;
        if (std::isfinite(r.disagreement_deg)) spread_num += r.weight * r.disagreement_deg * r.disagreement_deg;
    }
    out.sigma_model_deg = accuracy_unknown ? kNaN : heading_sigma_deg(m, sigma_m, gravity);
    out.sigma_tilt_deg = 0.0;
    if (gravity != nullptr && options_.gravity_sigma_deg > 0) {
        constexpr double kStep = 1e-4;   // rad
        double var = 0.0;
        for (const Vec3& axis : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY())}) {
            const Vec3 gp = Eigen::AngleAxisd(kStep, axis) * *gravity, gm = Eigen::AngleAxisd(-kStep, axis) * *gravity;
            const double dpsi = wrap_180(heading_of(m, &gp) - heading_of(m, &gm)) / (2 * kStep);   // deg/rad
            var += std::pow(dpsi * options_.gravity_sigma_deg * std::numbers::pi / 180.0, 2);
        }
        out.sigma_tilt_deg = std::sqrt(var);
        out.sigma_model_deg = std::hypot(out.sigma_model_deg, out.sigma_tilt_deg);
    }
    out.sigma_deg = out.sigma_model_deg;
    if (out.sensors_used >= 3) {
        // weighted variance of one sensor's heading about the consensus, times Σa² (= 1/K_eff)
        out.sigma_spread_deg = std::sqrt(spread_num * a2sum);
        // the spread alone is no uncertainty: sensors with the same unknown calibration error agree
        if (!accuracy_unknown)
            out.sigma_deg = std::sqrt(std::max(out.sigma_model_deg * out.sigma_model_deg,
                                               out.sigma_spread_deg * out.sigma_spread_deg));
    }
    out.valid = std::isfinite(out.magnetic_deg);

    // 4. Disturbance scope.
    out.disturbance = check_disturbance(m, sigma_m, gravity, reference_, options_.disturbance);
    int flagged_field = 0, flagged_any = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (!healthy_[i]) continue;
        const auto& r = out.sensors[i];
        if (r.disturbance.flags != kDisturbNone) ++flagged_any;
        if (r.used && (r.disturbance.flags & (kDisturbNorm | kDisturbDip))) ++flagged_field;
    }
    if ((out.disturbance.flags & (kDisturbNorm | kDisturbDip)) ||
        flagged_field > options_.external_fraction * out.sensors_used)
        out.scope = DisturbanceScope::external;
    else if (flagged_any > 0)
        out.scope = DisturbanceScope::local;
}

}  // namespace magcal
