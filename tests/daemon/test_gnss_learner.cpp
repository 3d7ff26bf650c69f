// The GNSS course learner (daemon/core/gnss_learner.hpp) on an emulated driving platform (emulation's
// `drive` trajectory: straight legs and 12 °/s turns, 12 m/s), fed on the sample clock: 50 Hz raw samples
// of a distorted chip and 5 Hz course references with 0.3° noise, as the bridge passes them from gpsd.
// Known answers: what a `heading` calibration learns, learned with no sweep, gives headings on straight
// legs within 0.5° (median) of the truth; a calibration in force a few degrees off is found (the check)
// and corrected; turns, slow speed and slow turns give no holds; the Service stamps a course reference
// with its injected clock.
#include <gtest/gtest.h>

#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "common/angles.hpp"
#include "core/gnss_learner.hpp"
#include "core/calibration_controller.hpp"
#include "core/service.hpp"
#include "core/store.hpp"
#include "emulated_platform.hpp"
#include "emulation/platform.hpp"
#include "emulation/simulator.hpp"
#include "heading/heading.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcal::Vec3;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kSec = 1'000'000'000;

// The emulation's default field (16.5, 4.0, 52.9) µT NED: declination atan2(4, 16.5) = 13.63°.
const Vec3 kFieldNed(16.5, 4.0, 52.9);
const double kDecl = std::atan2(4.0, 16.5) / kDeg;

GnssGeometry geometry() {
    GnssGeometry g;
    g.field_ned_uT = kFieldNed;
    g.declination_deg = kDecl;
    return g;
}

// A car's hard iron on the paper's "void" chip (Table 2): its b plus (8, −5, 3) µT.
const Vec3 kCarIron(8.0, -5.0, 3.0);

// A driving platform with that chip and `noise_uT`.
magcal::emu::Platform drive_platform(const magcal::emu::SensorTruth& t = magcal::emu::paper_void(), double noise_uT = 0.2) {
    magcal::emu::EmulationConfig e;
    e.source = "test";
    magcal::emu::Phase ph;
    ph.kind = magcal::emu::Phase::Kind::drive;
    ph.attitude_rpy_deg = Vec3(0, 0, 30);
    e.phases = {ph};
    e.seed = 5;
    e.field_ned_uT = kFieldNed;
    magcal::emu::EmulatedBus bus;
    bus.number = 1;
    magcal::emu::EmulatedSensor s;
    s.name = "s00";
    s.A = t.A;
    s.b_uT = t.b_uT + kCarIron;
    s.noise_uT = noise_uT;
    bus.sensors.push_back(s);
    e.buses = {bus};
    return magcal::emu::Platform(e);
}

magcal::Calibration truth_calibration() {
    const magcal::emu::SensorTruth t = magcal::emu::paper_void();
    magcal::Calibration c;
    c.correction = t.A.inverse();
    c.correction = 0.5 * (c.correction + c.correction.transpose()).eval();
    c.bias_uT = t.b_uT + kCarIron;
    c.field_norm_uT = kFieldNed.norm();
    return c;
}

// Feeds [t0_s, t1_s) of the platform: samples at 50 Hz, references at 5 Hz (course noise 0.3°, speed from
// the trajectory), each second judged 5 s later as the Service does.
struct Drive {
    explicit Drive(const magcal::emu::SensorTruth& t = magcal::emu::paper_void()) : platform(drive_platform(t)) {}
    magcal::emu::Platform platform;
    CourseLegs legs;
    GnssHeadingLearner learner;
    std::mt19937 rng{3};
    std::int64_t judged = -1;

    void run(double t0_s, double t1_s) {
        std::normal_distribution<double> noise(0.0, 0.3);
        const auto n0 = static_cast<std::uint64_t>(std::llround(t0_s * 50)), n1 = static_cast<std::uint64_t>(std::llround(t1_s * 50));
        for (std::uint64_t k = n0; k < n1; ++k) {
            const double t = static_cast<double>(k) / 50.0;
            const auto t_ns = static_cast<std::int64_t>(k) * (kSec / 50);
            learner.add(t_ns, platform.raw_field_uT(0, t, k));
            if (k % 10 == 0) {
                const magcal::emu::Motion m = platform.motion(t);
                CourseReference r{magcal::wrap_360(m.course_deg + noise(rng)), m.speed_mps, 0.95, t_ns};
                legs.add(r);
            }
            const std::int64_t last = t_ns / kSec - 2 - kGnssHalfWindowS;
            for (std::int64_t s = std::max(judged + 1, last - 4); s <= last; ++s)
                if (auto c = legs.steady(s)) learner.take(s, *c, geometry());
            judged = std::max(judged, last);
        }
    }
};

