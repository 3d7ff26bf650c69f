#include "heading/consistency.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace magcal {
namespace {

constexpr double kMedianChi3 = 0.888;   // median of √(χ²₃/3): typical z of a sensor that is only noisy
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

double median(double* buf, std::size_t n) {
    double* mid = buf + n / 2;
    std::nth_element(buf, mid, buf + n);
    const double hi = *mid;
    if (n % 2 == 1) return hi;
    return 0.5 * (*std::max_element(buf, mid) + hi);
}

}  // namespace

const char* to_string(ConsistencyState s) {
    switch (s) {
        case ConsistencyState::unknown: return "unknown";
        case ConsistencyState::ok: return "ok";
        case ConsistencyState::inconsistent: return "inconsistent";
    }
    return "unknown";
}

ConsistencyMonitor::ConsistencyMonitor(std::size_t n, ConsistencyOptions options)
    : n_(std::min(n, kMaxConsistencySensors)), options_(options) {
    result_.size = n_;
}

void ConsistencyMonitor::reset(std::size_t i) {
    if (i < n_) result_.sensors[i] = SensorConsistency{};
}

bool ConsistencyMonitor::update(std::span<const ConsistencyInput> in, double dt_s) {
    if (in.size() != n_) return false;
    const ConsistencyOptions& o = options_;
    ConsistencyResult& out = result_;
    const double floor2 = o.floor_uT * o.floor_uT;

    // 1. Valid sensors and their scales.
    std::size_t nv = 0;
    for (std::size_t i = 0; i < n_; ++i) {
        SensorConsistency& s = out.sensors[i];
        s.angle_deg = s.length_uT = s.angle_limit_deg = s.length_limit_uT = kNaN;
        s.beyond = false;
        s.weight = 0.0;
        a_[i] = 0.0;
        if (!in[i].valid || !in[i].field_platform_uT.allFinite()) continue;
        scale2_[i] = std::max(1e-12, in[i].covariance_platform.trace() + floor2);
        a_[i] = 1.0;   // marks valid until the weights replace it
        ++nv;
    }
    out.valid_sensors = static_cast<int>(nv);
    out.consensus_uT = Vec3::Constant(kNaN);
    if (nv == 0) return true;

    // 2. Robust consensus of all valid sensors: coordinate-wise median, then Huber IRLS.
    Vec3 m;
    for (int axis = 0; axis < 3; ++axis) {
        std::size_t k = 0;
        for (std::size_t i = 0; i < n_; ++i)
            if (a_[i] > 0) buf_[k++] = in[i].field_platform_uT(axis);
        m(axis) = median(buf_.data(), k);
    }
    std::array<char, kMaxConsistencySensors> valid{};
    for (std::size_t i = 0; i < n_; ++i) valid[i] = a_[i] > 0;
    for (int it = 0; it < o.iterations; ++it) {
        std::size_t k = 0;
        for (std::size_t i = 0; i < n_; ++i)
            if (valid[i]) buf_[k++] = (in[i].field_platform_uT - m).norm() / std::sqrt(scale2_[i]);
        const double c = std::max(1.0, median(buf_.data(), k) / kMedianChi3);
        Vec3 sum = Vec3::Zero();
        double asum = 0.0;
        for (std::size_t i = 0; i < n_; ++i) {
            if (!valid[i]) continue;
            const double z = (in[i].field_platform_uT - m).norm() / (std::sqrt(scale2_[i]) * c);
            const double w = z <= o.huber_k ? 1.0 : z <= o.reject_z ? o.huber_k / z : 0.0;
            a_[i] = w / scale2_[i];
            sum += a_[i] * in[i].field_platform_uT;
            asum += a_[i];
        }
        if (!(asum > 0)) break;   // cannot happen: c ≥ the median scale keeps half the sensors
        const Vec3 next = sum / asum;
        const double step = (next - m).norm();
        m = next;
        if (step < 1e-9) break;
    }
    out.consensus_uT = m;

    // 3. Leave-one-out consensus, disagreement and limits per sensor.
    Vec3 sum = Vec3::Zero();
    Mat3 sum_cov = Mat3::Zero();
    double asum = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
        if (!valid[i]) continue;
        sum += a_[i] * in[i].field_platform_uT;
        sum_cov += a_[i] * a_[i] * in[i].covariance_platform;
        asum += a_[i];
    }
    const bool judge = static_cast<int>(nv) >= o.min_sensors;
    for (std::size_t i = 0; i < n_; ++i) {
        SensorConsistency& s = out.sensors[i];
        if (!valid[i]) {
            s.beyond_s = s.within_s = 0.0;   // a gap breaks a run: persistence means consecutive samples
            continue;
        }
        s.weight = asum > 0 ? a_[i] / asum : 0.0;
        const double others = asum - a_[i];
        if (!(others > 1e-12 * asum) || nv < 2) continue;
        const Vec3& v = in[i].field_platform_uT;
        const Vec3 mo = (sum - a_[i] * v) / others;
        const Mat3 cov_mo = (sum_cov - a_[i] * a_[i] * in[i].covariance_platform) / (others * others);
        const double mn = mo.norm(), vn = v.norm();
        if (!(mn > 0) || !(vn > 0)) continue;
        const Vec3 u = mo / mn;
        const Mat3 cov_d = in[i].covariance_platform + cov_mo + floor2 * Mat3::Identity();
        const double along = std::max(0.0, u.dot(cov_d * u));
        const double across = std::max(0.0, cov_d.trace() - along);
        s.angle_deg = std::atan2(v.cross(mo).norm(), v.dot(mo)) * kRadToDeg;
        s.length_uT = vn - mn;
        s.length_limit_uT = o.sigmas * std::sqrt(along) + o.length_margin_uT;
        s.angle_limit_deg = o.sigmas * std::sqrt(across) / mn * kRadToDeg + o.angle_margin_deg;
        s.beyond = s.angle_deg > s.angle_limit_deg || std::abs(s.length_uT) > s.length_limit_uT;
        if (!judge) continue;

        // 4. The state machine: consecutive time beyond / within.
        if (s.beyond) {
            s.beyond_s += dt_s;
            s.within_s = 0.0;
            if (s.beyond_s >= o.trip_s - 1e-9) s.state = ConsistencyState::inconsistent;
        } else {
            s.within_s += dt_s;
            s.beyond_s = 0.0;
            if (s.state == ConsistencyState::unknown ||
                (s.state == ConsistencyState::inconsistent && s.within_s >= o.clear_s - 1e-9))
                s.state = ConsistencyState::ok;
        }
    }
    return true;
}

}  // namespace magcal
