// The sweep state machine on simulated samples (emulation simulator, known truth): a full sweep ends by
// itself with a good result matching the truth, a still platform does not flood the accumulator, memory
// stays bounded, a partial sweep times out with a reason naming what is missing, cancel works, and a
// two-sensor sweep recovers the relative mounting rotation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "core/calibration_session.hpp"
#include "emulation/simulator.hpp"
#include "sample_period.hpp"

using namespace magcald;
using magcal::Mat3;
using magcal::Vec3;

namespace {

using magcald::test::kPeriod;

Mat3 sqrtm_spd(const Mat3& m) {
    Eigen::SelfAdjointEigenSolver<Mat3> es(m);
    return es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}
// The correction a symmetric-root fit recovers: sqrtm((A·Aᵀ)⁻¹) (als.md §4.1).
Mat3 true_correction(const Mat3& A) { return sqrtm_spd((A * A.transpose()).inverse()); }

SweepOptions options(double hm = Vec3(16.5, 4.0, 52.9).norm()) {
    SweepOptions o;
    o.field_norm_uT = hm;
    o.field_norm_source = magcal::FieldNormSource::model;
    o.thresholds.timeout_s = 120;
    return o;
}

magcal::emu::SimOptions sim(magcal::emu::Orientations o, int n, std::uint64_t seed = 3) {
    magcal::emu::SimOptions s;
    s.samples = n;
    s.rate_hz = 50;
    s.seed = seed;
    s.orientations = o;
    s.rate_dps = 90;
    s.counts_per_gauss = 1300;   // HMC5843 at gain 1
    return s;
}

// Feeds samples until the session leaves `collecting`; returns how many were fed.
std::size_t feed(CalibrationSession& s, std::size_t index, const std::vector<magcal::emu::SimSample>& samples) {
    std::size_t k = 0;
    for (; k < samples.size() && s.state() == SweepState::collecting; ++k) {
        if (!samples[k].overflow) s.add(index, static_cast<std::int64_t>(k) * kPeriod, samples[k].raw_uT);
        if (k % 25 == 0) s.tick(static_cast<std::int64_t>(k) * kPeriod);
    }
    return k;
}

}  // namespace

TEST(CalibrationSession, FullSweepEndsByItselfAndMatchesTheTruth) {
    const auto truth = magcal::emu::paper_screw();
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::smooth, 20000), truth);
    CalibrationSession s({{"s03", Mat3::Identity()}}, options(), 0);
    EXPECT_EQ(s.state(), SweepState::collecting);
    const std::size_t fed = feed(s, 0, samples);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    EXPECT_LT(fed, samples.size());   // it ended by itself, before the data ran out
    EXPECT_DOUBLE_EQ(s.progress(), 1.0);
    ASSERT_EQ(s.results().size(), 1u);
    const SweepResult& r = s.results()[0];
    EXPECT_TRUE(r.fitted);
    EXPECT_EQ(r.verdict, magcal::Verdict::good) << ::testing::PrintToString(r.reasons);
    EXPECT_GE(r.samples, 300);
    EXPECT_GE(r.coverage, 0.8);
    // Known answer (paper Table 3 truth): b within 0.3 µT, correction within 0.5% (Frobenius).
    EXPECT_LT((r.calibration.bias_uT - truth.b_uT).norm(), 0.3) << r.calibration.bias_uT.transpose();
    const Mat3 c = true_correction(truth.A);
    EXPECT_LT((r.calibration.correction - c).norm() / c.norm(), 0.005);
    EXPECT_NEAR(r.sigma_uT, truth.noise_uT, 0.1);
    EXPECT_EQ(r.field_norm_source, magcal::FieldNormSource::model);
    std::printf("sweep ended after %zu samples (%.1f s), kept %d, |Δb| = %.3f µT, correction error %.3f%%, σ̂ = %.3f µT\n", fed,
                fed / 50.0, r.samples, (r.calibration.bias_uT - truth.b_uT).norm(), 100 * (r.calibration.correction - c).norm() / c.norm(),
                r.sigma_uT);
}

TEST(CalibrationSession, StillPlatformDoesNotFloodTheAccumulator) {
    auto o = sim(magcal::emu::Orientations::yaw_only, 3000);
    o.rate_dps = 0.0;   // level and not turning: not moving at all
    const auto samples = magcal::emu::simulate(o, magcal::emu::paper_void());
    CalibrationSession s({{"s00", Mat3::Identity()}}, options(), 0);
    feed(s, 0, samples);
    const auto p = s.sensor_progress();
    ASSERT_EQ(p.size(), 1u);
    EXPECT_EQ(p[0].seen, 3000);
    // Noise (0.39 µT on 56 µT: ~0.4°) never moves the direction by the 2° spacing: one sample kept,
    // a handful at most.
    EXPECT_LE(p[0].samples, 5);
    EXPECT_LT(p[0].coverage, 0.05);
    EXPECT_FALSE(p[0].missing_regions.empty());
}

