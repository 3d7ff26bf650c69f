// Run-time consistency across the array (lib/heading/consistency.hpp) and the array heading leaving an
// inconsistent sensor out (SensorReading::excluded).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "array_sim.hpp"
#include "heading/consistency.hpp"

using namespace magcal;
using namespace magcal::test;

namespace {

ConsistencyInput input(const Vec3& v, double sigma_uT) {
    ConsistencyInput in;
    in.field_platform_uT = v;
    in.covariance_platform = sigma_uT * sigma_uT * Mat3::Identity();
    in.valid = true;
    return in;
}

std::vector<ConsistencyInput> inputs_of(const ArrayHeading& h) {
    std::vector<ConsistencyInput> in(h.sensors.size());
    for (std::size_t i = 0; i < in.size(); ++i) {
        in[i].field_platform_uT = h.sensors[i].field_platform_uT;
        in[i].covariance_platform = h.sensors[i].covariance_platform;
        in[i].valid = std::isfinite(h.sensors[i].heading_deg);
    }
    return in;
}

}  // namespace

TEST(Consistency, DisagreementIsAgainstTheOthersConsensusExactly) {
    // Five sensors see f exactly, the sixth f + d. Known answers: the others' consensus is f (the sixth is
    // never compared with itself), so θ = ∠(f + d, f) and ℓ = |f + d| − |f| exactly; the five see the sixth
    // only through a Huber-bounded (here rejected) weight: their θ is 0 and ℓ is 0.
    const Vec3 f(16.5, 4.0, 52.9), d(0.0, 5.0, 0.0);
    std::vector<ConsistencyInput> in(6, input(f, 0.4));
    in[5] = input(f + d, 0.4);
    ConsistencyMonitor mon(6);
    ASSERT_TRUE(mon.update(in, 0.1));
    const auto& r = mon.result();
    const double theta = std::atan2((f + d).cross(f).norm(), (f + d).dot(f)) * 180.0 / std::numbers::pi;
    EXPECT_NEAR(r.sensors[5].angle_deg, theta, 1e-9);
    EXPECT_NEAR(r.sensors[5].length_uT, (f + d).norm() - f.norm(), 1e-9);
    EXPECT_TRUE(r.sensors[5].beyond);
    EXPECT_EQ(r.sensors[5].weight, 0.0);   // z = 5/√(0.48+0.09)·… > reject: out of the consensus
    for (int i = 0; i < 5; ++i) {
        EXPECT_NEAR(r.sensors[i].angle_deg, 0.0, 1e-6);
        EXPECT_NEAR(r.sensors[i].length_uT, 0.0, 1e-9);
        EXPECT_FALSE(r.sensors[i].beyond);
        EXPECT_EQ(r.sensors[i].state, ConsistencyState::ok);
    }
    EXPECT_EQ(r.sensors[5].state, ConsistencyState::unknown);   // one cycle beyond is not yet persistent
    EXPECT_TRUE(r.consensus_uT.isApprox(f, 1e-12));
}

TEST(Consistency, LimitsComeFromEachSensorsOwnUncertainty) {
    // The same 4 µT offset (along the field, so a length difference) on a sensor with σ = 0.4 µT per axis and
    // on one with σ = 2 µT. Known answers: limit = 5·√(uᵀΣ_d u) + 1 µT with Σ_d = Σ_i + Σ_m₋ᵢ + 0.3²·I and
    // Σ_m₋ᵢ = σ₀²/4 · I (four others at σ₀ = 0.4, equal weights): 5·√(0.16 + 0.04 + 0.09) + 1 = 3.693 µT
    // (beyond) and 5·√(4 + 0.04 + 0.09) + 1 = 11.16 µT (within).
    const Vec3 f(16.5, 4.0, 52.9);
    const Vec3 d = 4.0 * f.normalized();
    for (const double sigma : {0.4, 2.0}) {
        std::vector<ConsistencyInput> in(5, input(f, 0.4));
        in[4] = input(f + d, sigma);
        ConsistencyMonitor mon(5);
        mon.update(in, 0.1);
        const auto& s = mon.result().sensors[4];
        const double limit = 5.0 * std::sqrt(sigma * sigma + 0.04 + 0.09) + 1.0;
        EXPECT_NEAR(s.length_limit_uT, limit, 1e-9) << sigma;
        EXPECT_NEAR(s.length_uT, 4.0, 1e-9);
        EXPECT_EQ(s.beyond, 4.0 > limit) << sigma;
    }
}

