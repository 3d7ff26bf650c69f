// Service::import_calibration (magcalctl import): the accept rules applied to a calibration made
// elsewhere, atomic storage with history, provenance "import", survival of a restart.
#include <gtest/gtest.h>
#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "core/service.hpp"
#include "core/store.hpp"
#include "fit/calibrator.hpp"
#include "emulated_platform.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;
using magcald::test::plausible_calibration;
using magcald::test::rig_options;
using magcald::test::status_code;
using magcald::test::sweep_config;
using magcal::Mat3;
using magcal::Vec3;

namespace {

using magcald::test::kHm;

}  // namespace

TEST(ServiceImport, AGoodCalibrationIsInForceStoredAndSurvivesARestart) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    const Config c = sweep_config(*rig, d / "state");
    const magcal::Calibration cal = plausible_calibration(kHm);
    {
        Service s(c, rig_options(*rig, false));
        s.start();
        ASSERT_EQ(status_code(s.import_calibration("s01", cal, "cal.json")), "ok");
        auto v = s.sensor("s01");
        // Known answer: exactly the numbers handed over.
        EXPECT_TRUE(v->calibrated);
        EXPECT_EQ(v->state, SensorState::ok);
        EXPECT_LT((v->bias_uT - cal.bias_uT).norm(), 1e-12);
        EXPECT_LT((v->correction - cal.correction).norm(), 1e-12);
        EXPECT_DOUBLE_EQ(v->sigma_uT, 0.39);
        EXPECT_EQ(v->verdict, magcal::Verdict::good);
        EXPECT_FALSE(s.sensor("s00")->calibrated);
        // A second import pushes the first into the history (rollback brings it back).
        magcal::Calibration cal2 = cal;
        cal2.bias_uT += Vec3(1, 0, 0);
        ASSERT_EQ(status_code(s.import_calibration("s01", cal2, "cal2.json")), "ok");
        EXPECT_NEAR(s.sensor("s01")->bias_uT.x(), cal.bias_uT.x() + 1, 1e-12);
        ASSERT_EQ(status_code(s.rollback_calibration("s01", 1)), "ok");
        EXPECT_NEAR(s.sensor("s01")->bias_uT.x(), cal.bias_uT.x(), 1e-12);
    }
    Store store(d / "state");
    auto f = store.load("s01");
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->current);
    EXPECT_EQ(f->current->provenance.origin, "import");
    EXPECT_EQ(f->current->provenance.import_source, "cal.json");
    EXPECT_EQ(f->current->provenance.samples, 0);
    ASSERT_EQ(f->history.size(), 1u);
    EXPECT_EQ(f->history[0].provenance.import_source, "cal2.json");

    Service again(c, rig_options(*rig, false));
    EXPECT_TRUE(again.start().empty());
    EXPECT_LT((again.sensor("s01")->bias_uT - cal.bias_uT).norm(), 1e-12);
}

// A calibration holds at the scale it was made at: after the gain of s01 changes in the config, its
// stored calibration is not used (start() says why, naming both settings) and s01 runs uncalibrated;
// s00, unchanged, keeps its own.
TEST(ServiceImport, AStoredCalibrationOfAnotherGainIsNotUsed) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    {
        Service s(c, rig_options(*rig, false));
        s.start();
        ASSERT_EQ(status_code(s.import_calibration("s00", plausible_calibration(kHm), "a.json")), "ok");
        ASSERT_EQ(status_code(s.import_calibration("s01", plausible_calibration(kHm), "b.json")), "ok");
    }
    c.sensors.at(1).gain = 3;
    Service again(c, rig_options(*rig, false));
    const auto problems = again.start();
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("s01: the stored calibration was made for hmc5843"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("gain 1, the config now says"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("gain 3"), std::string::npos) << problems[0];
    EXPECT_EQ(again.sensor("s01")->state, SensorState::uncalibrated);
    EXPECT_LT((again.sensor("s00")->bias_uT - plausible_calibration(kHm).bias_uT).norm(), 1e-12);
}