// Median |heading error| of calibration c over straight-leg instants (the course unchanged for ±3 s) of
// [t0_s, t1_s), every 0.5 s, on the noise-free raw field (the calibration's error, not the chip's noise).
double median_straight_error(const magcal::emu::Platform& p, const magcal::Calibration& c, double t0_s, double t1_s,
                             const magcal::Mat3& to_platform = magcal::Mat3::Identity()) {
    std::vector<double> e;
    for (double t = t0_s; t < t1_s; t += 0.5) {
        const double course = p.motion(t).course_deg;
        if (std::abs(magcal::wrap_180(p.motion(t - 3).course_deg - course)) > 0.01 ||
            std::abs(magcal::wrap_180(p.motion(t + 3).course_deg - course)) > 0.01)
            continue;
        const auto k = static_cast<std::uint64_t>(std::llround(t * 50));
        const double h = magcal::true_heading(magcal::magnetic_heading_tilted(to_platform * c.apply(p.raw_field_uT(0, t, k) - p.noise_uT(0, k)), Vec3::UnitZ()), kDecl);
        e.push_back(std::abs(magcal::wrap_180(h - course)));
    }
    if (e.empty()) return NAN;
    std::nth_element(e.begin(), e.begin() + static_cast<long>(e.size() / 2), e.end());
    return e[e.size() / 2];
}

}  // namespace

// Known answers of the leg detector (its ring holds the last 16 s): 14 s straight at 40° (12 m/s, 0.3°
// noise): seconds 3..10 steady, the course 40 ± 0.2°, 2 and 11 not (their window reaches past the
// references); a 12 °/s turn, 2 m/s (below 3) and a 0.5 °/s slow turn are never steady; a second without
// references (6) breaks every window holding it (3..9), 10 is steady again.
TEST(GnssLearner, CourseLegsTakesOnlyStraightFastLegs) {
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, 0.3);
    auto feed = [&](CourseLegs& l, auto course, double speed, int skip = -1) {
        for (int k = 0; k < 14 * 5; ++k) {
            const double t = k / 5.0 + 0.01;
            if (k / 5 == skip) continue;
            l.add(CourseReference{magcal::wrap_360(course(t) + noise(rng)), speed, 0.95, static_cast<std::int64_t>(std::llround(t * 1e9))});
        }
    };
    CourseLegs straight;
    feed(straight, [](double) { return 40.0; }, 12.0);
    for (int m = 3; m <= 10; ++m) {
        const auto c = straight.steady(m);
        ASSERT_TRUE(c) << m;
        EXPECT_NEAR(*c, 40.0, 0.2) << m;
    }
    EXPECT_FALSE(straight.steady(2));
    EXPECT_FALSE(straight.steady(11));

    CourseLegs turn, slow, drift, gap;
    feed(turn, [](double t) { return 12.0 * t; }, 12.0);
    feed(slow, [](double) { return 40.0; }, 2.0);
    feed(drift, [](double t) { return 40.0 + 0.5 * t; }, 12.0);
    feed(gap, [](double) { return 40.0; }, 12.0, 6);
    for (int m = 3; m <= 10; ++m) {
        EXPECT_FALSE(turn.steady(m)) << m;
        EXPECT_FALSE(slow.steady(m)) << m;
        EXPECT_FALSE(drift.steady(m)) << m;
        EXPECT_EQ(bool(gap.steady(m)), m == 10) << m;
    }
}

