// The calibration session's modes for platforms that cannot tumble, on simulated samples (emulation, known
// truth): mode level ends by itself after a full turn and gives headings within 0.5°; after a sphere
// calibration it keeps the sphere's z terms; a tumbling sweep in mode level is refused with tilt_unknown;
// mode heading with 4 holds gives the bias within 0.5 µT; NextHeading is refused outside mode heading
// and while the platform moves.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>

#include "core/calibration_session.hpp"
#include "core/store.hpp"
#include "emulation/simulator.hpp"
#include "sample_period.hpp"

using namespace magcald;
using magcal::Mat3;
using magcal::Vec3;

namespace {

using magcald::test::kPeriod;
const Vec3 kField(16.5, 4.0, 52.9);

SweepOptions mode_options(CalibrationMode mode) {
    SweepOptions o;
    o.field_norm_uT = kField.norm();
    o.field_norm_source = magcal::FieldNormSource::model;
    o.thresholds.timeout_s = 200;
    o.mode = mode;
    o.inclination_deg = std::atan2(kField.z(), kField.head<2>().norm()) * 180 / M_PI;
    o.declination_deg = std::atan2(kField.y(), kField.x()) * 180 / M_PI;
    return o;
}

magcal::emu::SimOptions sim(magcal::emu::Orientations o, int n, double rate_dps) {
    magcal::emu::SimOptions s;
    s.samples = n;
    s.rate_hz = 50;
    s.seed = 5;
    s.orientations = o;
    s.rate_dps = rate_dps;
    s.counts_per_gauss = 1300;
    return s;
}

std::size_t feed(CalibrationSession& s, const std::vector<magcal::emu::SimSample>& samples) {
    std::size_t k = 0;
    for (; k < samples.size() && s.state() == SweepState::collecting; ++k) {
        if (!samples[k].overflow) s.add(0, static_cast<std::int64_t>(k) * kPeriod, samples[k].raw_uT);
        if (k % 25 == 0) s.tick(static_cast<std::int64_t>(k) * kPeriod);
    }
    return k;
}

double level_heading(const Vec3& h) { return std::atan2(-h.y(), h.x()) * 180 / M_PI; }

// Largest heading error of the result over the samples (true field in the sensor frame known).
double max_heading_error(const magcal::Calibration& c, const std::vector<magcal::emu::SimSample>& samples) {
    double worst = 0;
    for (std::size_t k = 0; k < samples.size(); k += 10)
        worst = std::max(worst, std::abs(std::remainder(level_heading(c.apply(samples[k].raw_uT)) - level_heading(samples[k].true_sensor_uT), 360.0)));
    return worst;
}

bool has(const std::vector<std::string>& v, const char* s) { return std::find(v.begin(), v.end(), s) != v.end(); }
bool has(const std::vector<ReasonCode>& v, const char* s) { return std::find(v.begin(), v.end(), std::string_view(s)) != v.end(); }

}  // namespace

TEST(CalibrationModes, LevelEndsAfterAFullTurnWithHeadingsWithinHalfADegree) {
    // Level turns at 10 °/s of the paper's screw configuration. Known answers: the session ends by itself
    // (a full turn, min_samples) within two turns; result mode level, bx..a_yy and bz determined; the
    // truth's noise-free field read through the result within 0.5° at every heading (a single noisy
    // sample, σ = 0.39 µT on H ≈ 17 µT, scatters by ~1.3°, so the per-sample bound is loose).
    const auto truth = magcal::emu::paper_screw();
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::yaw_only, 3600, 10), truth);
    CalibrationSession s({{"s00"}}, mode_options(CalibrationMode::level), 0);
    const std::size_t fed = feed(s, samples);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    EXPECT_LT(fed, 3600u);
    const SweepResult& r = s.results()[0];
    EXPECT_EQ(r.mode, CalibrationMode::level);
    EXPECT_NE(r.verdict, magcal::Verdict::rejected) << ::testing::PrintToString(r.reasons);
    for (const char* p : {"bx", "by", "bz", "a_xx", "a_xy", "a_yy"}) EXPECT_TRUE(has(r.determined, p)) << p;
    ASSERT_TRUE(r.deviation.has_value());
    EXPECT_GT(r.deviation->max_before_deg, 10.0);   // the raw compass is far off
    // Noise-free check of the fit: the truth model's field through the calibration, against what a perfect
    // calibration gives, sqrtm((AAᵀ)⁻¹)·(raw − b): the screw's A holds a 1.1° rotation, a mounting
    // misalignment no field-only calibration sees.
    Eigen::SelfAdjointEigenSolver<Mat3> es((truth.A * truth.A.transpose()).inverse());
    const Mat3 perfect = es.operatorSqrt();
    double worst = 0;
    for (int d = 0; d < 360; d += 5) {
        const double p = d * M_PI / 180;
        const Mat3 rz = Eigen::AngleAxisd(p, Vec3::UnitZ()).toRotationMatrix();
        const Vec3 h = rz.transpose() * kField;
        const Vec3 raw = truth.A * h + truth.b_uT;
        worst = std::max(worst, std::abs(std::remainder(level_heading(r.calibration.apply(raw)) -
                                                             level_heading(perfect * (raw - truth.b_uT)), 360.0)));
    }
    EXPECT_LT(worst, 0.5);
    EXPECT_LT(max_heading_error(r.calibration, samples), 8.0);   // single noisy samples: a loose sanity bound
}

