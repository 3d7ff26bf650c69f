#pragma once
// Learning from driving what a `heading` calibration learns, with no sweep: the GNSS course over ground
// (Manager1.SetCourseReference) is the known heading while the vehicle goes straight and fast enough.
// An in-use learner beside the monitor (learned_calibration.hpp), not a sweep Collector: it runs all the
// time, on every sample, and never owns a sweep's life.
//
// Time is cut into seconds of the sample clock (CLOCK_MONOTONIC, the clock of sample stamps and of the
// references' arrival). CourseLegs says which seconds were on a straight leg: second m is steady when every
// second of m−3..m+3 has references at speed ≥ min_speed_mps, each course within the tolerance of the
// window's mean, and the window's first and last three seconds agree (a slow turn). The margin of 3 s on
// each side covers the receiver's and gpsd's lag at a leg's ends. GnssHeadingLearner (one per sensor)
// then takes second m's mean raw sample as a hold at that course if the field was steady too (the slots'
// means within max(0.5 µT, 4 σ/√n) of the window's: the gyro-free test of a turn), and adds it to a
// heading bin. The bins are holds for fit/heading_fit.hpp; bounded memory: 16 slots and 36 bins.
// Course is not heading everywhere (crab, leeway, current, reversing): docs/gnss.md.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "common/types.hpp"
#include "course_reference.hpp"
#include "fit/heading_fit.hpp"
#include "model/calibration.hpp"
#include "sweep_types.hpp"

namespace magcald {

struct GnssLearnerOptions {
    double min_speed_mps = 3.0;
    double course_tolerance_deg = 1.5;   // per reference, widened to 3 σ of the references' own sigma (≤ 5°)
    double course_trend_deg = 1.0;       // first 3 s against last 3 s of the window
    int bin_cap = 60;                    // seconds per bin; older ones fade (a bin follows a moved iron)
    int min_bins = 4;                    // bins of 10° with data
    double min_spread_deg = 120.0;       // 360° minus the widest gap between bins with data
};

inline constexpr int kGnssHalfWindowS = 3;
inline constexpr int kGnssSlots = 16;    // ring of seconds, > 2·half window + the grace second
inline constexpr int kGnssBins = 36;

class CourseLegs {
public:
    explicit CourseLegs(GnssLearnerOptions options = {}) : options_(options) {}
    void add(const CourseReference& reference);
    // The course (true, degrees) of second `second` (t_ns / 1e9) when it was on a straight, fast leg.
    std::optional<double> steady(std::int64_t second) const;

private:
    struct Slot {
        std::int64_t second = -1;
        int n = 0;
        double sin = 0, cos = 0;
        double first = 0, lo = 0, hi = 0;   // the first course and the others' extremes relative to it
        double min_speed = 0, max_sigma = 0;
    };
    const Slot* slot(std::int64_t second) const;
    GnssLearnerOptions options_;
    std::array<Slot, kGnssSlots> slots_{};
};

// The geometry a hold needs: sensor -> platform (mounting and alignment), the model field (NED, µT, with
// declination), down in the platform frame.
struct GnssGeometry {
    magcal::Mat3 to_platform = magcal::Mat3::Identity();
    magcal::Vec3 field_ned_uT = magcal::Vec3::Zero();
    double declination_deg = 0.0;
    magcal::Vec3 gravity_platform = magcal::Vec3::UnitZ();
};

// Heading errors against the course over the bins (each bin one weight): rms, mean and worst, degrees.
struct GnssHeadingCheck {
    int bins = 0;
    double spread_deg = 0.0;
    double rms_deg = 0.0, mean_deg = 0.0, max_deg = 0.0;
};

struct GnssLearned {
    SweepResult result;            // mode heading, as a `heading` sweep with these holds would give
    GnssHeadingCheck in_force;     // the calibration in force (identity when none) against the course
    // The constant part of the heading error the fit leaves (Smith's coefficient A: a yaw misalignment of
    // the chip, which the symmetric soft iron of a heading fit cannot hold), degrees; turning the platform
    // frame by yaw_alignment() removes it.
    double yaw_deg = 0.0;
    GnssHeadingCheck learned;      // the learned one, with yaw_alignment() applied
    magcal::Mat3 yaw_alignment() const;
};

class GnssHeadingLearner {
public:
    explicit GnssHeadingLearner(GnssLearnerOptions options = {}) : options_(options) {}
    // A raw sample (sensor frame, µT) at its stamp.
    void add(std::int64_t t_ns, const magcal::Vec3& raw_uT);
    // Second `second` was on a steady leg at `course_deg`: its samples become one hold in the bin of that
    // course when the field was steady over the window too. True when taken.
    bool take(std::int64_t second, double course_deg, const GnssGeometry& geometry);
    int taken() const { return taken_; }
    // The check of `current` (identity when none) alone; bins = 0 when there are none.
    GnssHeadingCheck check(const std::optional<magcal::Calibration>& current, const GnssGeometry& geometry) const;
    // The fit over the bins, once there are min_bins spread over min_spread_deg; none before.
    std::optional<GnssLearned> learn(const std::string& name, const std::optional<magcal::Calibration>& current,
                                     const GnssGeometry& geometry) const;
    void clear();

private:
    struct Slot {
        std::int64_t second = -1;
        int n = 0;
        magcal::Vec3 sum = magcal::Vec3::Zero(), sq = magcal::Vec3::Zero();
    };
    struct Bin {
        double seconds = 0;            // weight (faded at bin_cap)
        std::int64_t samples = 0;
        magcal::Vec3 raw = magcal::Vec3::Zero(), expected = magcal::Vec3::Zero();   // sums
        double sin = 0, cos = 0;
    };
    double spread_deg() const;
    GnssLearnerOptions options_;
    std::array<Slot, kGnssSlots> slots_{};
    std::array<Bin, kGnssBins> bins_{};
    int taken_ = 0;
};

}  // namespace magcald
