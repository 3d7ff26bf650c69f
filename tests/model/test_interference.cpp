// Interference from current (lib/model/interference.hpp): k from a load that varies while the platform
// turns slowly, its uncertainty, and the export to ArduPilot's COMPASS_MOT*.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "model/interference.hpp"

using namespace magcal;

namespace {

const Vec3 kIfField{16.5, 4.0, 52.9};   // µT, |f| = 55.5
const Mat3 kIfA = (Mat3() << 1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.02).finished();   // symmetric
const Vec3 kIfB0{12.0, -30.0, 8.0};

// The field in the sensor frame when the platform has turned by yaw ψ (deg) and tilted by a fixed 10°.
Vec3 if_true_field(double yaw_deg) {
    const Mat3 r = (Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180, Vec3::UnitZ()) *
                    Eigen::AngleAxisd(10 * std::numbers::pi / 180, Vec3::UnitX())).toRotationMatrix();
    return r.transpose() * kIfField;
}

// 120 s at 10 Hz, the platform turning slowly (2°/s), the current stepping every 1.5 s through 0..25 A,
// raw = A·h + b0 + k·I + σ·n (paper eq. 8 with b = b0 + k·I).
std::vector<InterferenceSample> if_session(const Vec3& k, double sigma, std::uint32_t seed, double rate_dps = 2.0) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> amps(0.0, 25.0);
    std::vector<InterferenceSample> out;
    double current = 0;
    for (int n = 0; n < 1200; ++n) {
        const double t = 0.1 * n;
        if (n % 15 == 0) current = amps(rng);
        InterferenceSample s;
        s.t_s = t;
        s.load = current;
        s.field_uT = kIfA * if_true_field(rate_dps * t) + kIfB0 + k * current + sigma * Vec3(g(rng), g(rng), g(rng));
        out.push_back(s);
    }
    return out;
}

Calibration if_truth_calibration() {
    Calibration c;
    c.correction = kIfA.inverse();
    c.bias_uT = kIfB0;
    c.field_norm_uT = kIfField.norm();
    return c;
}

}  // namespace

TEST(Interference, SixTenthsMicroteslaPerAmpereCorrectedAtTwentyAmperes) {
    // Known answers: k = 0.6 µT/A along (2, −1, 2)/3, σ = 0.39 µT: k found within 3σ of its own uncertainty
    // and within 0.02 µT/A; at 20 A the corrected field A⁻¹(raw − b0 − k̂·20) is within 0.5 µT of the truth,
    // while the uncorrected one is 12 µT off (|A⁻¹k|·20 ≈ 12 µT).
    const Vec3 k = 0.6 * Vec3(2, -1, 2) / 3.0;
    const auto samples = if_session(k, 0.39, 3);
    const InterferenceFit fit = fit_interference(samples);
    ASSERT_TRUE(fit.determined) << fit.message;
    std::printf("%s; residual %.3f uT\n", fit.message.c_str(), fit.residual_rms_uT);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(fit.k(a), k(a), std::max(3 * fit.k_sigma(a), 1e-6));
        EXPECT_NEAR(fit.k(a), k(a), 0.02);
    }
    const Calibration c = if_truth_calibration();
    const Vec3 h = if_true_field(37.0);
    const Vec3 raw = kIfA * h + kIfB0 + k * 20.0;
    EXPECT_LT((calibration_at_load(c, fit.k, 20.0).apply(raw) - h).norm(), 0.5);
    EXPECT_NEAR((c.apply(raw) - h).norm(), 12.0, 0.7);
    EXPECT_NEAR(fit.residual_rms_uT, 0.39, 0.05);   // the baseline follows the turn: only noise is left
}

TEST(Interference, UncertaintyMatchesTheScatter) {
    // Known answer: over 40 sessions (different noise and steps), the RMS of k̂ − k per axis agrees with the
    // mean reported k_sigma within 35 % (40 samples of a variance: ±22 % at 1σ).
    const Vec3 k(0.4, 0.2, -0.3);
    Vec3 se = Vec3::Zero(), sig = Vec3::Zero();
    const int runs = 40;
    for (int r = 0; r < runs; ++r) {
        const InterferenceFit fit = fit_interference(if_session(k, 0.8, 100 + r));
        ASSERT_TRUE(fit.determined);
        se += (fit.k - k).cwiseAbs2();
        sig += fit.k_sigma / runs;
    }
    for (int a = 0; a < 3; ++a) {
        const double rms = std::sqrt(se(a) / runs);
        EXPECT_NEAR(rms / sig(a), 1.0, 0.35) << a << ": rms " << rms << " sigma " << sig(a);
    }
}