TEST(CalibrationModes, LevelAfterSphereKeepsTheSpheresZTerms) {
    // Known answer: with the truth as the previous sphere calibration, the level result's z row of A and
    // b_z are the sphere's exactly, and b_xy (no longer confused with a_xz·Z) is within 0.3 µT of the truth.
    const auto truth = magcal::emu::paper_screw();
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::yaw_only, 3600, 10), truth);
    SweepSensor sensor{"s00"};
    magcal::Calibration sphere;
    Eigen::SelfAdjointEigenSolver<Mat3> es((truth.A * truth.A.transpose()).inverse());
    sphere.correction = es.operatorSqrt();
    sphere.bias_uT = truth.b_uT;
    sphere.field_norm_uT = kField.norm();
    sensor.previous_sphere = sphere;
    sensor.current = sphere;
    CalibrationSession s({sensor}, mode_options(CalibrationMode::level), 0);
    feed(s, samples);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    const SweepResult& r = s.results()[0];
    // The z terms are not the turn's: not determined, and named as kept in kept_sphere_terms's sentence.
    const auto kept = std::find(r.reasons.begin(), r.reasons.end(), SweepReason::kept_sphere_terms);
    ASSERT_NE(kept, r.reasons.end());
    const std::string& why = r.explanations[std::size_t(kept - r.reasons.begin())];
    for (const char* p : {"bz", "a_xz", "a_yz", "a_zz"}) {
        EXPECT_FALSE(has(r.determined, p)) << p;
        EXPECT_NE(why.find(p), std::string::npos) << p << ": " << why;
    }
    const Mat3 a = r.calibration.distortion(), a0 = sphere.distortion();
    EXPECT_LT((a.row(2) - a0.row(2)).norm(), 1e-9);
    EXPECT_NEAR(r.calibration.bias_uT.z(), sphere.bias_uT.z(), 1e-9);
    EXPECT_LT((r.calibration.bias_uT - truth.b_uT).head<2>().norm(), 0.3);
}

TEST(CalibrationModes, TumblingSweepInLevelModeIsRefusedWithTiltUnknown) {
    const auto truth = magcal::emu::paper_void();
    const auto samples = magcal::emu::simulate(sim(magcal::emu::Orientations::smooth, 10000, 90), truth);
    auto o = mode_options(CalibrationMode::level);
    o.thresholds.timeout_s = 100;
    CalibrationSession s({{"s00"}}, o, 0);
    feed(s, samples);
    ASSERT_NE(s.state(), SweepState::collecting);
    ASSERT_EQ(s.results().size(), 1u);
    EXPECT_EQ(s.results()[0].verdict, magcal::Verdict::rejected);
    EXPECT_TRUE(has(s.results()[0].reasons, "tilt_unknown")) << ::testing::PrintToString(s.results()[0].reasons);
}

