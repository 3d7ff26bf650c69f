#pragma once
// The heading pipeline: every sensor's latest calibrated reading (sensor frame) goes into the array
// heading estimator (lib/heading) with the field reference and the gravity of SetAttitude; one estimate
// per acquisition cycle. Loop thread only; no allocation per estimate once sized.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "common/types.hpp"
#include "heading/array_heading.hpp"

namespace magcald {

// The array's heading as the manager shows it: NaN unless estimated within the last second.
struct HeadingNow {
    double magnetic_deg = std::numeric_limits<double>::quiet_NaN();
    double true_deg = std::numeric_limits<double>::quiet_NaN();        // NaN without a declination
    double accuracy_deg = std::numeric_limits<double>::quiet_NaN();    // 1-σ
};

class HeadingPipeline {
public:
    // One entry per sensor in the Service's order (its calibration in force, the fit's covariance, its
    // mounting and alignment); every reading starts as not voting.
    void rebuild(std::vector<magcal::ArraySensor> sensors, const magcal::FieldReference& reference);
    std::size_t size() const { return readings_.size(); }

    // The latest calibrated reading of sensor k; healthy: it may vote (it is calibrated).
    void set_reading(std::size_t k, const magcal::Vec3& calibrated_uT, bool healthy);
    // Sensor k does not vote in the next estimate (faulted, uncalibrated or its reading is stale).
    void exclude(std::size_t k);
    void estimate(const std::optional<magcal::Vec3>& gravity_platform, std::int64_t now_ns);

    const magcal::ArrayHeading& result() const { return heading_; }   // of the last estimate
    double array_heading_deg() const;                                  // NaN when not valid
    HeadingNow now(double declination_deg, std::int64_t now_ns) const;

private:
    std::unique_ptr<magcal::ArrayHeadingEstimator> estimator_;
    std::vector<magcal::SensorReading> readings_;
    magcal::ArrayHeading heading_;
    std::int64_t last_ns_ = 0;
};

}  // namespace magcald
