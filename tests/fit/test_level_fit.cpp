// Known answers for the level-turn calibration (mode `level`): a level turn recovers the horizontal hard
// and soft iron and, from the model's vertical field, b_z; a known tilt (SetAttitude) changes nothing;
// turns at several tilts determine the z row too; a previous sphere calibration keeps its z terms; a
// tumbling sweep or a half turn is refused with a reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fit/heading_coverage.hpp"
#include "fit/level_fit.hpp"
#include "fit_test_support.hpp"
#include "level_test_support.hpp"

namespace magcal {
namespace {

LevelFitOptions model_options() {
    LevelFitOptions o;
    o.field_norm_uT = test::kLevelHm;
    o.inclination_deg = test::kLevelIncl;
    return o;
}

bool has(const std::vector<std::string>& v, const char* s) { return std::find(v.begin(), v.end(), s) != v.end(); }

// Largest level heading error of the calibrated truth field over a full circle (degrees).
double max_heading_error(const CalibrationReport& rep, const Mat3& a, const Vec3& b, const Vec3& grav) {
    const Mat3 l = level_rotation_of(grav);
    double worst = 0;
    for (int d = 0; d < 360; d += 5) {
        const Vec3 raw = a * (l.transpose() * test::level_field(d)) + b;
        const Vec3 h = l * (rep.correction * (raw - rep.bias_uT));
        double e = std::atan2(-h.y(), h.x()) * 180 / M_PI - d;
        e = std::remainder(e, 360.0);
        worst = std::max(worst, std::abs(e));
    }
    return worst;
}

TEST(LevelFit, TwoLevelTurnsRecoverHorizontalIronAndBz) {
    // Two level turns, 1440 samples, σ = 0.2 µT. Known answer: b within 0.1 µT (b_z from Z = Hm sin I),
    // heading error ≤ 0.1° everywhere, good, determined = bx, by, bz, a_xx, a_xy, a_yy; the turn is level.
    std::mt19937_64 rng(1);
    test::Turn t;
    test::add_turns(t, rng, test::level_truth_A(), test::level_truth_b(), 0.2, 2.0);
    const auto r = fit_level(t.raw, {}, model_options());
    EXPECT_EQ(r.report.verdict, Verdict::good) << ::testing::PrintToString(r.report.reason_codes());
    EXPECT_LT((r.report.bias_uT - test::level_truth_b()).norm(), 0.1);
    EXPECT_LT(max_heading_error(r.report, test::level_truth_A(), test::level_truth_b(), Vec3::UnitZ()), 0.1);
    EXPECT_LT(test::rel_frobenius(r.report.distortion, test::level_truth_A()), 0.003);
    EXPECT_NEAR(r.report.sigma_uT, 0.2, 0.02);
    for (const char* p : {"bx", "by", "bz", "a_xx", "a_xy", "a_yy"}) EXPECT_TRUE(has(r.determined, p)) << p;
    EXPECT_TRUE(has(r.assumed, "a_zz"));
    EXPECT_EQ(r.tilt_source, "assumed_level");
    EXPECT_TRUE(r.report.has_reason("level_assumed"));
    EXPECT_LT(r.tilt_variation_deg, 1.0);
    EXPECT_GE(r.heading_turned_deg, 700.0);
    EXPECT_LE(r.heading_max_gap_deg, 2.0);
}

TEST(LevelFit, KnownRollGivesTheSameResult) {
    // A fixed 3° roll given as gravity: known answer tilt-compensated heading error ≤ 0.1° as level,
    // tilt_source "given"; b within 0.25 µT (the level frame's block-diagonal A differs from the sensor
    // frame's by tilt·(a − 1) cross terms: 0.05·0.08·Z ≈ 0.2 µT on b).
    std::mt19937_64 rng(2);
    test::Turn t;
    test::add_turns(t, rng, test::level_truth_A(), test::level_truth_b(), 0.2, 2.0, 3.0, 0.0);
    auto o = model_options();
    o.gravity_given = true;
    const auto r = fit_level(t.raw, t.gravity, o);
    EXPECT_EQ(r.report.verdict, Verdict::good) << ::testing::PrintToString(r.report.reason_codes());
    EXPECT_EQ(r.tilt_source, "given");
    EXPECT_LT((r.report.bias_uT - test::level_truth_b()).norm(), 0.25);
    EXPECT_LT(max_heading_error(r.report, test::level_truth_A(), test::level_truth_b(), t.gravity[0]), 0.1);
}

TEST(LevelFit, SeveralTiltsDetermineTheZRow) {
    // Turns level, at 10° roll and at 10° pitch (gravity given), truth with a_xz = 0.03, a_yz = −0.02,
    // a_zz = 1.04. Known answer: those three within 0.01, b within 0.4 µT (the horizontal block is fitted
    // in per-sample levelled frames: tilt·(a − 1)·Z ≈ 0.3 µT), all nine parameters determined.
    Mat3 a = test::level_truth_A();
    a(0, 2) = a(2, 0) = 0.03;
    a(1, 2) = a(2, 1) = -0.02;
    a(2, 2) = 1.04;
    std::mt19937_64 rng(3);
    test::Turn t;
    test::add_turns(t, rng, a, test::level_truth_b(), 0.2, 1.0, 0, 0);
    test::add_turns(t, rng, a, test::level_truth_b(), 0.2, 1.0, 10, 0);
    test::add_turns(t, rng, a, test::level_truth_b(), 0.2, 1.0, 0, 10);
    auto o = model_options();
    o.gravity_given = true;
    const auto r = fit_level(t.raw, t.gravity, o);
    EXPECT_EQ(r.tilt_groups, 3);
    for (const char* p : {"bz", "a_xz", "a_yz", "a_zz"}) EXPECT_TRUE(has(r.determined, p)) << p;
    EXPECT_NEAR(r.report.distortion(0, 2), 0.03, 0.01);
    EXPECT_NEAR(r.report.distortion(1, 2), -0.02, 0.01);
    EXPECT_NEAR(r.report.distortion(2, 2), 1.04, 0.01);
    EXPECT_LT((r.report.bias_uT - test::level_truth_b()).norm(), 0.4);
}

TEST(LevelFit, PreviousSphereKeepsItsZTerms) {
    // Truth with z cross terms; the previous (sphere) calibration is the truth's z row with an older
    // horizontal part. Known answer: the result's z row and b_z equal the previous one's exactly, the
    // horizontal bias is b_xy (not the turn's centre b_xy + a_xz·Z), kept = bz, a_xz, a_yz, a_zz.
    Mat3 a = test::level_truth_A();
    a(0, 2) = a(2, 0) = 0.04;
    a(1, 2) = a(2, 1) = -0.03;
    a(2, 2) = 1.02;
    Mat3 old = a;
    old(0, 0) = 1.0;
    old(1, 1) = 1.0;
    Calibration prev;
    prev.correction = old.inverse();
    prev.bias_uT = test::level_truth_b() + Vec3(3, -2, 0);
    prev.field_norm_uT = test::kLevelHm;
    std::mt19937_64 rng(4);
    test::Turn t;
    test::add_turns(t, rng, a, test::level_truth_b(), 0.2, 2.0);
    auto o = model_options();
    o.previous = prev;
    const auto r = fit_level(t.raw, {}, o);
    EXPECT_EQ(r.report.verdict, Verdict::good) << ::testing::PrintToString(r.report.reason_codes());
    for (const char* p : {"bz", "a_xz", "a_yz", "a_zz"}) EXPECT_TRUE(has(r.kept, p)) << p;
    EXPECT_FALSE(has(r.determined, "bz"));
    EXPECT_NEAR(r.report.bias_uT.z(), prev.bias_uT.z(), 1e-9);
    EXPECT_NEAR(r.report.distortion(2, 2), 1.02, 1e-9);
    EXPECT_NEAR(r.report.distortion(0, 2), 0.04, 1e-9);
    EXPECT_LT((r.report.bias_uT - test::level_truth_b()).norm(), 0.1);
    EXPECT_NEAR(r.report.distortion(0, 0), 1.08, 0.005);
}

TEST(LevelFit, TumblingSweepIsRefusedWithTiltUnknown) {
    // A full-sphere sweep submitted as level: known answer rejected, reason tilt_unknown (tilt ≫ 5°).
    std::mt19937_64 rng(6);
    const auto x = test::synth(rng, 1500, 0.2, test::table3_A(), test::table3_b(), test::kLevelHm);
    const auto r = fit_level(x, {}, model_options());
    EXPECT_EQ(r.report.verdict, Verdict::rejected);
    EXPECT_TRUE(r.report.has_reason("tilt_unknown")) << ::testing::PrintToString(r.report.reason_codes());
    EXPECT_GT(r.tilt_variation_deg, 20.0);
}

TEST(LevelFit, WobbleOverFiveDegreesWithoutAttitudeIsTiltUnknown) {
    // Roll varying ±8° around the turn, no gravity given: known answer tilt_unknown; ±2°: accepted.
    for (double amp : {8.0, 2.0}) {
        std::mt19937_64 rng(7);
        test::Turn t;
        for (int k = 0; k < 4; ++k) test::add_turns(t, rng, test::level_truth_A(), test::level_truth_b(), 0.2, 0.125,
                                                    (k % 2 ? amp : -amp), 0.0, 0.5, 45.0 * k);
        for (int k = 4; k < 8; ++k) test::add_turns(t, rng, test::level_truth_A(), test::level_truth_b(), 0.2, 0.125,
                                                    (k % 2 ? amp : -amp), 0.0, 0.5, 45.0 * k);
        const auto r = fit_level(t.raw, {}, model_options());
        EXPECT_EQ(r.report.has_reason("tilt_unknown"), amp > 5.0) << amp << " " << r.tilt_variation_deg;
    }
}

TEST(LevelFit, HalfTurnIsPoorCoverage) {
    // 180° of heading: known answer rejected with poor_coverage (a 180° gap).
    std::mt19937_64 rng(8);
    test::Turn t;
    test::add_turns(t, rng, test::level_truth_A(), test::level_truth_b(), 0.2, 0.5);
    const auto r = fit_level(t.raw, {}, model_options());
    EXPECT_EQ(r.report.verdict, Verdict::rejected);
    EXPECT_TRUE(r.report.has_reason("poor_coverage"));
}

TEST(HeadingCoverage, FullTurnCoveredPartialNot) {
    // Known answers: 360° in 1° steps → covered, gap 1°; 300° → not covered, gap 61°, turned 299°.
    HeadingCoverage full, part;
    for (int d = 0; d <= 360; ++d) full.add(d);
    for (int d = 0; d < 300; ++d) part.add(d + 0.5);
    EXPECT_TRUE(full.covered());
    EXPECT_LE(full.max_gap_deg(), 1.0);
    EXPECT_FALSE(part.covered());
    EXPECT_NEAR(part.max_gap_deg(), 61.0, 1e-9);
    EXPECT_NEAR(part.turned_deg(), 299.0, 1e-9);
}

TEST(HeadingCoverage, JitterAndSwingsAreNotATurn) {
    // Known answers: a 330° turn whose headings jitter (each sample 1.75° on, the next 0.75° back) has
    // turned 328.25° net (first heading 1.5°, last 329.75°), not the 823.25° that the sum of |steps|
    // gives, and is not covered; a swing 0 → 180° → 0 (a boat going to and fro) has turned 0° net; the same turn the other
    // way (clockwise, decreasing headings) counts the same as counterclockwise.
    HeadingCoverage jitter, swing, cw;
    for (int d = 0; d < 330; ++d) {
        jitter.add(d + 1.5);
        jitter.add(d + 0.75);
    }
    EXPECT_NEAR(jitter.turned_deg(), 328.25, 1e-9);
    EXPECT_FALSE(jitter.covered());
    for (int d = 0; d <= 180; ++d) swing.add(d);
    for (int d = 180; d >= 0; --d) swing.add(d);
    EXPECT_NEAR(swing.turned_deg(), 0.0, 1e-9);
    EXPECT_FALSE(swing.covered());
    for (int d = 0; d <= 360; ++d) cw.add(-d);
    EXPECT_NEAR(cw.turned_deg(), 360.0, 1e-9);
    EXPECT_TRUE(cw.covered());
}

}  // namespace
}  // namespace magcal
