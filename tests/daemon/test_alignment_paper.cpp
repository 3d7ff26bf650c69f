// Regression ("2 with a wrong mounting" reported after a 3-sensor sweep whose config mountings match the
// emulation): three sensors of the paper platform (config/emulation/paper-platform.toml s00-s02: the
// screw at azimuth 0, two mild ones at 60 and 120 deg), simulated in lockstep through the sweep state
// machine. Correct mountings: no sensor is reported with a wrong mounting, every alignment is small and
// applied. One config mounting turned 90 deg: exactly that sensor is reported, and not applied, and its
// true mounting is named.
#include <gtest/gtest.h>

#include <cmath>

#include "core/calibration_session.hpp"
#include "emulation/simulator.hpp"
#include "heading/frames.hpp"
#include "sample_period.hpp"

using namespace magcald;
using magcal::Mat3;
using magcal::Vec3;

namespace {

using magcald::test::kPeriod;

struct Rig {
    std::vector<magcal::emu::SensorTruth> truth;
    std::vector<Mat3> mounting;   // true mountings, sensor -> platform
};

Rig paper_three() {
    Rig r;
    magcal::emu::SensorTruth s00, s01, s02;
    s00.A << 1.0321, 0.0199, -0.0241, -0.0199, 1.0114, -0.0083, -0.0241, -0.0083, 1.0035;
    s00.b_uT = Vec3(4.29, 44.15, -27.86);
    s00.noise_uT = 0.39;
    s01.A << 0.9904, 0.0072, -0.0079, 0.0072, 1.0076, -0.0055, -0.0079, -0.0055, 1.0080;
    s01.b_uT = Vec3(1.21, 0.68, 3.40);
    s01.noise_uT = 0.39;
    s02.A << 1.0229, 0.0055, -0.0012, 0.0055, 1.0199, -0.0099, -0.0012, -0.0099, 1.0071;
    s02.b_uT = Vec3(-5.03, -2.55, -4.82);
    s02.noise_uT = 0.37;
    r.truth = {s00, s01, s02};
    for (double az : {0.0, 60.0, 120.0}) r.mounting.push_back(magcal::rotation_from_rpy_deg(Vec3(0, 0, az)));
    for (std::size_t i = 0; i < 3; ++i) r.truth[i].mounting = r.mounting[i];
    return r;
}

// Runs a lockstep sweep of the three sensors with the given config mountings.
CalibrationSession sweep(const Rig& rig, const std::vector<Mat3>& config_mounting) {
    magcal::emu::SimOptions o;
    o.samples = 30000;
    o.rate_hz = 50;
    o.seed = 7;
    o.orientations = magcal::emu::Orientations::smooth;
    o.rate_dps = 60;
    o.counts_per_gauss = 1300;
    o.field_ned_uT = Vec3(15.85, 3.75, 52.66);
    std::vector<std::vector<magcal::emu::SimSample>> samples;
    // One seed: the attitude path (which depends on it) is the platform's, shared by all three.
    for (const auto& t : rig.truth) samples.push_back(magcal::emu::simulate(o, t));
    std::vector<SweepSensor> sensors;
    for (std::size_t i = 0; i < config_mounting.size(); ++i)
        sensors.push_back({"s0" + std::to_string(i), config_mounting[i], Vec3::Zero()});
    SweepOptions opt;
    opt.field_norm_uT = o.field_ned_uT.norm();
    opt.field_norm_source = magcal::FieldNormSource::model;
    opt.thresholds.timeout_s = 600;
    CalibrationSession s(sensors, opt, 0);
    for (std::size_t k = 0; k < samples[0].size() && s.state() == SweepState::collecting; ++k) {
        const std::int64_t t = static_cast<std::int64_t>(k) * kPeriod;
        for (std::size_t i = 0; i < samples.size(); ++i)
            if (!samples[i][k].overflow) s.add(i, t, samples[i][k].raw_uT);
        if (k % 25 == 0) s.tick(t);
    }
    return s;
}

int wrong_mountings(const CalibrationSession& s) {
    int n = 0;
    for (const SweepResult& r : s.results())
        for (const std::string& w : r.alignment_warnings)
            if (w.find("mounting is probably wrong") != std::string::npos) ++n;
    return n;
}

}  // namespace

