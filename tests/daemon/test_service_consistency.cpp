// Sensor1.Health through the Service (the real acquisition on the emulated paper-like rig, still): the
// run-time consistency check judges each calibrated sensor against the others, a wrongly calibrated one
// is inconsistent and out of the array heading, a new calibration forgets the judgement, a fault takes
// precedence.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "service_fixture.hpp"
#include "temp_dir.hpp"

namespace magcald::test::service_consistency {
namespace {

// Sensor i's own calibration: its bias (the rig's), the void correction of plausible_calibration (the
// rig's A differ from it by at most ~2 %, far inside the check's limits).
magcal::Calibration own_calibration(const EmulatedRig& rig, std::size_t i) {
    magcal::Calibration c = plausible_calibration(kHm);
    c.bias_uT = rig.emulation.buses[0].sensors[i].b_uT;
    return c;
}

HealthState health(const Service& s, const std::string& n) { return s.sensor(n)->health; }

double angle_between(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

// The circular mean of the manager's array heading over `seconds` of cycles (one estimate of the still rig
// scatters by ~0.6°: σ 0.39 µT per sensor on a 17 µT horizontal field, five or six sensors).
double mean_heading(Service& s, double seconds) {
    double c = 0, sn = 0;
    run_service_until(s, [&] {
        const double h = s.manager().heading_deg;
        if (std::isfinite(h)) c += std::cos(h * M_PI / 180), sn += std::sin(h * M_PI / 180);
        return false;
    }, seconds);
    return std::atan2(sn, c) * 180 / M_PI;
}

TEST(ServiceConsistency, AWrongCalibrationIsInconsistentUntilTheRightOneIsImported) {
    // Six sensors, still. Known answers: each with its own calibration, all six "ok" with a finite
    // Disagreement under 2° and 2 µT; s02 given a bias 25 µT off on y: "unknown" at once (a new calibration
    // forgets its judgement), "inconsistent" after 1 s of cycles (0.8..3 s of the test's clock), its
    // Disagreement beyond 5° or 5 µT, the five others still "ok", the mean array heading within 0.5° of
    // before (s02 left out); its right calibration again: "unknown" at once, then "ok".
    auto rig = EmulatedRig::paper_like(6, magcal::emu::Phase::Kind::still);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    for (std::size_t i = 0; i < 6; ++i) ASSERT_TRUE(s.import_calibration(rig->sensors[i].name, own_calibration(*rig, i), "test", true));
    for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(health(s, rig->sensors[i].name), HealthState::unknown) << "before any cycle";
    ASSERT_TRUE(s.claim_stream("c"));
    auto all_ok = [&] {
        for (const SensorView& v : s.sensors())
            if (v.health != HealthState::ok) return false;
        return true;
    };
    run_service_until(s, all_ok, 10);
    ASSERT_TRUE(all_ok());
    const SensorView before = *s.sensor("s02");
    EXPECT_TRUE(std::isfinite(before.disagreement_angle_deg));
    EXPECT_LT(before.disagreement_angle_deg, 2.0);
    EXPECT_LT(std::abs(before.disagreement_length_uT), 2.0);
    const double heading0 = mean_heading(s, 1.0);
    ASSERT_TRUE(std::isfinite(heading0));

    magcal::Calibration wrong = own_calibration(*rig, 2);
    wrong.bias_uT.y() += 25.0;
    ASSERT_TRUE(s.import_calibration("s02", wrong, "test", true));
    EXPECT_EQ(health(s, "s02"), HealthState::unknown);
    const auto t0 = std::chrono::steady_clock::now();
    run_service_until(s, [&] { return health(s, "s02") == HealthState::inconsistent; }, 10);
    const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(health(s, "s02"), HealthState::inconsistent);
    EXPECT_GE(took_s, 0.8);   // trip_s = 1 s of consecutive cycles (samples queued before the import count)
    EXPECT_LE(took_s, 3.0);
    const SensorView bad = *s.sensor("s02");
    EXPECT_TRUE(bad.disagreement_angle_deg > 5.0 || std::abs(bad.disagreement_length_uT) > 5.0)
        << bad.disagreement_angle_deg << "° " << bad.disagreement_length_uT << " µT";
    for (const char* n : {"s00", "s01", "s03", "s04", "s05"}) EXPECT_EQ(health(s, n), HealthState::ok) << n;
    EXPECT_LE(angle_between(mean_heading(s, 1.0), heading0), 0.5);
    EXPECT_EQ(health(s, "s02"), HealthState::inconsistent);

    ASSERT_TRUE(s.import_calibration("s02", own_calibration(*rig, 2), "test", true));
    EXPECT_EQ(health(s, "s02"), HealthState::unknown);
    run_service_until(s, [&] { return health(s, "s02") == HealthState::ok; }, 5);
    EXPECT_EQ(health(s, "s02"), HealthState::ok);
}

TEST(ServiceConsistency, AFaultTakesPrecedenceAndUncalibratedIsUnknown) {
    // Known answers: a faulted sensor's Health is "unknown" (State says faulted) while the others stay
    // "ok"; an uncalibrated sensor is "unknown" with NaN Disagreement.
    auto rig = EmulatedRig::paper_like(5, magcal::emu::Phase::Kind::still);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    for (std::size_t i = 0; i < 4; ++i) ASSERT_TRUE(s.import_calibration(rig->sensors[i].name, own_calibration(*rig, i), "test", true));
    ASSERT_TRUE(s.claim_stream("c"));
    run_service_until(s, [&] { return health(s, "s00") == HealthState::ok && health(s, "s01") == HealthState::ok; }, 10);
    EXPECT_EQ(health(s, "s04"), HealthState::unknown);
    EXPECT_TRUE(std::isnan(s.sensor("s04")->disagreement_angle_deg));
    magcal::emu::SensorFaults f;
    f.disconnect_after_s = rig->hardware->now_s() + 0.05;
    rig->set_faults("s01", f);
    run_service_until(s, [&] { return s.sensor("s01")->state == SensorState::faulted; }, 10);
    ASSERT_EQ(s.sensor("s01")->state, SensorState::faulted);
    EXPECT_EQ(health(s, "s01"), HealthState::unknown);
    EXPECT_EQ(health(s, "s00"), HealthState::ok);
}

}  // namespace
}  // namespace magcald::test::service_consistency
