#include "gnss_learner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "common/angles.hpp"
#include "heading/deviation.hpp"
#include "heading/heading.hpp"

namespace magcald {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kBinDeg = 360.0 / kGnssBins;

std::int64_t floor_second(std::int64_t t_ns) { return t_ns >= 0 ? t_ns / 1'000'000'000 : (t_ns + 1) / 1'000'000'000 - 1; }
std::size_t ring(std::int64_t second) { return static_cast<std::size_t>(((second % kGnssSlots) + kGnssSlots) % kGnssSlots); }

double true_heading_of(const magcal::Calibration& c, const magcal::Vec3& raw, const GnssGeometry& g) {
    return magcal::true_heading(magcal::magnetic_heading_tilted(g.to_platform * c.apply(raw), g.gravity_platform), g.declination_deg);
}

}  // namespace

// ---- CourseLegs ----

void CourseLegs::add(const CourseReference& r) {
    const std::int64_t sec = floor_second(r.t_ns);
    Slot& s = slots_[ring(sec)];
    if (s.second != sec) s = Slot{sec, 0, 0, 0, r.track_deg, 0, 0, r.speed_mps, 0};
    ++s.n;
    s.sin += std::sin(r.track_deg * kDeg);
    s.cos += std::cos(r.track_deg * kDeg);
    const double d = magcal::wrap_180(r.track_deg - s.first);
    s.lo = std::min(s.lo, d);
    s.hi = std::max(s.hi, d);
    s.min_speed = std::min(s.min_speed, r.speed_mps);
    s.max_sigma = std::max(s.max_sigma, r.sigma_deg);
}

const CourseLegs::Slot* CourseLegs::slot(std::int64_t second) const {
    const Slot& s = slots_[ring(second)];
    return s.second == second && s.n > 0 ? &s : nullptr;
}

std::optional<double> CourseLegs::steady(std::int64_t m) const {
    double sn = 0, cs = 0, sigma = 0;
    double head_sn = 0, head_cs = 0, tail_sn = 0, tail_cs = 0;
    for (std::int64_t k = m - kGnssHalfWindowS; k <= m + kGnssHalfWindowS; ++k) {
        const Slot* s = slot(k);
        if (!s || s->min_speed < options_.min_speed_mps) return std::nullopt;
        sn += s->sin;
        cs += s->cos;
        sigma = std::max(sigma, s->max_sigma);
        if (k < m) head_sn += s->sin, head_cs += s->cos;
        if (k > m) tail_sn += s->sin, tail_cs += s->cos;
    }
    const double mean = magcal::wrap_360(std::atan2(sn, cs) / kDeg);
    const double tol = std::clamp(3.0 * sigma, options_.course_tolerance_deg, 5.0);
    for (std::int64_t k = m - kGnssHalfWindowS; k <= m + kGnssHalfWindowS; ++k) {
        const Slot* s = slot(k);
        if (std::abs(magcal::wrap_180(s->first + s->lo - mean)) > tol || std::abs(magcal::wrap_180(s->first + s->hi - mean)) > tol)
            return std::nullopt;
    }
    // A slow turn passes the tolerance: its two ends do not agree.
    if (std::abs(magcal::wrap_180((std::atan2(head_sn, head_cs) - std::atan2(tail_sn, tail_cs)) / kDeg)) > options_.course_trend_deg)
        return std::nullopt;
    return mean;
}

// ---- GnssHeadingLearner ----

// A platform field turned by +α about down reads a heading α smaller.
magcal::Mat3 GnssLearned::yaw_alignment() const {
    return Eigen::AngleAxisd(yaw_deg * kDeg, magcal::Vec3::UnitZ()).toRotationMatrix();
}

void GnssHeadingLearner::add(std::int64_t t_ns, const magcal::Vec3& raw) {
    const std::int64_t sec = floor_second(t_ns);
    Slot& s = slots_[ring(sec)];
    if (s.second != sec) s = Slot{sec};
    ++s.n;
    s.sum += raw;
    s.sq += raw.cwiseProduct(raw);
}

