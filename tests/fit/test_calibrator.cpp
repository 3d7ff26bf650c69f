// Known answers for the high-level calibrator: clean data → good with no warning; degenerate input
// (5 samples, identical rows, NaN/inf rows, a flat yaw-only circle, wrong units, nothing at all) →
// a clear verdict with the right reason, never a crash or a silent number; spikes are removed; the
// Cramér–Rao bound reproduces uncertainty.md §1's closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fit/calibrator.hpp"
#include "fit/uncertainty.hpp"
#include "fit_test_support.hpp"
#include "model/error_model.hpp"

namespace magcal {
namespace {

CalibratorOptions with_hm(double hm = test::kHm) {
    CalibratorOptions o;
    o.field_norm_uT = hm;
    return o;
}

TEST(Calibrator, CleanFullSphereIsGood) {
    // Known answer: N = 2000, σ = 0.39 µT, full sphere → good, no warnings, b within 0.1 µT,
    // correction within 0.3% of P⁻¹, residual RMS ≈ σ, Cramér–Rao bound of b ≈ 3σ/√N ≈ 0.026 µT.
    std::mt19937_64 rng(21);
    const auto x = test::synth(rng, 2000, 0.39);
    const auto rep = calibrate(x, with_hm());
    EXPECT_EQ(rep.verdict, Verdict::good) << ::testing::PrintToString(rep.reason_codes());
    EXPECT_TRUE(rep.reasons.empty()) << ::testing::PrintToString(rep.reason_codes());
    EXPECT_EQ(rep.samples, 2000);
    EXPECT_EQ(rep.used_samples, 2000);
    EXPECT_EQ(rep.outliers_removed, 0);
    EXPECT_EQ(rep.field_norm_source, FieldNormSource::given);
    EXPECT_LT((rep.bias_uT - test::table3_b()).norm(), 0.1);
    EXPECT_LT(test::rel_frobenius(rep.correction, test::table3_P_inverse()), 0.003);
    EXPECT_NEAR(rep.sigma_uT, 0.39, 0.02);
    EXPECT_NEAR(rep.residual_rms_uT, 0.39, 0.03);
    EXPECT_GT(rep.raw_residual_rms_uT, 20.0);  // the bias alone moves |raw| by tens of µT
    EXPECT_DOUBLE_EQ(rep.coverage, 1.0);
    EXPECT_NEAR(rep.bias_rms_bound_uT, 3 * 0.39 / std::sqrt(2000.0), 0.004);
    EXPECT_GT(rep.conditioning, 1e-2);
    // The Calibration type carries the same numbers.
    const Calibration cal = rep.calibration();
    EXPECT_NEAR(cal.apply(x[0]).norm(), test::kHm, 2.0);
}

TEST(Calibrator, FiveSamplesAreRejected) {
    std::mt19937_64 rng(22);
    const auto x = test::synth(rng, 5, 0.39);
    const auto rep = calibrate(x, with_hm());
    EXPECT_EQ(rep.verdict, Verdict::rejected);
    EXPECT_TRUE(rep.has_reason("too_few_samples"));
    EXPECT_FALSE(rep.fitted);
    EXPECT_TRUE(std::isnan(rep.bias_uT.x()));  // no silent number
    EXPECT_TRUE(std::isnan(rep.sigma_uT));
}

TEST(Calibrator, FiftySamplesFitButAreRejectedAsTooFew) {
    std::mt19937_64 rng(23);
    const auto rep = calibrate(test::synth(rng, 50, 0.39), with_hm());
    EXPECT_TRUE(rep.fitted);
    EXPECT_EQ(rep.verdict, Verdict::rejected);
    EXPECT_TRUE(rep.has_reason("too_few_samples"));
}

TEST(Calibrator, IdenticalRowsAreDegenerate) {
    const std::vector<Vec3> x(1000, Vec3(12.5, -3.0, 40.0));
    const auto rep = calibrate(x, with_hm());
    EXPECT_EQ(rep.verdict, Verdict::rejected);
    EXPECT_TRUE(rep.has_reason("degenerate_samples"));
    EXPECT_FALSE(rep.fitted);
}

TEST(Calibrator, NonFiniteRowsAreIgnoredAndReported) {
    std::mt19937_64 rng(24);
    auto x = test::synth(rng, 1000, 0.39);
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    x[3].x() = nan;
    x[10].y() = inf;
    x[500].z() = -inf;
    const auto rep = calibrate(x, with_hm());
    EXPECT_EQ(rep.samples, 1000);
    EXPECT_EQ(rep.invalid_samples, 3);
    EXPECT_EQ(rep.used_samples, 997);
    EXPECT_TRUE(rep.has_reason("invalid_samples"));
    EXPECT_EQ(rep.verdict, Verdict::good);  // informational only
    EXPECT_LT((rep.bias_uT - test::table3_b()).norm(), 0.1);
    // Only NaN rows, or nothing at all: rejected, no crash.
    const std::vector<Vec3> all_nan(20, Vec3::Constant(nan));
    EXPECT_EQ(calibrate(all_nan, with_hm()).verdict, Verdict::rejected);
    EXPECT_EQ(calibrate(std::span<const Vec3>{}, with_hm()).verdict, Verdict::rejected);
    // Finite but absurd values (1e200 µT): the sums overflow → rejected with invalid_samples, no throw.
    std::vector<Vec3> huge = x;
    for (auto& p : huge) p *= 1e200;
    const auto h = calibrate(huge, with_hm());
    EXPECT_EQ(h.verdict, Verdict::rejected);
    EXPECT_TRUE(h.has_reason("invalid_samples"));
    for (auto& p : huge) p = p.cwiseMax(-1e160).cwiseMin(1e160);  // sums of squares overflow, the mean does not
    EXPECT_EQ(calibrate(huge, with_hm()).verdict, Verdict::rejected);
}

TEST(Calibrator, FlatYawOnlyCircleIsRejected) {
    // Known answer: directions on one horizontal circle cannot determine an ellipsoid; every method
    // must reject it (ill_conditioned, not_an_ellipsoid, degenerate_samples or poor_coverage).
    std::mt19937_64 rng(25);
    std::normal_distribution<double> g;
    std::vector<Vec3> x;
    for (int i = 0; i < 1000; ++i) {
        const double a = 2 * M_PI * i / 1000.0;
        const Vec3 d(std::cos(a) * 0.3, std::sin(a) * 0.3, 0.954);  // a cone at ~72° dip: a flat circle
        x.push_back(test::kHm * test::table3_A() * d + test::table3_b() + 0.39 * Vec3(g(rng), g(rng), g(rng)));
    }
    for (FitMethod m : {FitMethod::als, FitMethod::ols, FitMethod::sphere}) {
        CalibratorOptions o = with_hm();
        o.method = m;
        const auto rep = calibrate(x, o);
        EXPECT_EQ(rep.verdict, Verdict::rejected) << to_string(m);
        EXPECT_TRUE(rep.has_reason("poor_coverage")) << to_string(m);
        EXPECT_TRUE(rep.has_reason("ill_conditioned") || rep.has_reason("not_an_ellipsoid") ||
                    rep.has_reason("degenerate_samples"))
            << to_string(m) << ::testing::PrintToString(rep.reason_codes());
        for (const auto& r : rep.reasons) EXPECT_FALSE(r.sentence.empty());
    }
}

TEST(Calibrator, WrongUnitsAreAnImplausibleScale) {
    // Known answer: samples in Gauss (÷100) with Hm = 56 µT give A eigenvalues ≈ 0.01 → implausible_scale.
    std::mt19937_64 rng(26);
    auto x = test::synth(rng, 1000, 0.39);
    for (auto& p : x) p /= 100.0;
    const auto rep = calibrate(x, with_hm());
    EXPECT_EQ(rep.verdict, Verdict::rejected);
    EXPECT_TRUE(rep.has_reason("implausible_scale"));
}

TEST(Calibrator, BiasBeyondTheSensorRangeIsImplausible) {
    std::mt19937_64 rng(27);
    const auto x = test::synth(rng, 1000, 0.39);  // ‖b‖ = 52.6 µT
    CalibratorOptions o = with_hm();
    o.sensor_range_uT = 40.0;
    const auto rep = calibrate(x, o);
    EXPECT_EQ(rep.verdict, Verdict::rejected);
    EXPECT_TRUE(rep.has_reason("implausible_bias"));
}

TEST(Calibrator, SpikesAreRemovedAndTheFitRecovers) {
    // Known answer: 1000 clean samples + 10 spikes 30 µT off the ellipsoid → exactly those 10 removed,
    // b within 0.1 µT, σ̂ back near 0.39 µT (the first fit's σ̂ is inflated by the spikes).
    std::mt19937_64 rng(28);
    auto x = test::synth(rng, 1000, 0.39);
    for (int i = 0; i < 10; ++i) x.push_back(x[i * 37] + Vec3(30.0, -20.0, 10.0));
    const auto rep = calibrate(x, with_hm());
    EXPECT_EQ(rep.outliers_removed, 10);
    EXPECT_EQ(rep.used_samples, 1000);
    EXPECT_TRUE(rep.has_reason("outliers_removed"));
    EXPECT_EQ(rep.verdict, Verdict::good);  // 1% removed: informational
    EXPECT_LT((rep.bias_uT - test::table3_b()).norm(), 0.1);
    EXPECT_NEAR(rep.sigma_uT, 0.39, 0.03);
}

TEST(Calibrator, ASweepOfRecommendedSamplesWithOneSpikeIsNotTooFew) {
    // Known answer: recommended_samples (300) samples, one of them a spike the refit removes → 299 fitted,
    // yet the sweep collected its 300: no too_few_samples warning, so the verdict stays good (a daemon
    // sweep ends at exactly its sample count; the VM test saw such a sweep judged poor).
    std::mt19937_64 rng(29);
    const CalibratorOptions o = with_hm();
    auto x = test::synth(rng, o.recommended_samples - 1, 0.39);
    x.push_back(x[7] + Vec3(30.0, -20.0, 10.0));
    const auto rep = calibrate(x, o);
    EXPECT_EQ(rep.outliers_removed, 1);
    EXPECT_EQ(rep.used_samples, o.recommended_samples - 1);
    EXPECT_FALSE(rep.has_reason("too_few_samples"));
    EXPECT_EQ(rep.verdict, Verdict::good);
}

TEST(Calibrator, NoiseFreeDataLosesNoSamples) {
    // Known answer: σ = 0 → σ̂ = 0, nothing removed as an outlier, truth recovered to 1e-6.
    std::mt19937_64 rng(29);
    const auto rep = calibrate(test::synth(rng, 500, 0.0), with_hm());
    EXPECT_EQ(rep.outliers_removed, 0);
    EXPECT_LT(rep.sigma_uT, 1e-6);
    EXPECT_LT((rep.bias_uT - test::table3_b()).norm(), 1e-6);
}

TEST(Calibrator, EstimatedFieldNormIsTheGeometricMeanRadius) {
    // Known answer: det A = 1.047258334 (als.md §8.1) → geometric mean radius Hm·det(A)^(1/3) = 56.867 µT.
    std::mt19937_64 rng(30);
    const auto rep = calibrate(test::synth(rng, 3000, 0.39), CalibratorOptions{});
    EXPECT_EQ(rep.field_norm_source, FieldNormSource::estimated);
    EXPECT_NEAR(rep.field_norm_uT, 56.0 * std::cbrt(1.047258334), 0.05);
    EXPECT_NEAR(rep.correction.determinant(), 1.0, 1e-9);
}

TEST(Calibrator, ModelSourceIsReportedAsGiven) {
    std::mt19937_64 rng(31);
    CalibratorOptions o = with_hm();
    o.field_norm_source = magcal::FieldNormSource::model;
    EXPECT_EQ(calibrate(test::synth(rng, 500, 0.39), o).field_norm_source, FieldNormSource::model);
}

TEST(Calibrator, HemisphereIsPoorAndNamesTheMissingSide) {
    // Known answer: a hemisphere (coverage ≈ 0.5) is usable but poor, and "upside down" is missing.
    std::mt19937_64 rng(32);
    const auto rep = calibrate(test::synth(rng, 2000, 0.39, test::table3_A(), test::table3_b(), test::kHm,
                                           test::Region::cap, 90.0), with_hm());
    EXPECT_EQ(rep.verdict, Verdict::poor) << ::testing::PrintToString(rep.reason_codes());
    EXPECT_TRUE(rep.has_reason("poor_coverage"));
    ASSERT_FALSE(rep.missing_regions.empty());
    EXPECT_EQ(rep.missing_regions.front().phrase, "z axis pointing up (upside down)");
}

TEST(Calibrator, PartialCoverageVerdicts) {
    // Known answers (als.md §9 geometries, N = 500, σ = 0.39 µT): a ±30° latitude band (a vehicle that
    // yaws with limited tilt) is usable but poor; a 30° cap is unusable → rejected for poor coverage.
    std::mt19937_64 rng(37);
    const auto band = calibrate(test::synth(rng, 500, 0.39, test::table3_A(), test::table3_b(), test::kHm,
                                            test::Region::band, 30.0), with_hm());
    EXPECT_EQ(band.verdict, Verdict::poor) << ::testing::PrintToString(band.reason_codes());
    EXPECT_TRUE(band.has_reason("poor_coverage"));
    const auto cap = calibrate(test::synth(rng, 500, 0.39, test::table3_A(), test::table3_b(), test::kHm,
                                           test::Region::cap, 30.0), with_hm());
    EXPECT_EQ(cap.verdict, Verdict::rejected);
    EXPECT_TRUE(cap.has_reason("poor_coverage"));
}

TEST(Calibrator, HighNoiseIsFlagged) {
    // Known answer: σ = 5 µT at Hm = 56 µT (9%) → noise_too_high warning; with expected 0.4 µT as well.
    std::mt19937_64 rng(33);
    const auto rep = calibrate(test::synth(rng, 2000, 5.0), with_hm());
    EXPECT_EQ(rep.verdict, Verdict::poor);
    EXPECT_TRUE(rep.has_reason("noise_too_high"));
    CalibratorOptions o = with_hm();
    o.expected_noise_uT = 0.1;
    std::mt19937_64 rng2(34);
    EXPECT_TRUE(calibrate(test::synth(rng2, 2000, 0.39), o).has_reason("noise_too_high"));
}

TEST(Calibrator, AccumulatorOverloadMatchesTheSpanVersion) {
    std::mt19937_64 rng(35);
    const auto x = test::synth(rng, 1000, 0.39);
    MomentAccumulator acc(Vec3(0, 40, -20), 60.0);
    for (const auto& p : x) acc.add(p);
    const auto a = calibrate(acc, x, with_hm());
    const auto b = calibrate(x, with_hm());
    EXPECT_LT((a.bias_uT - b.bias_uT).norm(), 1e-9);
    EXPECT_NEAR(a.coverage, b.coverage, 1e-12);
    // Without retained samples: the fit still works, residual numbers are NaN and say why.
    const auto c = calibrate(acc, std::span<const Vec3>{}, with_hm());
    EXPECT_TRUE(c.fitted);
    EXPECT_TRUE(std::isnan(c.residual_rms_uT));
    EXPECT_TRUE(c.has_reason("no_retained_samples"));
    EXPECT_LT((c.bias_uT - b.bias_uT).norm(), 1e-9);
}

TEST(CramerRao, FullSphereClosedForms) {
    // Known answer (uncertainty.md §1): uniform full sphere, P = I: RMS_b = 3σ/√N, RMS_P = √13.5·σ/(Hm√N);
    // σ = 0.39, N = 3000, Hm = 56: 0.0214 µT and 0.0467 %.
    std::mt19937_64 rng(36);
    const auto x = test::synth(rng, 3000, 0.0, Mat3::Identity(), Vec3::Zero(), 56.0);
    const auto crb = cramer_rao_bound(x, Mat3::Identity(), Vec3::Zero(), 56.0, 0.39);
    ASSERT_TRUE(crb.determined);
    EXPECT_NEAR(crb.bias_rms_uT, 0.0214, 0.0214 * 0.04);
    EXPECT_NEAR(100 * crb.correction_rel_rms, 0.0467, 0.0467 * 0.04);
    // A flat circle leaves the bound undetermined (infinite).
    std::vector<Vec3> circle;
    for (int i = 0; i < 360; ++i) circle.emplace_back(56 * std::cos(i * M_PI / 180), 56 * std::sin(i * M_PI / 180), 0);
    EXPECT_FALSE(cramer_rao_bound(circle, Mat3::Identity(), Vec3::Zero(), 56.0, 0.39).determined);
}

}  // namespace
}  // namespace magcal