// Import and fit judge with one function and one set of limits (CalibratorOptions' defaults, the ones the
// sweep uses): the known answers sit just inside and just outside each limit, read from the options, not
// repeated here as numbers. A calibration's verdict and reasons on import are those of judge_calibration.
TEST(ServiceImport, ImportAndFitJudgeWithTheSameLimits) {
    const magcal::CalibratorOptions limits;
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig, false));
    s.start();
    auto verdict_of = [&](const magcal::Calibration& c) -> std::string {
        const magcal::Status st = s.import_calibration("s00", c, "", true);
        if (!st) return st.error().code;
        return std::string(magcal::to_string(s.sensor("s00")->verdict.value()));
    };
    magcal::Calibration near = plausible_calibration(kHm);
    near.field_norm_uT = (1 + 0.9 * limits.field_norm_tolerance) * kHm;
    EXPECT_EQ(verdict_of(near), "good");
    magcal::Calibration off = plausible_calibration(kHm);
    off.field_norm_uT = (1 + 1.1 * limits.field_norm_tolerance) * kHm;
    EXPECT_EQ(verdict_of(off), "poor");
    EXPECT_EQ(s.sensor("s00")->reasons, std::vector<std::string>{"field_norm_mismatch"});

    magcal::Calibration noisy = plausible_calibration(kHm);
    noisy.sigma_uT = 1.1 * limits.relative_noise_warn * kHm;
    EXPECT_EQ(verdict_of(noisy), "poor");
    EXPECT_EQ(s.sensor("s00")->reasons, std::vector<std::string>{"noise_too_high"});
    noisy.sigma_uT = 1.1 * limits.relative_noise_reject * kHm;
    EXPECT_EQ(verdict_of(noisy), "not_allowed");   // rejected, force or not

    // The chip's range at its gain (hmc5843, GN 1: 2047 counts of 1/1300 G = 157 µT): a bias that would
    // saturate an axis is rejected, one just inside is not.
    const double range = 2047.0 / 1300.0 * 100.0;
    magcal::Calibration inside = plausible_calibration(kHm);
    inside.correction = Mat3::Identity();
    inside.bias_uT = Vec3(0.95 * range - kHm, 0, 0);
    EXPECT_EQ(verdict_of(inside), "good");
    magcal::Calibration saturates = inside;
    saturates.bias_uT = Vec3(1.05 * range - kHm, 0, 0);
    const magcal::Status st = s.import_calibration("s00", saturates, "", true);
    EXPECT_EQ(status_code(st), "not_allowed");
    EXPECT_NE(st.error().message.find("implausible_bias"), std::string::npos);
    EXPECT_NE(st.error().message.find("saturates"), std::string::npos);   // the fit's own sentence

    // The same verdict as judge_calibration gives the numbers directly.
    magcal::CalibrationReport rep;
    rep.bias_uT = off.bias_uT;
    rep.distortion = off.distortion();
    rep.distortion_eigenvalues = Eigen::SelfAdjointEigenSolver<Mat3>(rep.distortion).eigenvalues();
    rep.field_norm_uT = off.field_norm_uT;
    rep.sigma_uT = off.sigma_uT;
    magcal::CalibratorOptions o;
    o.field_norm_uT = kHm;
    o.sensor_range_uT = range;
    magcal::judge_calibration(rep, o, off.field_norm_uT);
    magcal::set_verdict(rep);
    EXPECT_EQ(rep.verdict, magcal::Verdict::poor);
    EXPECT_EQ(rep.reason_codes(), std::vector<std::string>{"field_norm_mismatch"});
}

TEST(ServiceImport, TheAcceptRulesApply) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig, false));
    s.start();
    EXPECT_EQ(status_code(s.import_calibration("nope", plausible_calibration(kHm), "")), "unknown_sensor");

    magcal::Calibration nan = plausible_calibration(kHm);
    nan.bias_uT.y() = NAN;
    EXPECT_EQ(status_code(s.import_calibration("s00", nan, "")), "invalid_argument");
    magcal::Calibration asym = plausible_calibration(kHm);
    asym.correction(0, 1) = 0.3;
    EXPECT_EQ(status_code(s.import_calibration("s00", asym, "")), "invalid_argument");
    magcal::Calibration indefinite = plausible_calibration(kHm);
    indefinite.correction(2, 2) = -1.0;
    EXPECT_EQ(status_code(s.import_calibration("s00", indefinite, "")), "invalid_argument");

    // Rejected, even with force: A's eigenvalues 1/0.01 (nT given as µT), a bias of 20·Hm.
    magcal::Calibration scale = plausible_calibration(kHm);
    scale.correction = 0.01 * Mat3::Identity();
    EXPECT_EQ(status_code(s.import_calibration("s00", scale, "", true)), "not_allowed");
    EXPECT_NE(s.import_calibration("s00", scale, "").error().message.find("implausible_scale"), std::string::npos);
    magcal::Calibration far = plausible_calibration(kHm);
    far.bias_uT = Vec3(20 * kHm, 0, 0);
    EXPECT_EQ(status_code(s.import_calibration("s00", far, "", true)), "not_allowed");

    // Poor: Hm 10 % off the daemon's. Only with force, then stored as poor and forced.
    magcal::Calibration other_place = plausible_calibration(kHm);
    other_place.field_norm_uT = 1.1 * kHm;
    auto st = s.import_calibration("s00", other_place, "");
    EXPECT_EQ(status_code(st), "not_allowed");
    EXPECT_NE(st.error().message.find("field_norm_mismatch"), std::string::npos);
    EXPECT_FALSE(s.sensor("s00")->calibrated);
    EXPECT_EQ(status_code(s.import_calibration("s00", other_place, "", true)), "ok");
    EXPECT_EQ(s.sensor("s00")->verdict, magcal::Verdict::poor);
    EXPECT_EQ(s.sensor("s00")->reasons, std::vector<std::string>{"field_norm_mismatch"});

    // No field norm given: the daemon's Hm is used.
    magcal::Calibration no_hm = plausible_calibration(kHm);
    no_hm.field_norm_uT = 0;
    EXPECT_EQ(status_code(s.import_calibration("s01", no_hm, "")), "ok");

    // Not while a sweep collects this sensor.
    ASSERT_TRUE(s.start_calibration({"s01"}));
    EXPECT_EQ(status_code(s.import_calibration("s01", plausible_calibration(kHm), "")), "already_running");
    EXPECT_EQ(status_code(s.import_calibration("s00", plausible_calibration(kHm), "")), "ok");
}

