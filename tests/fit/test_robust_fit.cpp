// Known answers for the robust start, the state-change test and the grounded verdicts:
//  * contamination: the paper's three configurations (emu::simulate, HMC5843-quantised, N = 3000) with
//    3 % or 10 % of the samples from a second hard-iron state (+30 µT on x) or 3 % gross spikes: the
//    RMS correction error over 4 seeds stays within 1.25× of the clean fits' (same seeds);
//  * a sweep whose bias jumps by +30 µT half-way (t = 60 s of 120 s): state_change, the change found
//    within 1 s, the used segment's bias within 3× its Cramér–Rao bound of the truth of that state;
//  * range: 500 µT of hard iron is good within a ±1200 µT range, rejected (implausible_bias) in ±400;
//  * Hm 10 % off the data: field_norm_mismatch (not when the units are untrusted);
//  * more than 25 % removed: rejected (too_many_outliers), for als and sphere.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "emulation/simulator.hpp"
#include "fit/calibrator.hpp"
#include "fit/robust_start.hpp"
#include "fit/state_change.hpp"
#include "fit_test_support.hpp"
#include "model/error_model.hpp"

namespace magcal {
namespace {

const Vec3 kSecondState(30.0, 0.0, 0.0);   // the +30 µT hard-iron jump of the tests

std::vector<emu::SimSample> paper_sweep(const emu::SensorTruth& truth, int n, std::uint64_t seed,
                                        emu::Orientations orient = emu::Orientations::uniform) {
    emu::SimOptions o;
    o.samples = n;
    o.seed = seed;
    o.orientations = orient;
    o.counts_per_gauss = 1300.0;
    return emu::simulate(o, truth);
}

std::vector<Vec3> raw_of(const std::vector<emu::SimSample>& s) {
    std::vector<Vec3> x;
    for (const auto& m : s) x.push_back(m.raw_uT);
    return x;
}

enum class Dirt { none, second_state, spikes };

// Replaces a random fraction of the samples (positions drawn with their own seed).
std::vector<Vec3> contaminate(std::vector<Vec3> x, Dirt dirt, double fraction, std::uint64_t seed) {
    std::mt19937_64 rng(seed * 7919 + 1);
    std::vector<std::size_t> idx(x.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::shuffle(idx.begin(), idx.end(), rng);
    const std::size_t k = std::size_t(fraction * double(x.size()));
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> mag(20.0, 80.0);
    for (std::size_t j = 0; j < k; ++j) {
        Vec3& p = x[idx[j]];
        if (dirt == Dirt::second_state) p += kSecondState;
        else if (dirt == Dirt::spikes) p += mag(rng) * Vec3(g(rng), g(rng), g(rng)).normalized();
    }
    return x;
}

struct Config {
    const char* name;
    emu::SensorTruth (*truth)();
};
const Config kConfigs[] = {{"void", emu::paper_void}, {"screw", emu::paper_screw}, {"nut", emu::paper_nut}};

// RMS over seeds of the relative Frobenius correction error.
double rms_correction_error(const Config& c, Dirt dirt, double fraction) {
    const emu::SensorTruth truth = c.truth();
    CalibratorOptions opt;
    opt.field_norm_uT = Vec3(16.5, 4.0, 52.9).norm();
    double s = 0;
    const int seeds = 4;
    for (int seed = 1; seed <= seeds; ++seed) {
        const auto x = contaminate(raw_of(paper_sweep(truth, 3000, 100 + seed)), dirt, fraction, seed);
        const auto rep = calibrate(x, opt);
        EXPECT_TRUE(rep.fitted) << c.name << ::testing::PrintToString(rep.reason_codes());
        EXPECT_FALSE(rep.has_reason("not_an_ellipsoid")) << c.name;
        if (!rep.fitted) return INFINITY;
        const double e = test::rel_frobenius(rep.correction, symmetric_correction(truth.A));
        s += e * e;
    }
    return std::sqrt(s / seeds);
}

TEST(RobustFit, ContaminationStaysWithinAQuarterOfTheCleanError) {
    for (const Config& c : kConfigs) {
        const double clean = rms_correction_error(c, Dirt::none, 0.0);
        const double second3 = rms_correction_error(c, Dirt::second_state, 0.03);
        const double second10 = rms_correction_error(c, Dirt::second_state, 0.10);
        const double spikes3 = rms_correction_error(c, Dirt::spikes, 0.03);
        std::printf("%-6s RMS correction error: clean %.4f%%, 3%% second state %.4f%%, 10%% %.4f%%, 3%% spikes %.4f%%\n",
                    c.name, 100 * clean, 100 * second3, 100 * second10, 100 * spikes3);
        EXPECT_LT(second3, 1.25 * clean) << c.name;
        EXPECT_LT(second10, 1.25 * clean) << c.name;
        EXPECT_LT(spikes3, 1.25 * clean) << c.name;
    }
}

TEST(RobustFit, CleanDataGiveThePlainFit) {
    // Known answer: every clean sample lies within the outlier gate, so whatever the robust start left
    // out comes back in the first round: the result is the plain ALS's to rounding (1e-9 µT), none removed.
    const auto x = raw_of(paper_sweep(emu::paper_screw(), 3000, 11));
    CalibratorOptions opt;
    opt.field_norm_uT = 55.558;
    const auto rep = calibrate(x, opt);
    EXPECT_EQ(rep.outliers_removed, 0);
    MomentAccumulator acc(x.front(), 50.0);
    for (const auto& p : x) acc.add(p);
    const auto plain = fit_ellipsoid(acc, FitMethod::als, 55.558);
    ASSERT_TRUE(plain.ok());
    EXPECT_LT((rep.bias_uT - plain->bias_uT).norm(), 1e-9);
    EXPECT_EQ(rep.segments.size(), 1u);
}

TEST(RobustStart, FindsTheMajorityDeterministically) {
    // Known answer: 1000 clean samples + 250 spikes 20–80 µT off in random directions: at least 98 % of
    // the clean ones are inliers; of the spikes only those that landed on the ellipsoid (a spike s at
    // angle θ to the normal moves the radius by ≈ s·cosθ + s²/2R: within the ~2 µT gate for a fraction
    // ≈ gate/s, ~5 %) and at most 8 %; the same result on a second run (fixed seed).
    std::mt19937_64 rng(41);
    auto x = test::synth(rng, 1000, 0.39);
    for (int i = 0; i < 250; ++i) x.push_back(x[std::size_t(i * 3)]);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> mag(20.0, 80.0);
    for (std::size_t i = 1000; i < x.size(); ++i) x[i] += mag(rng) * Vec3(g(rng), g(rng), g(rng)).normalized();
    const RobustStart a = robust_start(x);
    ASSERT_TRUE(a.found);
    int clean_in = 0, spikes_in = 0;
    for (std::size_t i = 0; i < x.size(); ++i) (i < 1000 ? clean_in : spikes_in) += a.inlier[i];
    EXPECT_GE(clean_in, 980);
    EXPECT_LE(spikes_in, 20);
    EXPECT_LT((a.centre_uT - test::table3_b()).norm(), 0.5);
    const RobustStart b = robust_start(x);
    EXPECT_EQ(a.inlier, b.inlier);
    EXPECT_EQ(a.trials, b.trials);
}

TEST(StateChange, BiasJumpHalfWayIsFoundWithinASecond) {
    // 6000 samples at 50 Hz (120 s), uniform attitudes; from t = 60 s the hard iron is +30 µT on x.
    const emu::SensorTruth truth = emu::paper_screw();
    auto s = paper_sweep(truth, 6000, 21);
    std::vector<Vec3> x;
    std::vector<double> t;
    for (const auto& m : s) {
        x.push_back(m.raw_uT + (m.t_s >= 60.0 ? kSecondState : Vec3::Zero()));
        t.push_back(m.t_s);
    }
    CalibratorOptions opt;
    opt.field_norm_uT = 55.558;
    const auto rep = calibrate(x, t, opt);
    ASSERT_TRUE(rep.fitted);
    EXPECT_TRUE(rep.has_reason("state_change")) << ::testing::PrintToString(rep.reason_codes());
    EXPECT_EQ(rep.verdict, Verdict::poor) << ::testing::PrintToString(rep.reason_codes());
    ASSERT_EQ(rep.segments.size(), 2u);
    EXPECT_TRUE(rep.times_given);
    EXPECT_NEAR(rep.segments[0].end, 60.0, 1.0);
    EXPECT_NEAR(rep.segments[1].start, 60.0, 1.0);
    EXPECT_NE(rep.segments[0].used, rep.segments[1].used);
    const Vec3 truth_b = truth.b_uT + (rep.segments[1].used ? kSecondState : Vec3::Zero());
    const double err = (rep.bias_uT - truth_b).norm();
    std::printf("bias jump at 60 s: segments %.2f-%.2f s, %.2f-%.2f s; used bias error %.4f uT, CRB %.4f uT\n",
                rep.segments[0].start, rep.segments[0].end, rep.segments[1].start, rep.segments[1].end, err,
                rep.bias_rms_bound_uT);
    EXPECT_LT(err, 3.0 * rep.bias_rms_bound_uT);
    // Without times the segments are sample indices.
    const auto by_index = calibrate(x, opt);
    ASSERT_EQ(by_index.segments.size(), 2u);
    EXPECT_NEAR(double(by_index.segments[1].first), 3000.0, 50.0);
}

TEST(StateChange, OneStateIsOneSegment) {
    // Known answer: a clean sweep (and a clean smooth sweep) is one segment.
    for (auto orient : {emu::Orientations::uniform, emu::Orientations::smooth}) {
        const auto x = raw_of(paper_sweep(emu::paper_nut(), 6000, 22, orient));
        EXPECT_EQ(find_state_segments(x).size(), 1u);
    }
}

TEST(Verdicts, RangeDecidesImplausibleBias) {
    // Known answer: ‖b‖ = 500 µT (x axis reads up to 420 + 56 µT): good in ±1200 µT, rejected in ±400.
    std::mt19937_64 rng(51);
    const Vec3 b(420.0, -250.0, 100.0);
    const auto x = test::synth(rng, 2000, 0.39, test::table3_A(), b);
    CalibratorOptions o;
    o.field_norm_uT = test::kHm;
    o.sensor_range_uT = 1200.0;
    const auto wide = calibrate(x, o);
    EXPECT_EQ(wide.verdict, Verdict::good) << ::testing::PrintToString(wide.reason_codes());
    o.sensor_range_uT = 400.0;
    const auto narrow = calibrate(x, o);
    EXPECT_EQ(narrow.verdict, Verdict::rejected);
    EXPECT_TRUE(narrow.has_reason("implausible_bias"));
    // No range known and ‖b‖ > 10·Hm: a warning, not a rejection.
    o.sensor_range_uT.reset();
    std::mt19937_64 rng2(52);
    const auto far = calibrate(test::synth(rng2, 2000, 0.39, test::table3_A(), Vec3(600, 0, 0)), o);
    EXPECT_TRUE(far.has_reason("implausible_bias"));
    EXPECT_EQ(far.verdict, Verdict::poor);
}

TEST(Verdicts, FieldNormTenPercentOffIsAMismatch) {
    // Known answer: data of Hm = 56 µT (geometric-mean radius 56·det(A)^(1/3) = 56.87 µT) judged with
    // Hm = 62.56 µT (10 % above) → field_norm_mismatch; with 56 µT → none; units untrusted → none.
    std::mt19937_64 rng(53);
    const auto x = test::synth(rng, 2000, 0.39);
    CalibratorOptions o;
    o.field_norm_uT = 1.1 * 56.87;
    const auto off = calibrate(x, o);
    EXPECT_TRUE(off.has_reason("field_norm_mismatch")) << ::testing::PrintToString(off.reason_codes());
    EXPECT_EQ(off.verdict, Verdict::poor);
    for (const auto& r : off.reasons) {
        if (r.code == "field_norm_mismatch") {
            EXPECT_NE(r.sentence.find("56.8"), std::string::npos) << r.sentence;
        }
    }
    o.field_norm_uT = 56.0;
    EXPECT_FALSE(calibrate(x, o).has_reason("field_norm_mismatch"));
    o.field_norm_uT = 1.1 * 56.87;
    o.units_trusted = false;
    EXPECT_FALSE(calibrate(x, o).has_reason("field_norm_mismatch"));
}

TEST(Verdicts, ExpectedNoiseTimesTwoAndAHalf) {
    // Known answer: σ = 0.39 µT is flagged against an expected 0.15 µT (2.6×), not against 0.2 µT (1.95×).
    std::mt19937_64 rng(54);
    const auto x = test::synth(rng, 2000, 0.39);
    CalibratorOptions o;
    o.field_norm_uT = test::kHm;
    o.expected_noise_uT = 0.15;
    EXPECT_TRUE(calibrate(x, o).has_reason("noise_too_high"));
    o.expected_noise_uT = 0.2;
    EXPECT_FALSE(calibrate(x, o).has_reason("noise_too_high"));
}

TEST(Verdicts, TooManyOutliersAreRejectedForEveryMethod) {
    // Known answer: 30 % of the samples are gross spikes (~5 % of them land on the ellipsoid and stay)
    // → about 28 % removed, more than 25 % → rejected, for ALS and for the sphere fit alike.
    std::mt19937_64 rng(55);
    const auto x = contaminate(test::synth(rng, 2000, 0.39), Dirt::spikes, 0.30, 3);
    for (FitMethod m : {FitMethod::als, FitMethod::sphere}) {
        CalibratorOptions o;
        o.field_norm_uT = test::kHm;
        o.method = m;
        const auto rep = calibrate(x, o);
        EXPECT_EQ(rep.verdict, Verdict::rejected) << to_string(m) << ::testing::PrintToString(rep.reason_codes());
        EXPECT_TRUE(rep.has_reason("too_many_outliers")) << to_string(m) << ::testing::PrintToString(rep.reason_codes());
        std::printf("30%% spikes, %s: %lld of 2000 removed\n", std::string(to_string(m)).c_str(), (long long)rep.outliers_removed);
    }
}

}  // namespace
}  // namespace magcal
