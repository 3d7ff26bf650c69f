// Heading uncertainty (uncertainty.md §1 and §3): closed forms and Monte Carlo with the simulator and fit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "array_sim.hpp"
#include "heading/uncertainty.hpp"

using namespace magcal;
using namespace magcal::test;

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Calgary-like field: H = 16.5 µT, F = 56 µT (uncertainty.md §3).
const Vec3 kCalgary(16.5, 0.0, std::sqrt(56.0 * 56.0 - 16.5 * 16.5));
}  // namespace

TEST(Uncertainty, FullSphereCovarianceHasTheDocumentedSummaries) {
    // uncertainty.md §1: RMS_b = 3σ/√N = 0.0214 µT and RMS_P = √13.5·σ/(Hm√N) = 0.0467 % for
    // σ = 0.39 µT, N = 3000, Hm = 56 µT.
    const ParamCovariance c = full_sphere_covariance(0.39, 3000, 56.0);
    const double rms_b = std::sqrt(c(6, 6) + c(7, 7) + c(8, 8));
    const double rms_p = std::sqrt(c(0, 0) + c(2, 2) + c(5, 5) + 2 * (c(1, 1) + c(3, 3) + c(4, 4))) / std::sqrt(3.0);
    EXPECT_NEAR(rms_b, 3 * 0.39 / std::sqrt(3000.0), 1e-12);
    EXPECT_NEAR(rms_b, 0.0214, 5e-5);
    EXPECT_NEAR(rms_p, std::sqrt(13.5) * 0.39 / (56.0 * std::sqrt(3000.0)), 1e-12);
    EXPECT_NEAR(100 * rms_p, 0.0467, 5e-5);
    EXPECT_TRUE(c.isApprox(c.transpose()));
    EXPECT_GT(c.ldlt().vectorD().minCoeff(), 0.0);   // positive definite
}

TEST(Uncertainty, OneSensorAndTwelveAtCalgary) {
    // uncertainty.md §3: one HMC5843 at σ = 0.39 µT, H = 16.5 µT: σ/H = 1.354° per sample; twelve: 0.391°.
    std::vector<ArraySensor> sensors(12);
    for (auto& s : sensors) {
        s.calibration = Calibration::identity(56.0);
        s.calibration.sigma_uT = 0.39;
    }
    ArrayOptions o;
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kCalgary), o);
    std::vector<SensorReading> r(12);
    for (auto& x : r) x.field_sensor_uT = kCalgary;   // heading 0: noise-free, so the spread term is 0
    const ArrayHeading h = est.estimate(r);
    EXPECT_NEAR(h.sensors[0].sigma_deg, 0.39 / 16.5 * kRadToDeg, 1e-9);
    EXPECT_NEAR(h.sensors[0].sigma_deg, 1.354, 5e-4);
    EXPECT_NEAR(h.sigma_model_deg, 0.39 / 16.5 * kRadToDeg / std::sqrt(12.0), 1e-9);
    EXPECT_NEAR(h.sigma_deg, 0.391, 5e-4);
}

TEST(Uncertainty, TwoIdentitySensorsLevelAtTwentyMicroteslaHorizontal) {
    // Known answer: no parameter covariance (an import: no samples), σ̂ = 0.05 µT, level, H = 20 µT
    // horizontal: the sample noise alone gives σ̂/H = 0.143° per sensor and σ̂/(H√2) = 0.101° for two
    // (equal weights). The second sensor is mounted rotated (Σ = σ̂²I is rotation invariant). A Monte Carlo
    // of 4000 noisy cycles measures the array heading's scatter: it must be the predicted σ within 5 %.
    const Vec3 field(20.0 * std::cos(0.3), 20.0 * std::sin(0.3), 45.0);   // NED, H = 20 µT, heading 17.2°
    const double sigma = 0.05;
    std::vector<ArraySensor> sensors(2);
    for (auto& s : sensors) {
        s.calibration = Calibration::identity(field.norm());
        s.calibration.sigma_uT = sigma;
    }
    sensors[1].mounting = Eigen::AngleAxisd(2.0, Vec3(0.2, -0.5, 1.0).normalized()).toRotationMatrix();
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(field));
    const double expected = sigma / 20.0 / std::sqrt(2.0) * kRadToDeg;
    std::vector<SensorReading> r(2);
    for (std::size_t i = 0; i < 2; ++i) r[i].field_sensor_uT = sensors[i].mounting.transpose() * field;
    const ArrayHeading h = est.estimate(r);
    ASSERT_TRUE(h.valid);
    EXPECT_NEAR(h.sensors[0].sigma_deg, sigma / 20.0 * kRadToDeg, 1e-9);
    EXPECT_NEAR(h.sensors[1].sigma_deg, sigma / 20.0 * kRadToDeg, 1e-9);
    EXPECT_NEAR(h.sigma_deg, expected, 0.05 * expected);
    EXPECT_NEAR(h.sigma_deg, 0.1013, 5e-4);
    double var = 0;
    const int n = 4000;
    std::uint64_t key = 0;
    for (int k = 0; k < n; ++k) {
        std::vector<SensorReading> noisy = r;
        for (auto& x : noisy)
            for (int a = 0; a < 3; ++a) x.field_sensor_uT(a) += sigma * emu::normal_from_key(11, 5, key++);
        var += std::pow(wrap_180(est.estimate(noisy).magnetic_deg - h.magnetic_deg), 2);
    }
    const double measured = std::sqrt(var / n);
    std::printf("two sensors, sigma 0.05 uT, H 20 uT: predicted %.4f deg, measured %.4f deg\n", h.sigma_deg, measured);
    EXPECT_NEAR(measured / h.sigma_deg, 1.0, 0.05);
}

