#pragma once
// The collectors of the calibration modes for platforms that cannot tumble (CalibrationSession's
// `level` and `heading` modes; `sphere` stays in calibration_session.cpp).
//   level    per sensor: samples spaced by heading (1° steps of the horizontal direction about the live
//            ellipse centre), the gravity in force with each (SetAttitude, else assumed level), a live
//            ellipse fit twice a second that re-bins the heading circle (fit/heading_coverage.hpp).
//            Done when min_samples are kept and the heading circle is covered (a full turn, no gap
//            over 30°); the final fit is fit/level_fit.hpp, keeping a previous sphere result's z terms.
//   heading  per sensor: a ring of the last kHoldSamples raw samples; next_heading(ψ) turns the ring
//            into one hold (mean, scatter, gravity) at heading ψ. Never done by itself: AcceptCalibration
//            finishes it (the Service records the start option's heading first when still pending).
//            The final fit is fit/heading_fit.hpp through the calibration in force.
// Bounded memory: at most max_samples per sensor (level), kHoldSamples per sensor plus one mean per hold.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "calibration_session.hpp"
#include "common/result.hpp"

namespace magcald {

class ModeCollector {
public:
    ModeCollector(const std::vector<SweepSensor>& sensors, const SweepOptions& options);
    ~ModeCollector();
    ModeCollector(ModeCollector&&) noexcept;
    ModeCollector& operator=(ModeCollector&&) noexcept;

    void set_gravity(const std::optional<magcal::Vec3>& gravity_platform);
    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw_uT);
    bool done(std::size_t index) const;
    double progress(std::size_t index) const;
    void fill_progress(std::size_t index, SweepSensorProgress& p) const;
    // Why a sensor is not done, for the timeout message.
    std::string not_done(std::size_t index) const;
    // Records the current still period of every sensor as a hold at heading_deg. Errors: not_allowed
    // (too few recent samples, or the platform is not still), invalid_argument (not finite).
    magcal::Status next_heading(double heading_deg);
    const std::vector<double>& headings_done() const;
    SweepResult fit(std::size_t index, std::int64_t start_ns) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace magcald