TEST(CalibrationSession, MemoryIsBoundedByMaxSamples) {
    auto opt = options();
    opt.thresholds.max_samples = 800;
    opt.thresholds.min_samples = 100000;   // never done: keep collecting
    opt.thresholds.min_spacing_deg = 0;
    opt.thresholds.timeout_s = 86400;
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::uniform, 20000), magcal::emu::paper_void());
    CalibrationSession s({{"s00", Mat3::Identity()}}, opt, 0);
    feed(s, 0, samples);
    EXPECT_EQ(s.state(), SweepState::collecting);
    EXPECT_LE(s.sensor_progress()[0].samples, 800);
    EXPECT_GE(s.sensor_progress()[0].samples, 700);   // the per-cell caps fill almost evenly on a uniform sphere
    s.finish();
    ASSERT_EQ(s.state(), SweepState::fitted);
    EXPECT_TRUE(s.results()[0].fitted);   // a sweep's own threshold is not the fit's: 800 samples fit fine
    EXPECT_EQ(s.results()[0].verdict, magcal::Verdict::good) << ::testing::PrintToString(s.results()[0].reasons);
}

TEST(CalibrationSession, LevelTurnsTimeOutWithAReason) {
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::yaw_only, 3000), magcal::emu::paper_void());
    auto opt = options();
    opt.thresholds.timeout_s = 30;
    CalibrationSession s({{"s07", Mat3::Identity()}}, opt, 0);
    feed(s, 0, samples);   // 60 s of data: the timeout at 30 s ends it
    ASSERT_EQ(s.state(), SweepState::failed);
    const std::string& why = s.failure_reason();
    EXPECT_NE(why.find("timed out after 30 s"), std::string::npos) << why;
    EXPECT_NE(why.find("s07"), std::string::npos) << why;
    EXPECT_NE(why.find("missing:"), std::string::npos) << why;
    EXPECT_LT(s.progress(), 1.0);
    ASSERT_EQ(s.results().size(), 1u);   // the result of what was collected is still shown
    EXPECT_NE(s.results()[0].verdict, magcal::Verdict::good);
}

TEST(CalibrationSession, CancelStopsCollecting) {
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::smooth, 200), magcal::emu::paper_void());
    CalibrationSession s({{"s00", Mat3::Identity()}}, options(), 0);
    feed(s, 0, samples);
    const int kept = s.sensor_progress()[0].samples;
    EXPECT_GT(kept, 0);
    s.cancel();
    EXPECT_EQ(s.state(), SweepState::cancelled);
    s.add(0, 999 * kPeriod, Vec3(30, 40, 50));
    EXPECT_EQ(s.sensor_progress()[0].samples, kept);
    EXPECT_FALSE(s.tick(1'000'000'000'000));
    EXPECT_EQ(s.state(), SweepState::cancelled);
}

TEST(CalibrationSession, NoSensorsFails) {
    CalibrationSession s({}, options(), 0);
    EXPECT_EQ(s.state(), SweepState::failed);
}

TEST(CalibrationSession, TwoSensorsGiveTheirRelativeRotation) {
    // Sensor b is really mounted 3° about z from what its config says (identity). Both have symmetric
    // distortions, so the symmetric-root fit adds no rotation of its own: the alignment must find the
    // 3° between them (split around the array mean).
    magcal::emu::SensorTruth a, b;
    a.A << 1.03, 0.02, -0.02, 0.02, 0.98, 0.01, -0.02, 0.01, 1.01;
    a.b_uT = Vec3(4, 40, -25);
    a.noise_uT = 0.39;
    b = a;
    b.b_uT = Vec3(-10, 5, 12);
    b.mounting = Eigen::AngleAxisd(3.0 * M_PI / 180, Vec3::UnitZ()).toRotationMatrix();
    auto o = sim(magcal::emu::Orientations::smooth, 20000);
    const auto sa = magcal::emu::simulate(o, a), sb = magcal::emu::simulate(o, b);
    CalibrationSession s({{"a", Mat3::Identity()}, {"b", Mat3::Identity()}}, options(), 0);
    for (std::size_t k = 0; k < sa.size() && s.state() == SweepState::collecting; ++k) {
        const std::int64_t t = static_cast<std::int64_t>(k) * kPeriod;   // lockstep: one stamp for both
        if (!sa[k].overflow) s.add(0, t, sa[k].raw_uT);
        if (!sb[k].overflow) s.add(1, t, sb[k].raw_uT);
        if (k % 25 == 0) s.tick(t);
    }
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    const auto& r = s.results();
    ASSERT_TRUE(r[0].alignment && r[1].alignment);
    const Mat3 rel = r[1].alignment->rotation * r[0].alignment->rotation.transpose();
    const double rel_deg = Eigen::AngleAxisd(rel).angle() * 180 / M_PI;
    EXPECT_NEAR(rel_deg, 3.0, 0.3);
    EXPECT_NEAR(r[0].alignment->angle_deg, 1.5, 0.3);
    EXPECT_TRUE(r[0].alignment->applied);
    std::printf("relative rotation found: %.3f° (truth 3°)\n", rel_deg);
}