TEST(AlignmentPaperPlatform, CorrectMountingsReportNoWrongMounting) {
    const Rig rig = paper_three();
    CalibrationSession s = sweep(rig, rig.mounting);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    for (const SweepResult& r : s.results()) {
        ASSERT_TRUE(r.alignment) << r.name;
        for (const auto& w : r.alignment_warnings) std::printf("%s: %s\n", r.name.c_str(), w.c_str());
        std::printf("%s: alignment %.3f deg, applied %d\n", r.name.c_str(), r.alignment->angle_deg, r.alignment->applied);
        // Known answer: the symmetric roots rotate the frames by at most ~1.1 deg (als.md §4.3).
        EXPECT_LT(r.alignment->angle_deg, 2.0) << r.name;
        EXPECT_TRUE(r.alignment->applied) << r.name;
    }
    EXPECT_EQ(wrong_mountings(s), 0);
    for (const SweepResult& r : s.results()) EXPECT_FALSE(r.mounting_suspect) << r.name;   // no gross error: nothing to name
}

TEST(AlignmentPaperPlatform, OneMountingTurned90DegreesIsReportedAlone) {
    const Rig rig = paper_three();
    std::vector<Mat3> config = rig.mounting;
    config[1] = magcal::rotation_from_rpy_deg(Vec3(0, 0, 150));   // s01 typed as 150 deg instead of 60
    CalibrationSession s = sweep(rig, config);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    for (const SweepResult& r : s.results())
        for (const auto& w : r.alignment_warnings) std::printf("%s: %s\n", r.name.c_str(), w.c_str());
    EXPECT_EQ(wrong_mountings(s), 1);
    const SweepResult& bad = s.results()[1];
    ASSERT_EQ(bad.alignment_warnings.size(), 2u);
    EXPECT_EQ(bad.alignment_warnings[0].rfind("s01: rotated 90.", 0), 0u) << bad.alignment_warnings[0];   // named, not numbered
    // The mounting that explains it is named (lib/heading/mounting_suspect.hpp on the sweep's samples): the
    // true Rz(60°), which is the configured Rz(150°) turned by −90° (a candidate M_c·E), to 1e-9; the
    // second warning ends with its config line.
    ASSERT_TRUE(bad.mounting_suspect);
    EXPECT_TRUE(bad.mounting_suspect->wrong) << bad.mounting_suspect->message;
    EXPECT_LT((bad.mounting_suspect->mounting - rig.mounting[1]).cwiseAbs().maxCoeff(), 1e-9) << bad.mounting_suspect->mounting;
    EXPECT_NEAR(bad.mounting_suspect->change_deg, 90.0, 1e-6);
    EXPECT_GE(bad.mounting_suspect->ratio, 4.0);
    const std::string line = magcal::mounting_config_line(rig.mounting[1]);
    EXPECT_EQ(bad.alignment_warnings[1].rfind("s01: the configured mounting is wrong by 90 deg", 0), 0u) << bad.alignment_warnings[1];
    EXPECT_NE(bad.alignment_warnings[1].find(line), std::string::npos) << bad.alignment_warnings[1] << "\n" << line;
    for (std::size_t i : {0u, 2u}) EXPECT_FALSE(s.results()[i].mounting_suspect) << i;
    ASSERT_TRUE(bad.alignment);
    EXPECT_NEAR(bad.alignment->angle_deg, 90.0, 3.0);
    EXPECT_FALSE(bad.alignment->applied);
    for (std::size_t i : {0u, 2u}) {
        ASSERT_TRUE(s.results()[i].alignment);
        EXPECT_LT(s.results()[i].alignment->angle_deg, 2.0) << i;
        EXPECT_TRUE(s.results()[i].alignment->applied) << i;
    }
}
