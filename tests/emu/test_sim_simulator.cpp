// Offline simulator: noise statistics, Gauss–Markov drift, HMC5843 quantisation and overflow,
// orientation modes, determinism, the paper's configurations.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "emulation/simulator.hpp"

namespace magcal::emu {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

SensorTruth ideal(double noise_uT) {
    SensorTruth t;
    t.noise_uT = noise_uT;
    return t;
}

// Known answer: with A = I, b = 0, raw − h is the white noise; its per-axis σ is 0.5 µT (N = 20000:
// the standard error of a σ estimate is 0.5%, the tolerance 3%) and its mean is 0.
TEST(SimSimulator, WhiteNoiseHasRequestedSigma) {
    SimOptions o;
    o.samples = 20000;
    o.seed = 3;
    const auto s = simulate(o, ideal(0.5));
    Vec3 sum = Vec3::Zero(), sq = Vec3::Zero();
    for (const auto& x : s) {
        const Vec3 e = x.raw_uT - x.true_sensor_uT;
        sum += e;
        sq += e.cwiseProduct(e);
    }
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(std::sqrt(sq[a] / o.samples), 0.5, 0.015) << "axis " << a;
        EXPECT_NEAR(sum[a] / o.samples, 0.0, 0.02) << "axis " << a;
    }
}

// Known answer: without noise raw = A·h + b exactly, and ‖h‖ = ‖field‖ for every orientation mode.
TEST(SimSimulator, NoiselessRawIsDistortedTruth) {
    SensorTruth t = paper_screw();
    t.noise_uT = 0.0;
    for (auto mode : {Orientations::uniform, Orientations::smooth, Orientations::yaw_only, Orientations::cap,
                      Orientations::band}) {
        SimOptions o;
        o.samples = 300;
        o.orientations = mode;
        for (const auto& x : simulate(o, t)) {
            EXPECT_NEAR((x.raw_uT - (t.A * x.true_sensor_uT + t.b_uT)).norm(), 0.0, 1e-12);
            EXPECT_NEAR(x.true_sensor_uT.norm(), o.field_ned_uT.norm(), 1e-9);
            EXPECT_FALSE(x.overflow);
        }
    }
}

// Known answer: the drift is a first-order Gauss–Markov process with σ = 1 µT and τ = 70 s, so its
// variance is 1 µT² and its autocorrelation at a lag of 70 s is e⁻¹ = 0.368. Over 40 000 s (~570 τ,
// three axes pooled) the estimates land within ±0.08 and ±15%.
TEST(SimSimulator, DriftHasPaperCorrelationTime) {
    SimOptions o;
    o.samples = 200000;
    o.rate_hz = 5.0;
    o.seed = 17;
    o.orientations = Orientations::yaw_only;
    o.drift_sigma_uT = 1.0;
    o.drift_tau_s = 70.0;
    const auto s = simulate(o, ideal(0.0));
    const int lag = 350;   // 70 s at 5 Hz
    double var = 0, cov = 0;
    for (int k = 0; k + lag < o.samples; ++k) {
        const Vec3 a = s[k].raw_uT - s[k].true_sensor_uT;
        const Vec3 b = s[k + lag].raw_uT - s[k + lag].true_sensor_uT;
        var += a.squaredNorm();
        cov += a.dot(b);
    }
    const double n = 3.0 * (o.samples - lag);
    EXPECT_NEAR(var / n, 1.0, 0.15);
    EXPECT_NEAR(cov / var, std::exp(-1.0), 0.08);
    // Adjacent samples are almost fully correlated (e^(−0.2/70) = 0.997): slow drift, not white noise.
    double c1 = 0;
    for (int k = 0; k + 1 < o.samples; ++k)
        c1 += (s[k].raw_uT - s[k].true_sensor_uT).dot(s[k + 1].raw_uT - s[k + 1].true_sensor_uT);
    EXPECT_GT(c1 / var, 0.99);
}

// Known answer: at gain 1 (1300 counts/G) every reported value is a whole number of 100/1300 µT, and
// it is the unquantised value (same seed) rounded: at most half a step (0.0385 µT) away.
TEST(SimSimulator, QuantisationAtGainStep) {
    SimOptions o;
    o.samples = 2000;
    o.seed = 5;
    const SensorTruth t = paper_void();
    const auto exact = simulate(o, t);
    o.counts_per_gauss = 1300;
    const auto quantised = simulate(o, t);
    const double step = 100.0 / 1300.0;
    double max_err = 0;
    for (std::size_t k = 0; k < exact.size(); ++k) {
        for (int a = 0; a < 3; ++a) {
            const double counts = quantised[k].raw_uT[a] / step;
            EXPECT_NEAR(counts, std::round(counts), 1e-9);
            max_err = std::max(max_err, std::abs(quantised[k].raw_uT[a] - exact[k].raw_uT[a]));
        }
        EXPECT_FALSE(quantised[k].overflow);
    }
    EXPECT_LE(max_err, 0.5 * step + 1e-12);
    EXPECT_GT(max_err, 0.4 * step);   // the rounding really happens
}