TEST(CalibrationSession, StateChangeDuringTheSweepIsNamedInTheMessage) {
    // Known answer: a smooth sweep at 50 Hz (90°/s); from t = 40 s (sample 2000) the hard iron is +30 µT
    // on x (a magnet put down next to the sensor). The sweep needs 2000 kept samples, so both states are
    // in it: the result is poor with state_change, the sweep's message names s03 and the time (40 s ± 1),
    // and the noise measured from successive samples is the simulated σ = 0.39 µT (± 50 %: the motion
    // between samples adds ~0.05 µT).
    const auto truth = magcal::emu::paper_screw();
    auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::smooth, 12000), truth);
    for (std::size_t k = 2000; k < samples.size(); ++k) samples[k].raw_uT += Vec3(30, 0, 0);
    SweepOptions o = options();
    o.thresholds.min_samples = 2000;
    SweepSensor sensor{"s03", Mat3::Identity()};
    set_chip_limits(sensor, "hmc5843", 1);
    EXPECT_NEAR(sensor.range_uT, 2047.0 / 13.0, 1e-9);   // full scale at GN 1: 2047 counts / 1300 per G
    CalibrationSession s({sensor}, o, 0);
    feed(s, 0, samples);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    const SweepResult& r = s.results()[0];
    EXPECT_EQ(r.verdict, magcal::Verdict::poor) << ::testing::PrintToString(r.reasons);
    EXPECT_NE(std::find(r.reasons.begin(), r.reasons.end(), "state_change"), r.reasons.end()) << ::testing::PrintToString(r.reasons);
    ASSERT_EQ(r.state_changes_s.size(), 1u);
    EXPECT_NEAR(r.state_changes_s[0], 40.0, 1.0);
    EXPECT_NE(s.message().find("s03"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("moving iron"), std::string::npos) << s.message();
    EXPECT_TRUE(std::isfinite(r.measured_noise_uT));
    EXPECT_NEAR(r.measured_noise_uT, truth.noise_uT, 0.5 * truth.noise_uT);
    std::printf("state change at %.2f s; measured noise %.3f uT; message: %s\n", r.state_changes_s[0], r.measured_noise_uT, s.message().c_str());
}

TEST(CalibrationSession, BiasThatSaturatesTheChipIsRejected) {
    // Known answer: HMC5843 at GN 1 measures ±157.5 µT per axis; 130 µT of hard iron on x plus the
    // 55.6 µT field reaches 186 µT on x → rejected (implausible_bias). At GN 5 (±445 µT) it is not.
    auto truth = magcal::emu::paper_screw();
    truth.b_uT = Vec3(130, 0, 0);
    auto sim_opt = sim(magcal::emu::Orientations::smooth, 20000);
    sim_opt.counts_per_gauss = 0;   // no clipping in the simulation: the judgement is the fit's
    const auto samples = magcal::emu::simulate(sim_opt, truth);
    for (int gain : {1, 5}) {
        SweepSensor sensor{"s03", Mat3::Identity()};
        set_chip_limits(sensor, "hmc5843", gain);
        CalibrationSession s({sensor}, options(), 0);
        feed(s, 0, samples);
        ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
        const auto& reasons = s.results()[0].reasons;
        const bool bias = std::find(reasons.begin(), reasons.end(), "implausible_bias") != reasons.end();
        EXPECT_EQ(bias, gain == 1) << gain << ::testing::PrintToString(reasons);
        EXPECT_EQ(s.results()[0].verdict == magcal::Verdict::rejected, gain == 1) << gain;
    }
}