TEST(Uncertainty, UnknownSigmaIsAnUnknownAccuracyNeverZero) {
    // σ̂ = 0 is "not known" (an import without σ̂, no covariance): the heading is there, its accuracy
    // NaN, per sensor and for the array, with two sensors and with three (the spread alone does not
    // vouch for it), and when only one of the used sensors lacks σ̂. Before: exactly 0°.
    const Vec3 field(20.0, 0.0, 45.0);
    for (int k : {2, 3}) {
        for (bool one_known : {false, true}) {
            std::vector<ArraySensor> sensors(k);
            for (auto& s : sensors) s.calibration = Calibration::identity(field.norm());
            if (one_known) sensors[0].calibration.sigma_uT = 0.05;
            ArrayHeadingEstimator est(sensors, FieldReference::from_ned(field));
            const ArrayHeading h = est.estimate(std::vector<SensorReading>(k, SensorReading{field, true}));
            ASSERT_TRUE(h.valid) << k;
            EXPECT_NEAR(h.magnetic_deg, 0.0, 1e-9);
            EXPECT_TRUE(std::isnan(h.sigma_deg)) << k << " sensors, one known " << one_known << ": " << h.sigma_deg;
            EXPECT_TRUE(std::isnan(h.sigma_model_deg)) << k;
            EXPECT_TRUE(std::isnan(h.sensors[k - 1].sigma_deg)) << k;
            EXPECT_EQ(std::isfinite(h.sensors[0].sigma_deg), one_known) << k;
        }
    }
    EXPECT_FALSE(accuracy_known(Calibration::identity(56.0)));
    Calibration c = Calibration::identity(56.0);
    c.sigma_uT = 1e-3;
    EXPECT_TRUE(accuracy_known(c));
    c.sigma_uT = kNaN;
    EXPECT_FALSE(accuracy_known(c));
}

TEST(Uncertainty, GrowsAsTheHorizontalFieldShrinks) {
    // Same σ, total field 56 µT: H = 16.5 → 5.5 µT (toward the pole) triples the heading σ.
    Calibration cal = Calibration::identity(56.0);
    cal.sigma_uT = 0.39;
    const Vec3 near_pole(5.5, 0.0, std::sqrt(56.0 * 56.0 - 5.5 * 5.5));
    const double s1 = heading_sigma_deg(kCalgary, field_covariance(cal, std::nullopt, kCalgary).total(), nullptr);
    const double s2 = heading_sigma_deg(near_pole, field_covariance(cal, std::nullopt, near_pole).total(), nullptr);
    EXPECT_NEAR(s2 / s1, 16.5 / 5.5, 1e-9);
}

TEST(Uncertainty, SampleNoiseTermMatchesMonteCarlo) {
    // One screw-configured sensor, calibrated by ALS, level turn samples: the scatter of its heading about
    // the truth (after removing its constant offset) must match the predicted per-sample σ within 5 %.
    const auto truth = emu::paper_screw();
    const FittedSensor fit = fit_sensor(truth, 41);
    std::vector<ArraySensor> one = array_sensors({fit}, {Mat3::Identity()});
    const auto turn = level_turn({truth}, 6000, 6.0, 42);
    ArrayHeadingEstimator est(one, FieldReference::from_ned(kFieldNed));
    std::vector<double> e;
    double predicted = 0, mean = 0;
    for (const auto& f : turn) {
        const ArrayHeading h = est.estimate(readings(one, f));
        e.push_back(wrap_180(h.true_deg - true_yaw_deg(f.attitude)));
        predicted += h.sensors[0].sigma_deg * h.sensors[0].sigma_deg;
        mean += e.back();
    }
    mean /= e.size();
    predicted = std::sqrt(predicted / e.size());
    // Remove the slow part (the symmetric-root rotation and calibration error vary with heading only
    // slowly): differences of neighbouring samples have variance 2σ².
    double d2 = 0;
    for (std::size_t k = 1; k < e.size(); ++k) d2 += std::pow(e[k] - e[k - 1], 2);
    const double measured = std::sqrt(d2 / (2.0 * (e.size() - 1)));
    std::printf("single sensor: predicted %.3f deg, measured %.3f deg per sample\n", predicted, measured);
    EXPECT_NEAR(measured / predicted, 1.0, 0.05);
}