TEST(Consistency, TripsAfterOneSecondAndClearsAfterThreeSecondsOfAgreement) {
    // 10 Hz, sensor 3 of five offset by 10 µT from cycle 20 to cycle 59 (4 s). Known answers (trip_s = 1,
    // clear_s = 3): inconsistent at cycle 29 (the 10th cycle beyond), not before; ok again at cycle 89 (the
    // 30th cycle within); a one-cycle gap (invalid sample) restarts the run; the others stay ok.
    const Vec3 f(16.5, 4.0, 52.9);
    ConsistencyMonitor mon(5);
    int tripped = -1, cleared = -1;
    for (int k = 0; k < 120; ++k) {
        std::vector<ConsistencyInput> in(5, input(f, 0.4));
        if (k >= 20 && k < 60) in[3] = input(f + Vec3(10, 0, 0), 0.4);
        mon.update(in, 0.1);
        const auto st = mon.result().sensors[3].state;
        if (tripped < 0 && st == ConsistencyState::inconsistent) tripped = k;
        if (tripped >= 0 && cleared < 0 && st == ConsistencyState::ok) cleared = k;
        for (int i : {0, 1, 2, 4}) ASSERT_EQ(mon.result().sensors[i].state, ConsistencyState::ok) << k;
    }
    EXPECT_EQ(tripped, 29);
    EXPECT_EQ(cleared, 89);

    // A gap: 9 cycles beyond, one invalid, 9 beyond: never 1 s in a row, so never inconsistent.
    ConsistencyMonitor gap(5);
    for (int k = 0; k < 19; ++k) {
        std::vector<ConsistencyInput> in(5, input(f, 0.4));
        in[3] = input(f + Vec3(10, 0, 0), 0.4);
        if (k == 9) in[3].valid = false;
        gap.update(in, 0.1);
        EXPECT_NE(gap.result().sensors[3].state, ConsistencyState::inconsistent) << k;
    }
    EXPECT_TRUE(std::isnan(gap.result().sensors[3].angle_deg) == false);
}

TEST(Consistency, TwoSensorsJudgeNobody) {
    // With two valid sensors nobody can tell which one is wrong: the disagreement is reported, the
    // states stay unknown (min_sensors = 3) however long they disagree.
    const Vec3 f(16.5, 4.0, 52.9);
    ConsistencyMonitor mon(3);
    for (int k = 0; k < 50; ++k) {
        std::vector<ConsistencyInput> in{input(f, 0.4), input(f + Vec3(10, 0, 0), 0.4), ConsistencyInput{}};
        mon.update(in, 0.1);
    }
    const auto& r = mon.result();
    EXPECT_EQ(r.valid_sensors, 2);
    EXPECT_GT(r.sensors[1].angle_deg, 5.0);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(r.sensors[i].state, ConsistencyState::unknown);
    EXPECT_TRUE(std::isnan(r.sensors[2].angle_deg));
    EXPECT_FALSE(mon.update(std::vector<ConsistencyInput>(2), 0.1));   // wrong count: refused
}

TEST(Consistency, ExcludedSensorIsLeftOutOfTheArrayHeadingExactly) {
    // Known answer: the array heading with sensor 2 excluded equals the heading of the same array with
    // sensor 2's reading unhealthy (1e-9°), and sensor 2 is still reported (its own heading, Σ) but not used.
    const auto& c = calibrated();
    const std::vector<ArraySensor> six(c.sensors.begin(), c.sensors.begin() + 6);
    const std::vector<emu::SensorTruth> truths(c.truths.begin(), c.truths.begin() + 6);
    const auto turn = level_turn(truths, 50, 36.0, 31);
    ArrayHeadingEstimator est(six, FieldReference::from_ned(kFieldNed));
    for (const auto& f : turn) {
        auto r = readings(six, f);
        r[2].excluded = true;
        const ArrayHeading h = est.estimate(r);
        r[2].excluded = false;
        r[2].healthy = false;
        const ArrayHeading ref = est.estimate(r);
        EXPECT_NEAR(wrap_180(h.magnetic_deg - ref.magnetic_deg), 0.0, 1e-9);
        EXPECT_EQ(h.sensors_used, 5);
        EXPECT_FALSE(h.sensors[2].used);
        EXPECT_TRUE(h.sensors[2].excluded);
        EXPECT_EQ(h.sensors[2].weight, 0.0);
        EXPECT_TRUE(std::isfinite(h.sensors[2].heading_deg));
        EXPECT_GT(h.sensors[2].covariance_platform.trace(), 0.0);
    }
}

