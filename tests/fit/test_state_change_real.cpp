// Known answers for the state-change detector on real-looking sweeps (hand_sweep.hpp: hand tumbling,
// partial coverage, 50–100 Hz, sample-and-hold, quantisation, noise 0.1–2 µT):
//  * BROAD-36-like (a magnet adds ~5 µT hard and ~2 % soft iron from 38 s to 100 s of 150 s, noise
//    0.7 µT): the whole recording's σ̂ is ≥ 2× the parts'; calibrate() gives state_change with three
//    segments whose boundaries are within 3 s of 38 s and 100 s, the longest (the magnet's 38–100 s)
//    fitted, and the verdict's sentence names it; over 4 seeds;
//  * steps of 2–20 µT at noise 0.1–2 µT from 60 s of 120 s (when the step is ≥ 5σ): found within 3 s;
//  * one-state hand sweeps (2 seeds × noise 0.1/0.7/2 µT × 50/100 Hz × slow/fast hands × partial/full
//    coverage) are never split.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "fit/calibrator.hpp"
#include "fit/state_change.hpp"
#include "hand_sweep.hpp"

namespace magcal {
namespace {

CalibratorOptions options() {
    CalibratorOptions o;
    o.field_norm_uT = Vec3(16.5, 4.0, 52.9).norm();
    return o;
}

TEST(StateChangeReal, Broad36LikeMagnetIntervalIsFoundWithinThreeSeconds) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        const test::HandSweep s = test::broad36_like(seed);
        const auto r = test::hand_sweep(s);
        const auto rep = calibrate(r.x, r.t, options());
        // The premise: one ellipsoid over everything scatters much more than the parts.
        CalibratorOptions whole = options();
        whole.detect_state_change = false;
        const auto all = calibrate(r.x, r.t, whole);
        std::printf("seed %d: whole sigma %.2f uT coverage %.2f, used sigma %.2f uT coverage %.2f, %zu segments:",
                    int(seed), all.sigma_uT, all.coverage, rep.sigma_uT, rep.coverage, rep.segments.size());
        for (const auto& g : rep.segments) std::printf(" [%.2f, %.2f]%s", g.start, g.end, g.used ? "*" : "");
        std::printf("\n");
        EXPECT_GT(all.sigma_uT, 2.0 * rep.sigma_uT);
        ASSERT_TRUE(rep.has_reason("state_change")) << seed << ::testing::PrintToString(rep.reason_codes());
        ASSERT_EQ(rep.segments.size(), 3u) << seed;
        EXPECT_NEAR(rep.segments[0].end, 38.0, 3.0);
        EXPECT_NEAR(rep.segments[1].start, 38.0, 3.0);
        EXPECT_NEAR(rep.segments[1].end, 100.0, 3.0);
        EXPECT_NEAR(rep.segments[2].start, 100.0, 3.0);
        EXPECT_TRUE(rep.segments[1].used);
        for (const auto& why : rep.reasons) {
            if (why.code != "state_change") continue;
            EXPECT_NE(why.sentence.find("longest consistent part, 38."), std::string::npos) << why.sentence;
        }
    }
}

TEST(StateChangeReal, StepsOfTwoToTwentyMicroteslaAreLocatedWithinThreeSeconds) {
    int cases = 0;
    for (double step : {2.0, 5.0, 10.0, 20.0})
        for (double noise : {0.1, 0.5, 1.0, 2.0}) {
            if (step < 5.0 * noise) continue;  // the effect-size floor is ≈ 4σ at f = ½ (state_change.hpp)
            test::HandSweep s;
            s.duration_s = 120;
            s.rate_hz = 50;
            s.noise_uT = noise;
            s.lsb_uT = 0.1;
            s.seed = std::uint64_t(100 * step + 10 * noise);
            s.step_begin_s = 60.0;
            s.step_b_uT = step * Vec3(0.6, -0.64, 0.48);
            const auto r = test::hand_sweep(s);
            const auto rep = calibrate(r.x, r.t, options());
            ASSERT_TRUE(rep.has_reason("state_change")) << step << " uT at " << noise;
            ASSERT_EQ(rep.segments.size(), 2u) << step << " uT at " << noise;
            EXPECT_NEAR(rep.segments[1].start, 60.0, 3.0) << step << " uT at " << noise;
            std::printf("step %4.1f uT at noise %.1f uT: found at %.2f s\n", step, noise, rep.segments[1].start);
            ++cases;
        }
    EXPECT_GE(cases, 10);
}

TEST(StateChangeReal, OneStateHandSweepsAreNeverSplit) {
    int runs = 0;
    for (std::uint64_t seed = 1; seed <= 2; ++seed)
        for (double noise : {0.1, 0.7, 2.0})
            for (double rate : {50.0, 100.0})
                for (double dps : {25.0, 120.0})
                    for (double pull : {0.0, 0.35}) {
                        test::HandSweep s;
                        s.seed = seed * 1000 + runs;
                        s.noise_uT = noise;
                        s.rate_hz = rate;
                        s.hold = rate > 60 ? 2 : 1;
                        s.lsb_uT = 0.1;
                        s.rate_dps = dps;
                        s.tilt_pull = pull;
                        s.A << 1.05, 0.02, 0.0, 0.02, 0.97, -0.01, 0.0, -0.01, 1.0;
                        const auto r = test::hand_sweep(s);
                        const auto segs = find_state_segments(r.x);
                        EXPECT_EQ(segs.size(), 1u) << "seed " << seed << " noise " << noise << " rate " << rate
                                                   << " dps " << dps << " pull " << pull;
                        ++runs;
                    }
    EXPECT_EQ(runs, 48);
}

}  // namespace
}  // namespace magcal

namespace magcal {
namespace {

// tests/data/real/sunsided_hmc5883l: t_s, mx, my, mz in Gauss → µT.
std::vector<Vec3> sunsided(const std::string& recording) {
    std::ifstream in(std::string(MAGCAL_TEST_DATA_DIR) + "/real/sunsided_hmc5883l/set-2/" + recording +
                     "/hmc5883l_mag_derived.csv");
    std::string line;
    std::getline(in, line);
    std::vector<Vec3> x;
    double t, a, b, c;
    char k1, k2, k3;
    while (in >> t >> k1 >> a >> k2 >> b >> k3 >> c) x.emplace_back(100 * a, 100 * b, 100 * c);
    return x;
}

TEST(StateChangeReal, RealOneStateRecordingsAreNotSplit) {
    // Known answer: one distortion state each (SOURCE.md: the same centre in every recording). The
    // roll-and-tilt recording's parts cover 0.28 and 0.34 of the directions: each fits itself but
    // not the other, which split it before each side had to cover coverage_min.
    for (const char* r : {"full-sphere", "roll-and-tilt-at-45-90", "unmoved-with-x-pointing-forward",
                          "unmoved-with-z-pointing-front-and-x-up", "unmoved-with-z-pointing-front-and-y-down"}) {
        const auto x = sunsided(r);
        ASSERT_GT(x.size(), 2000u) << r;
        EXPECT_EQ(find_state_segments(x).size(), 1u) << r;
    }
}

}  // namespace
}  // namespace magcal