bool GnssHeadingLearner::take(std::int64_t m, double course_deg, const GnssGeometry& g) {
    const Slot& mid = slots_[ring(m)];
    if (mid.second != m || mid.n < 3) return false;
    // The field steady over the window: every second's mean near the window's (the magnetometer's own
    // test of a turn, as a gyro would make it).
    magcal::Vec3 sum = magcal::Vec3::Zero(), sq = magcal::Vec3::Zero();
    int n = 0;
    for (std::int64_t k = m - kGnssHalfWindowS; k <= m + kGnssHalfWindowS; ++k) {
        const Slot& s = slots_[ring(k)];
        if (s.second != k || s.n < 3) return false;
        sum += s.sum;
        sq += s.sq;
        n += s.n;
    }
    const magcal::Vec3 mean = sum / n;
    const double var = std::max(0.0, (sq / n - mean.cwiseProduct(mean)).mean());
    const double per_slot = n / (2.0 * kGnssHalfWindowS + 1);
    const double limit = std::max(0.5, 4.0 * std::sqrt(var / per_slot));
    for (std::int64_t k = m - kGnssHalfWindowS; k <= m + kGnssHalfWindowS; ++k) {
        const Slot& s = slots_[ring(k)];
        if ((s.sum / s.n - mean).norm() > limit) return false;
    }
    Bin& b = bins_[static_cast<std::size_t>(std::floor(magcal::wrap_360(course_deg) / kBinDeg)) % kGnssBins];
    if (b.seconds >= options_.bin_cap) {   // fade: the bin keeps bin_cap seconds' weight
        const double f = (options_.bin_cap - 1.0) / b.seconds;
        b.seconds *= f;
        b.samples = static_cast<std::int64_t>(std::llround(static_cast<double>(b.samples) * f));
        b.raw *= f;
        b.expected *= f;
        b.sin *= f;
        b.cos *= f;
    }
    b.seconds += 1;
    b.samples += mid.n;
    b.raw += mid.sum / mid.n;
    b.expected += magcal::expected_field_sensor(g.field_ned_uT, course_deg, g.gravity_platform, g.to_platform);
    b.sin += std::sin(course_deg * kDeg);
    b.cos += std::cos(course_deg * kDeg);
    ++taken_;
    return true;
}

double GnssHeadingLearner::spread_deg() const {
    // 360° minus the widest run of empty bins (between the centres of the bins with data).
    int first = -1, widest = 0, run = 0, used = 0;
    for (int i = 0; i < 2 * kGnssBins; ++i) {
        const bool has = bins_[static_cast<std::size_t>(i % kGnssBins)].seconds > 0;
        if (has) {
            if (first >= 0) widest = std::max(widest, run);
            if (first < 0) first = i;
            run = 0;
            if (i < kGnssBins) ++used;
        } else if (first >= 0) {
            ++run;
        }
    }
    if (used <= 1) return 0.0;
    return 360.0 - (widest + 1) * kBinDeg;
}

GnssHeadingCheck GnssHeadingLearner::check(const std::optional<magcal::Calibration>& current, const GnssGeometry& g) const {
    GnssHeadingCheck c;
    const magcal::Calibration cal = current ? *current : magcal::Calibration::identity();
    double sq = 0, sum = 0;
    for (const Bin& b : bins_) {
        if (b.seconds <= 0) continue;
        const double course = std::atan2(b.sin, b.cos) / kDeg;
        const double e = magcal::wrap_180(true_heading_of(cal, b.raw / b.seconds, g) - course);
        if (!std::isfinite(e)) continue;
        ++c.bins;
        sq += e * e;
        sum += e;
        c.max_deg = std::max(c.max_deg, std::abs(e));
    }
    if (c.bins > 0) {
        c.rms_deg = std::sqrt(sq / c.bins);
        c.mean_deg = sum / c.bins;
    }
    c.spread_deg = spread_deg();
    return c;
}

std::optional<GnssLearned> GnssHeadingLearner::learn(const std::string& name, const std::optional<magcal::Calibration>& current,
                                                     const GnssGeometry& g) const {
    std::vector<magcal::HeadingObservation> holds;
    for (const Bin& b : bins_) {
        if (b.seconds <= 0) continue;
        magcal::HeadingObservation o;
        o.heading_deg = magcal::wrap_360(std::atan2(b.sin, b.cos) / kDeg);
        o.mean_raw_uT = b.raw / b.seconds;
        o.expected_uT = b.expected / b.seconds;
        o.gravity_sensor = g.to_platform.transpose() * g.gravity_platform;
        o.samples = b.samples;
        holds.push_back(o);
    }
    if (static_cast<int>(holds.size()) < options_.min_bins || spread_deg() < options_.min_spread_deg) return std::nullopt;
    magcal::HeadingFitOptions ho;
    ho.current = current;
    const magcal::HeadingFitReport f = magcal::fit_heading(holds, ho);
    GnssLearned out;
    SweepResult& r = out.result;
    r.name = name;
    r.mode = CalibrationMode::heading;
    r.determined = f.determined;
    copy_report(f.report, r);
    if (!f.report.fitted) return out;
    const magcal::Calibration before = current ? *current : magcal::Calibration::identity();
    const magcal::Calibration after = f.report.calibration();
    magcal::DeviationAccumulator acc;
    for (const auto& h : holds) acc.add(h.heading_deg, true_heading_of(before, h.mean_raw_uT, g), true_heading_of(after, h.mean_raw_uT, g));
    r.deviation = acc.table();
    r.calibration = after;
    out.in_force = check(current, g);
    out.yaw_deg = check(after, g).mean_deg;
    GnssGeometry turned = g;
    turned.to_platform = out.yaw_alignment() * g.to_platform;
    out.learned = check(after, turned);
    return out;
}

void GnssHeadingLearner::clear() {
    slots_ = {};
    bins_ = {};
    taken_ = 0;
}

}  // namespace magcald