TEST(Uncertainty, CalibrationTermMatchesMonteCarloOverFits) {
    // 150 independent ALS calibrations (N = 3000, σ = 0.39 µT, full sphere, A = I): the spread of the
    // heading of one noise-free raw vector through each fitted calibration is the calibration term
    // J·G·C·Gᵀ·Jᵀ (uncertainty.md §3), predicted here from the full-sphere covariance. Within 20 %
    // (150 trials: the sample σ itself scatters by ~6 %).
    emu::SensorTruth truth;
    truth.b_uT = Vec3(10, -5, 3);
    truth.noise_uT = 0.39;
    const Vec3 h_true(17.0 * std::cos(0.7), -17.0 * std::sin(0.7), 52.9);
    const Vec3 raw = h_true + truth.b_uT;
    std::vector<double> headings;
    double predicted2 = 0;
    for (int trial = 0; trial < 150; ++trial) {
        emu::SimOptions o;
        o.samples = 3000;
        o.seed = 9000 + trial;
        o.field_ned_uT = Vec3(17.0, 0.0, 52.9);
        MomentAccumulator acc;
        for (const auto& s : emu::simulate(o, truth)) acc.add(s.raw_uT);
        const auto fit = fit_ellipsoid(acc, FitMethod::als, o.field_ned_uT.norm());
        ASSERT_TRUE(fit.ok());
        const Calibration cal = fit->calibration();
        const Vec3 h = cal.apply(raw);
        headings.push_back(magnetic_heading_level(h));
        const auto cov = effective_covariance(cal, CalibrationQuality{std::nullopt, 3000});
        ASSERT_TRUE(cov.has_value());
        const FieldCovariance fc = field_covariance(cal, cov, h);
        const double s = heading_sigma_deg(h, fc.calibration, nullptr);
        predicted2 += s * s;
    }
    double mean = 0;
    for (double x : headings) mean += x;
    mean /= headings.size();
    double var = 0;
    for (double x : headings) var += std::pow(wrap_180(x - mean), 2);
    const double measured = std::sqrt(var / (headings.size() - 1));
    const double predicted = std::sqrt(predicted2 / headings.size());
    std::printf("calibration term: predicted %.4f deg, measured %.4f deg over %zu fits\n", predicted, measured,
                headings.size());
    EXPECT_NEAR(measured / predicted, 1.0, 0.2);
}

TEST(Uncertainty, GravityErrorTermMatchesMonteCarlo) {
    // Tilt compensation with an accelerometer good to σ_g = 0.5° per axis: perturb the true gravity by
    // random small rotations about the platform's x and y axes and measure the heading's scatter; it must
    // match sigma_tilt_deg within 10 % (2000 draws). Noise-free sensors, so only this term is present.
    std::vector<ArraySensor> sensors(3);
    for (auto& s : sensors) {
        s.calibration = Calibration::identity(kCalgary.norm());
        s.calibration.sigma_uT = 1e-9;   // known and negligible (0 would be "unknown": NaN)
    }
    ArrayOptions o;
    o.gravity_sigma_deg = 0.5;
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kCalgary), o);
    const Quat att = emu::rpy_deg_to_quat(Vec3(8.0, -5.0, 130.0));
    const Vec3 h = att.toRotationMatrix().transpose() * kCalgary;
    std::vector<SensorReading> r(3, SensorReading{h, true});
    const Vec3 g = gravity_platform(att);
    const ArrayHeading nominal = est.estimate(r, &g);
    ASSERT_GT(nominal.sigma_tilt_deg, 0.5);   // at I ≈ 73° the tilt error is amplified
    double var = 0;
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        const double ax = 0.5 * std::numbers::pi / 180.0 * emu::normal_from_key(3, 1, 2 * k);
        const double ay = 0.5 * std::numbers::pi / 180.0 * emu::normal_from_key(3, 1, 2 * k + 1);
        const Vec3 gk = Eigen::AngleAxisd(ax, Vec3::UnitX()) * (Eigen::AngleAxisd(ay, Vec3::UnitY()) * g);
        var += std::pow(wrap_180(est.estimate(r, &gk).magnetic_deg - nominal.magnetic_deg), 2);
    }
    const double measured = std::sqrt(var / n);
    std::printf("tilt term: predicted %.3f deg, measured %.3f deg\n", nominal.sigma_tilt_deg, measured);
    EXPECT_NEAR(measured / nominal.sigma_tilt_deg, 1.0, 0.1);
    EXPECT_NEAR(nominal.sigma_model_deg, nominal.sigma_tilt_deg, 1e-9);   // σ̂ ≈ 0, no covariance
}
