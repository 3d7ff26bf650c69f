#pragma once
// The heading pipeline: every sensor's latest calibrated reading (sensor frame) goes into the array
// heading estimator (lib/heading) with the field reference and the gravity of SetAttitude; one estimate
// per acquisition cycle. Loop thread only; no allocation per estimate once sized.
//
// Each estimate also runs the run-time consistency check (lib/heading/consistency.hpp): a sensor the
// check holds inconsistent (by the previous cycle's states) is left out of the array heading until it
// agrees again; its own heading and field are still computed and judged. A sensor's judgement is
// forgotten (back to unknown) when rebuild() gives it another calibration, mounting or alignment.
// More than magcal::kMaxConsistencySensors sensors: no check (every sensor unknown, none left out).
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "common/types.hpp"
#include "heading/array_heading.hpp"
#include "heading/consistency.hpp"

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
    // keys: one stable key per sensor (the Service's ids); when they are the previous rebuild's, the
    // consistency judgements of the sensors whose calibration, mounting and alignment did not change are
    // kept. Empty: every judgement is forgotten.
    void rebuild(std::vector<magcal::ArraySensor> sensors, const magcal::FieldReference& reference,
                 std::vector<std::uint32_t> keys = {});
    std::size_t size() const { return readings_.size(); }

    // The latest calibrated reading of sensor k; healthy: it may vote (it is calibrated).
    void set_reading(std::size_t k, const magcal::Vec3& calibrated_uT, bool healthy);
    // Sensor k does not vote in the next estimate (faulted, uncalibrated or its reading is stale).
    void exclude(std::size_t k);
    // cycle_ns: the acquisition cycle's stamp (the consistency check's clock: the time between cycles);
    // 0 = now_ns.
    void estimate(const std::optional<magcal::Vec3>& gravity_platform, std::int64_t now_ns, std::int64_t cycle_ns = 0);

    const magcal::ArrayHeading& result() const { return heading_; }   // of the last estimate
    double array_heading_deg() const;                                  // NaN when not valid
    HeadingNow now(double declination_deg, std::int64_t now_ns) const;
    // Sensor k's consistency after the last estimate (state, disagreement); nullptr when it is not
    // checked (k out of range, or more sensors than the check holds).
    const magcal::SensorConsistency* consistency(std::size_t k) const {
        return k < consistency_.size() ? &consistency_.result().sensors[k] : nullptr;
    }

private:
    std::unique_ptr<magcal::ArrayHeadingEstimator> estimator_;
    std::vector<magcal::SensorReading> readings_;
    magcal::ArrayHeading heading_;
    std::int64_t last_ns_ = 0;
    magcal::ConsistencyMonitor consistency_{0};
    std::vector<magcal::ConsistencyInput> consistency_in_;
    std::vector<std::uint32_t> keys_;
    std::int64_t last_cycle_ns_ = 0;
};

}  // namespace magcald