TEST(Consistency, LocalDisturbanceOfOneOfSixSensors) {
    // The six horizontal sensors of the calibrated screw array (σ = 0.39 µT) on a level turn at 10 Hz, 30 s.
    // A source next to sensor 2 adds 25 µT (platform frame, (15, −20, 0)) for 12 s, cycles 50..169. The
    // daemon's loop: the array heading uses the exclusion of the previous cycle's states.
    // Known answers: sensor 2 is inconsistent 1 s after the disturbance starts (cycle 59, +1 for a noisy
    // cycle) and ok again ≤ 8 s after it ends (cycle ≤ 249; 3 s of agreement: cycle 199 unless noise breaks
    // the run); the five others are never inconsistent. The array heading: against the five others alone
    // (the same samples without the disturbance, sensor 2 left out while disturbed), it moves ≤ 0.1° in
    // every cycle (measured: < 0.001°), also in the second before sensor 2 is declared inconsistent (the
    // array's Huber weights reject a 25 µT outlier by themselves); against the undisturbed six-sensor heading, its mean over the 12 s moves ≤ 0.5° (what is
    // left is the noise of one sensor fewer: one HMC5843 has ≈ 1.35° per sample at H = 16.5 µT). The mean of
    // sensor 2's θ matches ∠(h + d, h) of the truth within 0.5° (per cycle the noise is ≈ 0.4°).
    const auto& c = calibrated();
    const std::vector<ArraySensor> six(c.sensors.begin(), c.sensors.begin() + 6);
    const std::vector<emu::SensorTruth> truths(c.truths.begin(), c.truths.begin() + 6);
    const auto clean = level_turn(truths, 300, 12.0, 41);
    auto frames = clean;
    const Vec3 d_platform(15.0, -20.0, 0.0);
    for (int k = 50; k < 170; ++k)
        frames[k].raw_uT[2] += truths[2].A * (truths[2].mounting.transpose() * d_platform);

    ArrayHeadingEstimator est(six, FieldReference::from_ned(kFieldNed));
    ConsistencyMonitor mon(6);
    ArrayHeading h, same, ref;
    int tripped = -1, cleared = -1, others = 0;
    double worst_same = 0, worst_ref = 0, mean_shift = 0, mean_theta_err = 0;
    for (int k = 0; k < 300; ++k) {
        auto r = readings(six, frames[k]);
        auto rc = readings(six, clean[k]);
        for (std::size_t i = 0; i < 6; ++i) r[i].excluded = rc[i].excluded = mon.result().inconsistent(i);
        if (k >= 50 && k < 170) rc[2].excluded = true;   // the reference: the five others alone
        est.estimate(r, nullptr, h);
        est.estimate(rc, nullptr, same);
        est.estimate(readings(six, clean[k]), nullptr, ref);
        mon.update(inputs_of(h), 0.1);
        const auto& s2 = mon.result().sensors[2];
        if (tripped < 0 && s2.state == ConsistencyState::inconsistent) tripped = k;
        if (tripped >= 0 && k >= 170 && cleared < 0 && s2.state == ConsistencyState::ok) cleared = k;
        for (int i : {0, 1, 3, 4, 5}) others += mon.result().inconsistent(i);
        worst_same = std::max(worst_same, std::abs(wrap_180(h.magnetic_deg - same.magnetic_deg)));
        worst_ref = std::max(worst_ref, std::abs(wrap_180(h.magnetic_deg - ref.magnetic_deg)));
        if (k >= 50 && k < 170) {
            mean_shift += wrap_180(h.magnetic_deg - ref.magnetic_deg) / 120.0;
            const Vec3 truth = frames[k].attitude.toRotationMatrix().transpose() * kFieldNed;
            const Vec3 dist = truth + d_platform;
            const double theta = std::atan2(dist.cross(truth).norm(), dist.dot(truth)) * 180.0 / std::numbers::pi;
            mean_theta_err += (s2.angle_deg - theta) / 120.0;
        }
    }
    std::printf("disturbed sensor: inconsistent at cycle %d, ok again at %d; array heading moved <= %.3f deg "
                "(against the five others), <= %.3f deg (six clean), mean %.3f deg; mean angle error %.3f deg; "
                "others inconsistent %d cycles\n",
                tripped, cleared, worst_same, worst_ref, mean_shift, mean_theta_err, others);
    EXPECT_GE(tripped, 59);
    EXPECT_LE(tripped, 60);
    EXPECT_GE(cleared, 199);
    EXPECT_LE(cleared, 249);
    EXPECT_EQ(others, 0);
    EXPECT_LE(worst_same, 0.1);
    EXPECT_LE(std::abs(mean_shift), 0.5);
    EXPECT_LE(std::abs(mean_theta_err), 0.5);
}