// No sweep, no calibration in force: 7 minutes of driving (≈ 20 legs) give a heading calibration whose
// headings on the straight legs of the next 3 minutes are within 0.3° (median) of the truth, where the raw
// chip (identity) is tens of degrees off; the learned hard iron's horizontal part is within 0.5 µT of the
// chip's.
TEST(GnssLearner, LearnsAHeadingCalibrationFromDrivingWithNoSweep) {
    Drive d;
    d.run(0, 420);
    EXPECT_GT(d.learner.taken(), 150);
    const auto l = d.learner.learn("s00", std::nullopt, geometry());
    ASSERT_TRUE(l);
    ASSERT_TRUE(l->result.fitted);
    EXPECT_NE(l->result.verdict, magcal::Verdict::rejected);
    EXPECT_EQ(l->result.mode, magcal::CalibrationMode::heading);
    EXPECT_GE(l->in_force.bins, 8);
    EXPECT_GE(l->in_force.spread_deg, 180.0);
    EXPECT_GT(l->in_force.rms_deg, 10.0);
    EXPECT_LT(l->learned.rms_deg, 0.3);
    const magcal::Calibration& c = l->result.calibration;
    const Vec3 b = magcal::emu::paper_void().b_uT + kCarIron;
    EXPECT_LT((c.bias_uT - b).head<2>().norm(), 0.5) << c.bias_uT.transpose() << " vs " << b.transpose();
    const double before = median_straight_error(d.platform, magcal::Calibration::identity(), 420, 600);
    const double after = median_straight_error(d.platform, c, 420, 600);
    RecordProperty("median_error_after_deg", std::to_string(after));
    std::printf("straight-leg median |error|: raw %.2f°, learned %.3f° (%d holds, %d bins, rms %.3f°)\n", before, after,
                d.learner.taken(), l->learned.bins, l->learned.rms_deg);
    EXPECT_GT(before, 10.0);
    EXPECT_LT(after, 0.3);
}

// The check of a calibration in force: the exact calibration with its bias moved by (2, −1.5, 0) µT (a
// deviation of a few degrees, varying with the heading) is found off (rms ≥ 2°), the exact one is not
// (rms < 0.3°), and what is learned from it brings the straight-leg error back under 0.3° (median).
TEST(GnssLearner, ChecksTheCalibrationInForceAndCorrectsAFewDegrees) {
    Drive d;
    d.run(0, 420);
    magcal::Calibration off = truth_calibration();
    off.bias_uT += Vec3(2.0, -1.5, 0.0);
    const GnssHeadingCheck exact = d.learner.check(truth_calibration(), geometry());
    EXPECT_LT(exact.rms_deg, 0.3);
    const auto l = d.learner.learn("s00", off, geometry());
    ASSERT_TRUE(l);
    std::printf("in force %.2f° rms (worst %.2f°), learned %.3f° rms; exact %.3f° rms\n", l->in_force.rms_deg, l->in_force.max_deg,
                l->learned.rms_deg, exact.rms_deg);
    EXPECT_GT(l->in_force.rms_deg, 2.0);
    EXPECT_GT(median_straight_error(d.platform, off, 420, 600), 1.5);
    EXPECT_LT(l->learned.rms_deg, 0.3);
    EXPECT_LT(median_straight_error(d.platform, l->result.calibration, 420, 600), 0.3);
}

// The paper's screw chip (Table 3 as printed: A not symmetric, a 1.116° rotation a symmetric fit cannot
// hold): the fit leaves a constant heading offset of about 1.1°, learned as a yaw alignment; with it the
// straight-leg error is under 0.3° (median), without it about 1.1°.
TEST(GnssLearner, LearnsTheYawMisalignmentAsAnAlignment) {
    magcal::emu::SensorTruth screw = magcal::emu::paper_screw();
    screw.b_uT += kCarIron;
    Drive d(screw);
    d.run(0, 420);
    const auto l = d.learner.learn("s00", std::nullopt, geometry());
    ASSERT_TRUE(l);
    std::printf("yaw alignment %+.3f°, learned %.3f° rms\n", l->yaw_deg, l->learned.rms_deg);
    EXPECT_NEAR(std::abs(l->yaw_deg), 1.116, 0.2);
    EXPECT_LT(l->learned.rms_deg, 0.3);
    EXPECT_GT(median_straight_error(d.platform, l->result.calibration, 420, 600), 0.8);
    EXPECT_LT(median_straight_error(d.platform, l->result.calibration, 420, 600, l->yaw_alignment()), 0.3);
}

// Too few headings yet: nothing is learned before min_bins bins spread over 120° (the first leg alone).
TEST(GnssLearner, LearnsNothingFromOneLeg) {
    Drive d;
    d.run(0, 12);
    EXPECT_GT(d.learner.taken(), 0);
    EXPECT_FALSE(d.learner.learn("s00", std::nullopt, geometry()));
}