// Known answers: 157.4 µT at 1300 counts/G is 2046 counts (valid), 157.5 µT is 2048 (overflow);
// a sensor with a 150 µT x bias in a 56 µT field leaves the ±2048-count range whenever h_x > ~7.5 µT,
// and those samples are flagged with the axis at the −4096 code; at gain 5 (460 counts/G) it fits.
TEST(SimSimulator, OverflowBeyondRange) {
    EXPECT_EQ(to_counts(157.4, 1300), 2046);
    EXPECT_EQ(to_counts(157.5, 1300), 2048);
    EXPECT_EQ(to_counts(-157.5, 1300), -2048);
    SensorTruth t;
    t.b_uT = Vec3(150, 0, 0);
    SimOptions o;
    o.samples = 2000;
    o.counts_per_gauss = 1300;
    int flagged = 0;
    for (const auto& x : simulate(o, t)) {
        const bool beyond = to_counts(x.true_sensor_uT.x() + 150.0, 1300) > kMaxCount;
        EXPECT_EQ(x.overflow, beyond);
        if (x.overflow) {
            ++flagged;
            EXPECT_DOUBLE_EQ(x.raw_uT.x(), kOverflowCode * 100.0 / 1300.0);
        }
    }
    EXPECT_GT(flagged, 500);   // h_x > 7.5 µT of a 56.5 µT field: about 43% of uniform directions
    EXPECT_LT(flagged, 1200);
    o.counts_per_gauss = 460;
    for (const auto& x : simulate(o, t)) EXPECT_FALSE(x.overflow);
}

// Known answer: the same options give bit-identical samples; another seed gives other samples.
TEST(SimSimulator, DeterministicPerSeed) {
    SimOptions o;
    o.samples = 500;
    o.seed = 99;
    o.drift_sigma_uT = 0.2;
    o.counts_per_gauss = 1300;
    for (auto mode : {Orientations::uniform, Orientations::smooth, Orientations::cap}) {
        o.orientations = mode;
        const auto a = simulate(o, paper_nut());
        const auto b = simulate(o, paper_nut());
        for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k].raw_uT, b[k].raw_uT);
        SimOptions other = o;
        other.seed = 100;
        EXPECT_NE(simulate(other, paper_nut())[10].raw_uT, a[10].raw_uT);
    }
}

// Known answers for the partial modes: cap directions are within 40° of sensor +z; band directions
// have |elevation| ≤ 20°; yaw-only (level) keeps the down component of the field: h_z = 52.9 µT.
TEST(SimSimulator, PartialOrientationModesStayInTheirRegion) {
    SimOptions o;
    o.samples = 2000;
    o.cap_deg = 40;
    o.band_deg = 20;
    SensorTruth t;
    t.mounting = Eigen::AngleAxisd(0.4, Vec3(0, 1, 1).normalized()).toRotationMatrix();   // any mounting
    o.orientations = Orientations::cap;
    double max_polar = 0;
    for (const auto& x : simulate(o, t)) max_polar = std::max(max_polar, std::acos(x.true_sensor_uT.normalized().z()));
    EXPECT_LE(max_polar, 40 * kDeg + 1e-9);
    EXPECT_GT(max_polar, 38 * kDeg);
    o.orientations = Orientations::band;
    double max_elev = 0;
    for (const auto& x : simulate(o, t)) max_elev = std::max(max_elev, std::abs(std::asin(x.true_sensor_uT.normalized().z())));
    EXPECT_LE(max_elev, 20 * kDeg + 1e-9);
    EXPECT_GT(max_elev, 19 * kDeg);
    o.orientations = Orientations::yaw_only;
    for (const auto& x : simulate(o, SensorTruth{})) EXPECT_NEAR(x.true_sensor_uT.z(), 52.9, 1e-9);
}

// Known answer: consecutive smooth samples at 50 Hz turn by 60 °/s · 20 ms = 1.2° (the field direction
// moves by at most that).
TEST(SimSimulator, SmoothModeIsSmooth) {
    SimOptions o;
    o.samples = 3000;
    o.orientations = Orientations::smooth;
    const auto s = simulate(o, SensorTruth{});
    for (std::size_t k = 1; k < s.size(); ++k) {
        EXPECT_NEAR(s[k].attitude.angularDistance(s[k - 1].attitude), 1.2 * kDeg, 0.01 * kDeg);
        EXPECT_NEAR(s[k].t_s - s[k - 1].t_s, 0.02, 1e-12);
    }
}

// Known answer: the paper's Tables 2–4 as printed (Table 3's A is not symmetric: A12 = −A21).
TEST(SimSimulator, PaperConfigurationsAsPrinted) {
    EXPECT_DOUBLE_EQ(paper_void().A(0, 0), 1.0192);
    EXPECT_EQ(paper_void().b_uT, Vec3(-4.64, -0.24, 2.95));
    EXPECT_DOUBLE_EQ(paper_void().noise_uT, 0.37);
    EXPECT_DOUBLE_EQ(paper_screw().A(0, 1), 0.0199);
    EXPECT_DOUBLE_EQ(paper_screw().A(1, 0), -0.0199);
    EXPECT_EQ(paper_screw().b_uT, Vec3(4.29, 44.15, -27.86));
    EXPECT_DOUBLE_EQ(paper_screw().noise_uT, 0.39);
    EXPECT_DOUBLE_EQ(paper_nut().A(2, 2), 0.9990);
    EXPECT_EQ(paper_nut().b_uT, Vec3(-5.45, -0.14, 4.10));
    EXPECT_EQ(paper_nut().mounting, Mat3::Identity());
    EXPECT_NEAR(paper_screw().A.determinant(), 1.047258334, 1e-9);   // als.md §8.1
}

}  // namespace
}  // namespace magcal::emu
