// Disturbance flags and their scope against injected disturbances of known size.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "array_sim.hpp"
#include "heading/disturbance.hpp"

using namespace magcal;
using namespace magcal::test;

namespace {


// Frames of a level turn in which the Earth field is replaced by `field_ned` for every sensor.
std::vector<ArrayFrame> turn_in_field(const Vec3& field_ned, std::uint64_t seed) {
    return level_turn(calibrated().truths, 600, 36.0, seed, field_ned);
}

}  // namespace

TEST(Disturbance, CleanTurnRaisesNoFlags) {
    // 600 frames × 12 sensors, norm and dip tests at 5σ + margin: no flag expected.
    const auto& c = calibrated();
    ArrayHeadingEstimator est(c.sensors, FieldReference::from_ned(kFieldNed));
    int flags = 0;
    for (const auto& f : turn_in_field(kFieldNed, 31)) {
        const Vec3 g = gravity_platform(f.attitude);
        const ArrayHeading h = est.estimate(readings(c.sensors, f), &g);
        EXPECT_EQ(h.scope, DisturbanceScope::none);
        for (const auto& s : h.sensors) flags += s.disturbance.flags != kDisturbNone;
        EXPECT_NEAR(h.disturbance.dip_error_deg, 0.0, 0.6);   // noise 0.12° 1-σ + ~0.15° residual alignment
    }
    EXPECT_EQ(flags, 0);
}

TEST(Disturbance, FieldStrengthChangeSeenByAllIsExternal) {
    // The whole platform next to steel: the field's norm grows by 6 µT (direction kept). Known answer:
    // every sensor's norm test fails with |h| − Hm ≈ +6 µT, the consensus too: scope external.
    const auto& c = calibrated();
    ArrayHeadingEstimator est(c.sensors, FieldReference::from_ned(kFieldNed));
    const Vec3 stronger = kFieldNed * (kFieldNed.norm() + 6.0) / kFieldNed.norm();
    for (const auto& f : turn_in_field(stronger, 32)) {
        const ArrayHeading h = est.estimate(readings(c.sensors, f));
        ASSERT_EQ(h.scope, DisturbanceScope::external);
        EXPECT_TRUE(h.disturbance.flags & kDisturbNorm);
        EXPECT_NEAR(h.disturbance.norm_error_uT, 6.0, 0.3);
        for (const auto& s : h.sensors) EXPECT_TRUE(s.disturbance.flags & kDisturbNorm);
    }
}

TEST(Disturbance, DipChangeWithTheSameNormNeedsGravity) {
    // The field turned 5° further down in the vertical plane, |f| unchanged. Known answer: with gravity the
    // dip test fails (dip − I ≈ +5°) and the norm test does not; without gravity nothing is flagged.
    const auto& c = calibrated();
    ArrayHeadingEstimator est(c.sensors, FieldReference::from_ned(kFieldNed));
    const Vec3 horizontal_dir = Vec3(kFieldNed.x(), kFieldNed.y(), 0).normalized();
    const Vec3 axis = horizontal_dir.cross(Vec3::UnitZ());   // rotating about it tips the field down
    const Vec3 steeper = Eigen::AngleAxisd(5.0 * std::numbers::pi / 180.0, axis) * kFieldNed;
    ASSERT_NEAR(steeper.norm(), kFieldNed.norm(), 1e-9);
    const double i0 = FieldReference::from_ned(kFieldNed).inclination_deg;
    ASSERT_NEAR(FieldReference::from_ned(steeper).inclination_deg - i0, 5.0, 1e-9);
    for (const auto& f : turn_in_field(steeper, 33)) {
        const Vec3 g = gravity_platform(f.attitude);
        const ArrayHeading with = est.estimate(readings(c.sensors, f), &g);
        EXPECT_EQ(with.scope, DisturbanceScope::external);
        EXPECT_TRUE(with.disturbance.flags & kDisturbDip);
        EXPECT_FALSE(with.disturbance.flags & kDisturbNorm);
        EXPECT_NEAR(with.disturbance.dip_error_deg, 5.0, 0.6);
        const ArrayHeading without = est.estimate(readings(c.sensors, f));
        EXPECT_EQ(without.scope, DisturbanceScope::none);
    }
}

TEST(Disturbance, SingleSampleThresholdsFollowTheNoise) {
    // check_disturbance on its own: Hm = 56 µT, Σ = σ²I with σ = 0.4 µT: the norm limit is 5·0.4 + 1 = 3 µT.
    FieldReference ref;
    ref.total_uT = 56.0;
    ref.inclination_deg = 70.0;
    const Mat3 sigma = 0.16 * Mat3::Identity();
    const double i = 70.0 * std::numbers::pi / 180.0;
    const Vec3 g(0, 0, 9.81);
    const Vec3 h = 56.0 * Vec3(std::cos(i), 0, std::sin(i));
    SensorDisturbance d = check_disturbance(h, sigma, &g, ref);
    EXPECT_EQ(d.flags, kDisturbNone);
    EXPECT_NEAR(d.norm_limit_uT, 3.0, 1e-12);
    // dip σ = σ/|h| rad: limit 5·0.4/56 rad + 1° = 3.046°
    EXPECT_NEAR(d.dip_limit_deg, 5 * 0.4 / 56.0 * 180.0 / std::numbers::pi + 1.0, 1e-9);
    EXPECT_EQ(check_disturbance(h * (59.1 / 56.0), sigma, &g, ref).flags, kDisturbNorm);   // +3.1 µT
    EXPECT_EQ(check_disturbance(h * (58.9 / 56.0), sigma, &g, ref).flags, kDisturbNone);   // +2.9 µT
    EXPECT_TRUE(std::isnan(check_disturbance(h, sigma, nullptr, ref).dip_error_deg));
}