namespace {

// HeadingAccuracy after the still rig's sensors have streamed for 25 batches with calibration `cals`
// (their truths, sigma as given) imported through Service::import_calibration; heading: Heading then.
double imported_accuracy(double sigma_uT, double& heading, double& smin, double& smax) {
    auto rig = EmulatedRig::paper_like(2, magcal::emu::Phase::Kind::still);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    EXPECT_TRUE(s.start().empty());
    smin = 1e9, smax = 0;
    for (std::size_t i = 0; i < 2; ++i) {
        const auto& t = rig->emulation.buses[0].sensors[i];
        magcal::Calibration cal;
        cal.correction = t.A.inverse();
        cal.correction = 0.5 * (cal.correction + cal.correction.transpose()).eval();
        cal.bias_uT = t.b_uT;
        cal.field_norm_uT = rig->emulation.field_ned_uT.norm();
        cal.sigma_uT = sigma_uT;
        EXPECT_EQ(status_code(s.import_calibration(t.name, cal, "truth.json", true)), "ok");
        const Vec3 sv = Eigen::JacobiSVD<Mat3>(cal.correction).singularValues();
        smin = std::min(smin, sv.minCoeff());
        smax = std::max(smax, sv.maxCoeff());
    }
    EXPECT_TRUE(s.claim_stream("c"));
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);   // safety net only
    int batches = 0;
    while (std::chrono::steady_clock::now() < end && batches < 25) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 50);
        batches += static_cast<int>(s.process().batches.size());
    }
    heading = s.manager().heading_deg;
    const double acc = s.manager().heading_accuracy_deg;
    s.stop();
    return acc;
}

}  // namespace

TEST(ServiceImport, HeadingAccuracyOfAnImportIsItsSampleNoiseOrUnknownWithoutSigma) {
    // Known answers, two still sensors, their true calibrations imported (no samples, no covariance):
    // with σ̂ = 0.05 µT the noise term alone, σ̂·‖P·u‖/(H√2) rad, between the correction's extreme singular
    // values times 0.05/(H√2) (H = |(N, E)| of the rig's field; 5 % margin); with σ̂ 0 ("unknown") the
    // heading is known and HeadingAccuracy NaN (before: exactly 0°, which passed any bridge limit).
    double heading = NAN, smin = 0, smax = 0;
    const double unknown = imported_accuracy(0.0, heading, smin, smax);
    EXPECT_TRUE(std::isfinite(heading));
    EXPECT_TRUE(std::isnan(unknown)) << unknown;
    const double known = imported_accuracy(0.05, heading, smin, smax);
    const Vec3 f = EmulatedRig::paper_like(1, magcal::emu::Phase::Kind::still)->emulation.field_ned_uT;
    const double base = 0.05 / std::hypot(f.x(), f.y()) / std::sqrt(2.0) * 180.0 / std::numbers::pi;
    std::printf("HeadingAccuracy %.4f° with σ̂ 0.05 µT (noise term bounds %.4f..%.4f°), NaN-check %f\n", known,
                smin * base, smax * base, unknown);
    EXPECT_TRUE(std::isfinite(heading));
    EXPECT_GT(known, 0.95 * smin * base);
    EXPECT_LT(known, 1.05 * smax * base);
}
