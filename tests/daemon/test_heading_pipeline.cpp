// The heading pipeline's run-time consistency (daemon/core/heading_pipeline.hpp): one inconsistent
// sensor is judged from the cycles' stamps, left out of the array heading until it agrees again, and
// forgotten when its calibration changes; Sensor1.Health's precedence (sensor_health.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/heading_pipeline.hpp"
#include "core/sensor_health.hpp"

// Own namespace: tests/daemon is built as unity files, so helpers here must not meet other files' helpers.
namespace magcald::test::pipeline_consistency {
namespace {

using magcal::ConsistencyState;
using magcal::Vec3;

const Vec3 kField(16.5, 4.0, 52.9);       // µT, platform frame (= sensor frame: identity mountings)
constexpr std::int64_t kPeriodNs = 20'000'000;   // 50 Hz cycles

magcal::ArraySensor identity_sensor(const Vec3& bias = Vec3::Zero()) {
    magcal::ArraySensor a;
    a.calibration.bias_uT = bias;
    a.calibration.field_norm_uT = kField.norm();
    a.calibration.sigma_uT = 0.4;
    a.quality.samples = 500;
    return a;
}

HeadingPipeline six_sensors() {
    HeadingPipeline p;
    p.rebuild(std::vector<magcal::ArraySensor>(6, identity_sensor()), magcal::FieldReference::from_ned(kField), {1, 2, 3, 4, 5, 6});
    return p;
}

// One cycle k: every sensor reads kField, sensor 3 kField + d.
void cycle(HeadingPipeline& p, int k, const Vec3& d) {
    for (std::size_t i = 0; i < 6; ++i) p.set_reading(i, i == 3 ? Vec3(kField + d) : kField, true);
    const std::int64_t t = 1'000'000'000 + k * kPeriodNs;
    p.estimate(std::nullopt, t, t);
}

ConsistencyState state(const HeadingPipeline& p, std::size_t k) { return p.consistency(k)->state; }

TEST(HeadingPipelineConsistency, TwelveSecondDisturbanceOfOneOfSix) {
    // 25 µT on y of sensor 3 from cycle 100 to 699 (12 s at 50 Hz). Known answers (trip 1 s, clear 3 s of
    // consecutive cycle time): inconsistent at cycle 149 (the 50th cycle beyond) and not before, left out of
    // the array heading from cycle 150 (the previous cycle's state), ok again at cycle 849 (the 150th cycle
    // within, 3 s after the end: within the 8 s asked for) and voting from 850; its disagreement is exactly
    // ∠(f + d, f) and |f + d| − |f| (the five others read f); the array heading never moves (1e-9°: the
    // Huber weights reject it before it is excluded); the five others stay ok.
    HeadingPipeline p = six_sensors();
    const Vec3 d(0, 25, 0);
    cycle(p, 0, Vec3::Zero());
    const double h0 = p.array_heading_deg();
    ASSERT_TRUE(std::isfinite(h0));
    int tripped = -1, excluded_from = -1, cleared = -1, voting_from = -1;
    for (int k = 0; k < 1000; ++k) {
        const bool disturbed = k >= 100 && k < 700;
        cycle(p, k, disturbed ? d : Vec3::Zero());
        const ConsistencyState s = state(p, 3);
        if (tripped < 0 && s == ConsistencyState::inconsistent) tripped = k;
        if (excluded_from < 0 && p.result().sensors[3].excluded) excluded_from = k;
        if (tripped >= 0 && cleared < 0 && s == ConsistencyState::ok) cleared = k;
        if (cleared >= 0 && voting_from < 0 && !p.result().sensors[3].excluded) voting_from = k;
        ASSERT_NEAR(p.array_heading_deg(), h0, 1e-9) << k;
        for (std::size_t i : {0u, 1u, 2u, 4u, 5u}) ASSERT_EQ(state(p, i), ConsistencyState::ok) << k;
        if (k == 400) {
            const Vec3 v = kField + d;
            EXPECT_NEAR(p.consistency(3)->angle_deg, std::atan2(v.cross(kField).norm(), v.dot(kField)) * 180 / std::numbers::pi, 1e-9);
            EXPECT_NEAR(p.consistency(3)->length_uT, v.norm() - kField.norm(), 1e-9);
            EXPECT_EQ(p.result().sensors_used, 5);
        }
        if (k < 100) ASSERT_EQ(s, ConsistencyState::ok) << k;
    }
    EXPECT_EQ(tripped, 149);
    EXPECT_EQ(excluded_from, 150);
    EXPECT_EQ(cleared, 849);
    EXPECT_EQ(voting_from, 850);
    EXPECT_EQ(p.result().sensors_used, 6);
}

TEST(HeadingPipelineConsistency, AGapBetweenCyclesIsNoTimeOfDisagreement) {
    // Cycles 1.5 s apart (the chips idle while nobody streams): sensor 3 is beyond in every one of 20
    // cycles, yet never 1 s of consecutive cycles, so it stays unknown (never judged ok either); 0.8 s apart
    // (no gap) it trips on the 3rd cycle beyond (0.8 + 0.8 ≥ 1 s after the first, which adds no time).
    HeadingPipeline p = six_sensors();
    for (int k = 0; k < 20; ++k) {
        for (std::size_t i = 0; i < 6; ++i) p.set_reading(i, i == 3 ? Vec3(kField + Vec3(0, 25, 0)) : kField, true);
        const std::int64_t t = 1'000'000'000 + k * 1'500'000'000LL;
        p.estimate(std::nullopt, t, t);
        ASSERT_EQ(state(p, 3), ConsistencyState::unknown) << k;
    }
    HeadingPipeline q = six_sensors();
    int tripped = -1;
    for (int k = 0; k < 5 && tripped < 0; ++k) {
        for (std::size_t i = 0; i < 6; ++i) q.set_reading(i, i == 3 ? Vec3(kField + Vec3(0, 25, 0)) : kField, true);
        const std::int64_t t = 1'000'000'000 + k * 800'000'000LL;
        q.estimate(std::nullopt, t, t);
        if (state(q, 3) == ConsistencyState::inconsistent) tripped = k;
    }
    EXPECT_EQ(tripped, 2);
}

TEST(HeadingPipelineConsistency, ANewCalibrationForgetsOnlyThatSensor) {
    // Sensor 3 inconsistent (25 µT off for 2 s). Known answers: a rebuild with the same keys and the same
    // calibrations keeps it inconsistent and the others ok; a new calibration of sensor 3 (its bias now
    // removes the 25 µT) makes it unknown and leaves the others ok, and the next cycle judges it ok; other
    // keys (a reload changed the sensors) forget every judgement.
    HeadingPipeline p = six_sensors();
    for (int k = 0; k < 100; ++k) cycle(p, k, Vec3(0, 25, 0));
    ASSERT_EQ(state(p, 3), ConsistencyState::inconsistent);
    const auto reference = magcal::FieldReference::from_ned(kField);
    std::vector<magcal::ArraySensor> same(6, identity_sensor());
    p.rebuild(same, reference, {1, 2, 3, 4, 5, 6});
    EXPECT_EQ(state(p, 3), ConsistencyState::inconsistent);
    EXPECT_EQ(state(p, 0), ConsistencyState::ok);

    std::vector<magcal::ArraySensor> recalibrated = same;
    recalibrated[3] = identity_sensor(Vec3(0, 25, 0));
    p.rebuild(recalibrated, reference, {1, 2, 3, 4, 5, 6});
    EXPECT_EQ(state(p, 3), ConsistencyState::unknown);
    for (std::size_t i : {0u, 1u, 2u, 4u, 5u}) EXPECT_EQ(state(p, i), ConsistencyState::ok);
    // The Service hands the pipeline the reading the new calibration corrects: f again.
    for (std::size_t i = 0; i < 6; ++i) p.set_reading(i, kField, true);
    p.estimate(std::nullopt, 3'000'000'000, 3'000'000'000);
    EXPECT_EQ(state(p, 3), ConsistencyState::ok);

    p.rebuild(recalibrated, reference, {1, 2, 3, 4, 5, 7});
    for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(state(p, i), ConsistencyState::unknown);
}

TEST(HeadingPipelineConsistency, MoreSensorsThanTheCheckHoldsAreNotChecked) {
    // 17 sensors (the check holds 16): no judgement (nullptr: Health unknown), none left out, and the
    // array heading is still estimated.
    HeadingPipeline p;
    p.rebuild(std::vector<magcal::ArraySensor>(17, identity_sensor()), magcal::FieldReference::from_ned(kField));
    for (std::size_t i = 0; i < 17; ++i) p.set_reading(i, kField, true);
    p.estimate(std::nullopt, 1'000'000'000, 1'000'000'000);
    EXPECT_EQ(p.consistency(0), nullptr);
    EXPECT_EQ(p.result().sensors_used, 17);
}

TEST(HealthState, PrecedenceOfFaultsInconsistencyAndDrift) {
    // Known answers of the table in sensor_health.hpp.
    using S = HealthState;
    auto h = [](bool reads, ConsistencyState c, bool drifting) { return health_state({reads, c, drifting}); };
    EXPECT_EQ(h(false, ConsistencyState::inconsistent, true), S::unknown);   // faulted/uncalibrated first
    EXPECT_EQ(h(true, ConsistencyState::inconsistent, true), S::drifting);    // a moved iron disagrees too
    EXPECT_EQ(h(true, ConsistencyState::inconsistent, false), S::inconsistent);
    EXPECT_EQ(h(true, ConsistencyState::ok, true), S::drifting);
    EXPECT_EQ(h(true, ConsistencyState::unknown, true), S::drifting);
    EXPECT_EQ(h(true, ConsistencyState::ok, false), S::ok);
    EXPECT_EQ(h(true, ConsistencyState::unknown, false), S::unknown);
}

}  // namespace
}  // namespace magcald::test::pipeline_consistency