TEST(Interference, ConstantLoadOrNoSamplesIsUndetermined) {
    auto s = if_session(Vec3(0.6, 0, 0), 0.39, 5);
    for (auto& x : s) x.load = 10.0;
    EXPECT_FALSE(fit_interference(s).determined);
    EXPECT_FALSE(fit_interference(std::vector<InterferenceSample>{}).determined);
    // A load that only ramps (0 to 12 A over the 120 s): a piecewise-linear baseline contains every ramp, so
    // nothing separates the load from the field turning. Known answer: undetermined (load_share ≈ 0), with
    // knots every 5 s and with one linear baseline for the whole window alike; the same with steps on top
    // of the ramp is determined again.
    auto ramp = if_session(Vec3(0.6, 0, 0), 0.39, 6);
    for (auto& x : ramp) x.load = x.t_s / 10.0;
    InterferenceOptions wide;
    wide.baseline_knot_s = 200.0;
    for (const auto& o : {InterferenceOptions{}, wide}) {
        const InterferenceFit f = fit_interference(ramp, o);
        EXPECT_FALSE(f.determined) << f.message;
        EXPECT_LT(f.load_share, 1e-3);
    }
    for (std::size_t n = 0; n < ramp.size(); ++n) ramp[n].load += (n / 15) % 2 ? 5.0 : 0.0;
    EXPECT_TRUE(fit_interference(ramp).determined);
}

TEST(Interference, ArduPilotMotorCompensationSignAndUnits) {
    // Known answers: k = (0.6, 0, 0) µT/A with A = I: COMPASS_MOT_X = −6 mGauss/A, COMPASS_MOTCT = 2; throttle:
    // COMPASS_MOTCT = 1. Applied the ArduPilot way (field = M(raw + OFS) + MOT·I in mGauss), the field at
    // 20 A equals the truth (1e-9), i.e. the sign cancels the interference.
    Calibration c;
    c.correction = kIfA.inverse();
    c.bias_uT = kIfB0;
    const Vec3 k(0.6, -0.2, 0.1);
    const ArduPilotMot m = to_ardupilot_mot(k, c, LoadKind::current_a);
    EXPECT_EQ(m.motct, 2);
    EXPECT_EQ(to_ardupilot_mot(k, c, LoadKind::throttle).motct, 1);
    const Vec3 h = if_true_field(100.0);
    const Vec3 raw_mG = 10.0 * (kIfA * h + kIfB0 + 20.0 * k);
    const Vec3 ap_mG = c.correction * (raw_mG - 10.0 * kIfB0) + m.mot_mG * 20.0;
    EXPECT_LT((ap_mG / 10.0 - h).norm(), 1e-9);
    Calibration unit;
    EXPECT_EQ(ardupilot_mot_params(to_ardupilot_mot(Vec3(0.6, 0, 0), unit, LoadKind::current_a), 1),
              "COMPASS_MOTCT 2\nCOMPASS_MOT_X -6\nCOMPASS_MOT_Y 0\nCOMPASS_MOT_Z 0\n");
    EXPECT_EQ(ardupilot_mot_params(to_ardupilot_mot(Vec3(0, 0.05, 0), unit, LoadKind::throttle), 2),
              "COMPASS_MOTCT 1\nCOMPASS_MOT2_X 0\nCOMPASS_MOT2_Y -0.5\nCOMPASS_MOT2_Z 0\n");
}

TEST(Interference, CalibratedInputGivesTheCorrectedChange) {
    // Known answer (interference.hpp, "Input"): fed the calibrated field A⁻¹(raw − b0) instead of raw, the fit
    // returns A⁻¹k (within 0.02 µT/A), so the daemon must feed raw µT to get b = b0 + k·load.
    const Vec3 k = 0.6 * Vec3(2, -1, 2) / 3.0;
    auto samples = if_session(k, 0.39, 3);
    const Calibration c = if_truth_calibration();
    for (auto& s : samples) s.field_uT = c.apply(s.field_uT);
    const InterferenceFit fit = fit_interference(samples);
    ASSERT_TRUE(fit.determined);
    EXPECT_LT((fit.k - c.correction * k).cwiseAbs().maxCoeff(), 0.02);
}
