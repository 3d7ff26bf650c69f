// The heading pipeline: readings in, the array heading (lib/heading/array_heading) and the run-time
// consistency of the array (lib/heading/consistency) out.
#include "heading_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include "heading/heading.hpp"

namespace magcald {

constexpr std::int64_t kFreshNs = 1'000'000'000;   // the manager's heading is NaN after a second without one
// Cycles further apart than this (the chips idled: nobody streamed) do not continue a run of the
// consistency check: a disagreement must persist over consecutive cycles to count.
constexpr std::int64_t kConsistencyGapNs = 1'000'000'000;

namespace {

// The same calibration, mounting and alignment: the sensor's judgement still holds.
bool same_sensor(const magcal::ArraySensor& a, const magcal::ArraySensor& b) {
    return a.calibration.bias_uT == b.calibration.bias_uT && a.calibration.correction == b.calibration.correction &&
           a.mounting == b.mounting && a.alignment == b.alignment;
}

}  // namespace

void HeadingPipeline::rebuild(std::vector<magcal::ArraySensor> sensors, const magcal::FieldReference& reference,
                              std::vector<std::uint32_t> keys) {
    const std::size_t n = sensors.size();
    const bool checked = n <= magcal::kMaxConsistencySensors;
    const bool same_keys = estimator_ && !keys.empty() && keys == keys_ && consistency_.size() == n && checked;
    if (same_keys) {
        for (std::size_t k = 0; k < n; ++k)
            if (!same_sensor(estimator_->sensor(k), sensors[k])) consistency_.reset(k);
    } else {
        consistency_ = magcal::ConsistencyMonitor(checked ? n : 0);
        last_cycle_ns_ = 0;
    }
    keys_ = std::move(keys);
    estimator_ = std::make_unique<magcal::ArrayHeadingEstimator>(std::move(sensors), reference);
    readings_.assign(n, magcal::SensorReading{magcal::Vec3::Zero(), false});
    consistency_in_.assign(consistency_.size(), magcal::ConsistencyInput{});
}

void HeadingPipeline::set_reading(std::size_t k, const magcal::Vec3& calibrated_uT, bool healthy) {
    if (k < readings_.size()) readings_[k] = magcal::SensorReading{calibrated_uT, healthy};
}

void HeadingPipeline::exclude(std::size_t k) {
    if (k < readings_.size()) readings_[k].healthy = false;
}

void HeadingPipeline::estimate(const std::optional<magcal::Vec3>& gravity_platform, std::int64_t now_ns, std::int64_t cycle_ns) {
    const magcal::Vec3* g = gravity_platform ? &*gravity_platform : nullptr;
    const std::size_t checked = consistency_.size();
    // An inconsistent sensor (by the previous cycle's states: the one-cycle lag is harmless, the array's
    // own Huber weights already reject a grossly wrong sensor) does not vote.
    for (std::size_t k = 0; k < checked; ++k) readings_[k].excluded = consistency_.result().inconsistent(k);
    estimator_->estimate(readings_, g, heading_);
    last_ns_ = now_ns;
    if (checked == 0 || heading_.sensors.size() != checked) return;

    for (std::size_t k = 0; k < checked; ++k) {
        const magcal::SensorHeadingResult& r = heading_.sensors[k];
        consistency_in_[k] = {r.field_platform_uT, r.covariance_platform, readings_[k].healthy && r.field_platform_uT.allFinite()};
    }
    const std::int64_t t = cycle_ns != 0 ? cycle_ns : now_ns;
    if (last_cycle_ns_ == 0 || t - last_cycle_ns_ > kConsistencyGapNs) {
        // After a gap: break every run (an update with no valid sensor holds the states and clears the
        // counters), then judge this cycle without adding time.
        magcal::ConsistencyInput none[magcal::kMaxConsistencySensors];
        consistency_.update(std::span<const magcal::ConsistencyInput>(none, checked), 0.0);
        consistency_.update(consistency_in_, 0.0);
    } else {
        consistency_.update(consistency_in_, static_cast<double>(std::max<std::int64_t>(0, t - last_cycle_ns_)) * 1e-9);
    }
    last_cycle_ns_ = std::max(last_cycle_ns_, t);
}

double HeadingPipeline::array_heading_deg() const {
    return heading_.valid ? heading_.magnetic_deg : std::numeric_limits<double>::quiet_NaN();
}

HeadingNow HeadingPipeline::now(double declination_deg, std::int64_t now_ns) const {
    HeadingNow h;
    const bool fresh = last_ns_ > 0 && now_ns - last_ns_ < kFreshNs;
    if (!fresh || !heading_.valid) return h;
    h.magnetic_deg = heading_.magnetic_deg;
    if (std::isfinite(declination_deg)) h.true_deg = magcal::true_heading(heading_.magnetic_deg, declination_deg);
    h.accuracy_deg = heading_.sigma_deg;
    return h;
}

}  // namespace magcald
