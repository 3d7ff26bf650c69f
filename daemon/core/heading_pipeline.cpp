// The heading pipeline: readings in, the array heading (lib/heading/array_heading) out.
#include "heading_pipeline.hpp"

#include <cmath>

#include "heading/heading.hpp"

namespace magcald {

constexpr std::int64_t kFreshNs = 1'000'000'000;   // the manager's heading is NaN after a second without one

void HeadingPipeline::rebuild(std::vector<magcal::ArraySensor> sensors, const magcal::FieldReference& reference) {
    const std::size_t n = sensors.size();
    estimator_ = std::make_unique<magcal::ArrayHeadingEstimator>(std::move(sensors), reference);
    readings_.assign(n, magcal::SensorReading{magcal::Vec3::Zero(), false});
}

void HeadingPipeline::set_reading(std::size_t k, const magcal::Vec3& calibrated_uT, bool healthy) {
    if (k < readings_.size()) readings_[k] = magcal::SensorReading{calibrated_uT, healthy};
}

void HeadingPipeline::exclude(std::size_t k) {
    if (k < readings_.size()) readings_[k].healthy = false;
}

void HeadingPipeline::estimate(const std::optional<magcal::Vec3>& gravity_platform, std::int64_t now_ns) {
    const magcal::Vec3* g = gravity_platform ? &*gravity_platform : nullptr;
    estimator_->estimate(readings_, g, heading_);
    last_ns_ = now_ns;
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