// The field's own steadiness test: a second whose neighbours' field moved (a turn the references missed,
// here a 5 µT step half way) is not taken even with a steady course.
TEST(GnssLearner, FieldNotSteadyIsNotTaken) {
    GnssHeadingLearner l;
    for (std::int64_t k = 0; k < 10 * 50; ++k) {
        Vec3 raw(20.0, 5.0, 40.0);
        if (k >= 250) raw.x() += 5.0;
        l.add(k * (kSec / 50), raw);
    }
    EXPECT_FALSE(l.take(5, 40.0, geometry()));   // window 2..8 holds the step at 5 s
    EXPECT_TRUE(l.take(3, 40.0, geometry()) == false);   // window 0..6 too
    GnssHeadingLearner steady;
    for (std::int64_t k = 0; k < 10 * 50; ++k) steady.add(k * (kSec / 50), Vec3(20.0, 5.0, 40.0));
    EXPECT_TRUE(steady.take(5, 40.0, geometry()));
}

// Service::set_course_reference stamps the reference with the injected clock (the samples' clock), so a
// test can drive the learner's time.
TEST(GnssLearner, ServiceStampsCourseReferencesWithItsClock) {
    struct FixedClock final : Clock {
        std::int64_t monotonic_ns() const override { return 123'456'789'000; }
    };
    auto rig = magcald::test::EmulatedRig::paper_like(1);
    magcald::test::TempDir d;
    ServiceOptions o = magcald::test::rig_options(*rig);
    o.acquire = false;
    o.clock = std::make_shared<FixedClock>();
    Service s(magcald::test::sweep_config(*rig, d / "state"), o);
    s.start();
    ASSERT_TRUE(s.set_course_reference(370.0, 12.0, 0.9));
    ASSERT_TRUE(s.course_reference());
    EXPECT_EQ(s.course_reference()->t_ns, 123'456'789'000);
    EXPECT_DOUBLE_EQ(s.course_reference()->track_deg, 10.0);
}

// A calibration learned from the GNSS course is checked against the course, not by the in-use sphere
// monitor (it determines the horizontal terms only; on the drive the monitor moved a correct bias by
// 1.75 µT). Known answer: on a tumbling rig, 8 s after start the imported s00 has a Drift (monitored) and the
// GNSS-learned s01 none (NaN), with the same calibration numbers.
TEST(GnssLearner, NoSphereMonitorOnAGnssLearnedCalibration) {
    auto rig = magcald::test::EmulatedRig::paper_like(2);
    magcald::test::TempDir d;
    const Config c = magcald::test::sweep_config(*rig, d / "state");
    magcal::Calibration cal;
    const magcal::emu::SensorTruth t = magcal::emu::paper_void();
    cal.correction = t.A.inverse();
    cal.correction = 0.5 * (cal.correction + cal.correction.transpose()).eval();
    cal.bias_uT = t.b_uT + Vec3(0.5, -0.3, 0.2);   // s01's (emulated_platform.hpp)
    cal.field_norm_uT = magcald::test::kHm;
    cal.sigma_uT = 0.39;
    {
        Store store(d / "state");
        ASSERT_TRUE(store.prepare());
        CalibrationRecord rec;
        rec.calibration = cal;
        rec.provenance.origin = "gnss";
        rec.provenance.mode = magcal::CalibrationMode::heading;
        rec.provenance.sensor = identity_of(c.sensors[1]);
        rec.provenance.field_norm_uT = cal.field_norm_uT;
        ASSERT_TRUE(store.save("s01", rec));
    }
    Service s(c, magcald::test::rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream(":1.9"));
    magcal::Calibration s00 = cal;
    s00.bias_uT = t.b_uT;
    ASSERT_TRUE(s.import_calibration("s00", s00, "truth"));
    ASSERT_TRUE(s.sensor("s01")->calibrated);
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(8);
    while (std::chrono::steady_clock::now() < end) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 20);
        s.process();
    }
    EXPECT_TRUE(s.sensor("s00")->drift_uT.allFinite());
    EXPECT_FALSE(s.sensor("s01")->drift_uT.allFinite());
}