TEST(CalibrationModes, HeadingModeFourHoldsBiasWithinHalfMicroTesla) {
    // Holds at 000°, 090°, 180°, 270° (true headings; the declination of the field is known), 64 samples
    // each, σ = 0.39 µT; truth: horizontal soft iron and a hard iron (z terms as the mode assumes).
    Mat3 a;
    a << 1.06, 0.04, 0, 0.04, 0.95, 0, 0, 0, 1;
    const Vec3 b(9.0, -14.0, 6.0);
    std::mt19937_64 rng(9);
    std::normal_distribution<double> g(0, 0.39);
    CalibrationSession s({{"s00"}}, mode_options(CalibrationMode::heading), 0);
    EXPECT_EQ(s.next_heading(0).error().code, "not_allowed");   // nothing held yet
    std::int64_t t = 0;
    for (double psi : {0.0, 90.0, 180.0, 270.0}) {
        const Mat3 rz = Eigen::AngleAxisd(psi * M_PI / 180, Vec3::UnitZ()).toRotationMatrix();
        for (int k = 0; k < 64; ++k) s.add(0, t += kPeriod, a * (rz.transpose() * kField) + b + Vec3(g(rng), g(rng), g(rng)));
        ASSERT_TRUE(s.next_heading(psi));
    }
    EXPECT_EQ(s.headings_done(), (std::vector<double>{0, 90, 180, 270}));
    s.finish();
    ASSERT_EQ(s.state(), SweepState::fitted) << s.failure_reason();
    const SweepResult& r = s.results()[0];
    EXPECT_EQ(r.mode, CalibrationMode::heading);
    EXPECT_LT((r.calibration.bias_uT - b).norm(), 0.5);
    EXPECT_TRUE(has(r.determined, "a_xy"));
    ASSERT_TRUE(r.deviation.has_value());
    EXPECT_LT(r.deviation->max_after_deg, 0.5);
}

TEST(CalibrationModes, NextHeadingOnlyInHeadingModeAndOnlyWhenStill) {
    CalibrationSession level({{"s00"}}, mode_options(CalibrationMode::level), 0);
    EXPECT_EQ(level.next_heading(90).error().code, "not_allowed");
    CalibrationSession s({{"s00"}}, mode_options(CalibrationMode::heading), 0);
    std::int64_t t = 0;
    for (int k = 0; k < 64; ++k) {   // turning 2° per sample: not a hold
        const Mat3 rz = Eigen::AngleAxisd(k * 2 * M_PI / 180, Vec3::UnitZ()).toRotationMatrix();
        s.add(0, t += kPeriod, rz.transpose() * kField);
    }
    auto st = s.next_heading(90);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, "not_allowed");
    EXPECT_NE(st.error().message.find("not still"), std::string::npos);
}

TEST(CalibrationModes, StoredModeDeterminedAndDeviationSurviveTheFile) {
    // Known answer: a level record's mode, determined list and deviation card come back from the file;
    // a file without the keys reads as mode sphere.
    SensorFile f;
    f.sensor = "s00";
    CalibrationRecord rec;
    rec.calibration.field_norm_uT = 50;
    rec.provenance.verdict = magcal::Verdict::good;
    rec.provenance.mode = CalibrationMode::level;
    rec.provenance.determined = {"bx", "by", "a_xx"};
    rec.provenance.deviation.before = {{0, 1.5}, {15, -2.25}};
    rec.provenance.deviation.before_coefficients = {0.1, 0.2, 0.3, 0.4, 0.5};
    f.current = rec;
    auto back = parse_calibration_file(serialize_calibration_file(f));
    ASSERT_TRUE(back) << back.error().message;
    const Provenance& p = back->current->provenance;
    EXPECT_EQ(p.mode, CalibrationMode::level);
    EXPECT_EQ(p.determined, rec.provenance.determined);
    EXPECT_EQ(p.deviation.before, rec.provenance.deviation.before);
    EXPECT_EQ(p.deviation.before_coefficients, rec.provenance.deviation.before_coefficients);
    EXPECT_TRUE(p.deviation.after.empty());
    rec.provenance.mode = CalibrationMode::sphere;
    rec.provenance.determined.clear();
    rec.provenance.deviation = DeviationCard{};
    f.current = rec;
    std::string text = serialize_calibration_file(f);
    const auto at = text.find("\"mode\"");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 6, "\"mood\"");   // an older file: no mode key (an unknown key is ignored)
    auto old = parse_calibration_file(text);
    ASSERT_TRUE(old) << old.error().message;
    EXPECT_EQ(old->current->provenance.mode, CalibrationMode::sphere);
}
