// Wrong mountings named (lib/heading/mounting_suspect.hpp): the 24 right-angle rotations, the 4× rule, the
// config line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "array_sim.hpp"
#include "heading/mounting_suspect.hpp"

using namespace magcal;
using namespace magcal::test;

namespace {

// A level turn of the platform (one full turn, n samples): the consensus r_t = Rz(ψ)ᵀ f and the sensor's
// calibrated field h_t = Tᵀ r_t + σ·noise for a true mounting T.
struct Pairs {
    std::vector<Vec3> h, r;
};
Pairs level_turn_pairs(const Mat3& truth, double sigma_uT, int n = 360, std::uint32_t seed = 1) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    Pairs p;
    for (int k = 0; k < n; ++k) {
        const double psi = 2 * std::numbers::pi * k / n;
        const Vec3 r = Eigen::AngleAxisd(psi, Vec3::UnitZ()).toRotationMatrix().transpose() * kFieldNed;
        p.r.push_back(r);
        p.h.push_back(truth.transpose() * r + sigma_uT * Vec3(g(rng), g(rng), g(rng)));
    }
    return p;
}

Mat3 rz_deg(double deg) { return Eigen::AngleAxisd(deg * kDeg, Vec3::UnitZ()).toRotationMatrix(); }

}  // namespace

TEST(MountingSuspect, TwentyFourDistinctProperRightAngleRotations) {
    // Known answer: 24 matrices, entries in {0, ±1}, orthonormal, det +1, pairwise different, [0] = I,
    // closed under multiplication (the cube's rotation group).
    const auto& all = right_angle_rotations();
    EXPECT_TRUE(all[0].isIdentity());
    for (std::size_t i = 0; i < all.size(); ++i) {
        EXPECT_TRUE(is_rotation(all[i], 1e-12));
        EXPECT_NEAR(all[i].determinant(), 1.0, 1e-12);
        for (int k = 0; k < 9; ++k) EXPECT_TRUE(all[i](k) == 0 || std::abs(all[i](k)) == 1);
        for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(all[i].isApprox(all[j]));
        for (const Mat3& b : all) {
            bool found = false;
            for (const Mat3& c : all) found = found || (all[i] * b - c).norm() < 1e-12;
            EXPECT_TRUE(found);
        }
    }
}

TEST(MountingSuspect, EachOfTheTwentyFourIsFoundWithAnIdentityConfigured) {
    // Configured identity, true mounting each of the 24, a level turn with σ = 0.4 µT. Known answers: the
    // named mounting is the true one (entries to 1e-12); for the identity nothing is named (determined,
    // not wrong); the ratio is far above 4 (a right-angle error against 0.4 µT of noise).
    for (const Mat3& truth : right_angle_rotations()) {
        const Pairs p = level_turn_pairs(truth, 0.4);
        const MountingSuspect s = suspect_mounting(p.h, p.r, Mat3::Identity());
        ASSERT_TRUE(s.determined) << s.message;
        EXPECT_EQ(s.wrong, !truth.isIdentity()) << s.message;
        EXPECT_LT((s.mounting - truth).cwiseAbs().maxCoeff(), 1e-12) << s.message;
        EXPECT_GT(s.ratio, 100.0);
        EXPECT_NEAR(s.best_rms_uT, 0.4 * std::sqrt(3.0), 0.1);
        EXPECT_EQ(s.samples, 360);
        if (s.wrong) {
            EXPECT_NE(s.message.find(mounting_config_line(truth)), std::string::npos) << s.message;
        }
    }
}

TEST(MountingSuspect, FoundUnderNoiseAndASmallResidualMisalignment) {
    // True mounting = a right-angle error (90° about x, then 180° about z) with a 3° misalignment on top,
    // noise σ = 2 µT (5× an HMC5843). Known answer: the right-angle rotation is still named (ratio ≥ 4).
    const Mat3 right = rz_deg(180) * Eigen::AngleAxisd(90 * kDeg, Vec3::UnitX()).toRotationMatrix();
    const Mat3 truth = right * Eigen::AngleAxisd(3 * kDeg, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    const Pairs p = level_turn_pairs(truth, 2.0, 200, 7);
    const MountingSuspect s = suspect_mounting(p.h, p.r, Mat3::Identity());
    std::printf("%s\n", s.message.c_str());
    ASSERT_TRUE(s.wrong);
    EXPECT_LT((s.mounting - right).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(s.change_deg, rotation_angle_deg(right), 1e-9);
}

TEST(MountingSuspect, TheFourTimesRuleRefusesAmbiguousCases) {
    // Known answers, configured identity, level turn:
    //  45° about z: the identity and Rz(90°) fit equally badly (ratio ≈ 1): nothing named, not "right".
    //  60° about z: see below, ratio 3.73 < 4: nothing named; with a 3.5× rule Rz(90°) would be.
    //  A platform that never turned (one direction, along its z): the four rotations about z fit alike.
    {
        const Pairs p = level_turn_pairs(rz_deg(45), 0.4);
        const MountingSuspect s = suspect_mounting(p.h, p.r, Mat3::Identity());
        EXPECT_FALSE(s.determined) << s.message;
        EXPECT_FALSE(s.wrong);
        EXPECT_LT(s.ratio, 1.1);
    }
    {
        // 60° about z: the best is Rz(90°) (30° away), the identity is 60° away. In the horizontal plane
        // V ∝ sin²(angle/2): sin²30°/sin²15° = 3.73 < 4 (the vertical part is the same for both): refused.
        const Pairs p = level_turn_pairs(rz_deg(60), 0.0);
        const MountingSuspect s = suspect_mounting(p.h, p.r, Mat3::Identity());
        EXPECT_FALSE(s.determined) << s.message;
        EXPECT_NEAR(s.ratio, std::pow(std::sin(30 * kDeg) / std::sin(15 * kDeg), 2), 1e-6);
        // The same with a 3.5× rule passes and names Rz(90°): the rule is what refused it.
        MountingSuspectOptions loose;
        loose.ratio = 3.5;
        const MountingSuspect l = suspect_mounting(p.h, p.r, Mat3::Identity(), loose);
        EXPECT_TRUE(l.wrong);
        EXPECT_LT((l.mounting - rz_deg(90)).cwiseAbs().maxCoeff(), 1e-12);
    }
    {
        std::vector<Vec3> h(100, rz_deg(90).transpose() * Vec3(0, 0, 50)), r(100, Vec3(0, 0, 50));
        const MountingSuspect s = suspect_mounting(h, r, Mat3::Identity());
        EXPECT_FALSE(s.determined) << s.message;
        EXPECT_FALSE(s.wrong);
    }
}

TEST(MountingSuspect, NonRightAngleConfiguredMountingChipTurnedOnItsBoard) {
    // Configured as the paper's vertical ring (Ry(30°)·Rx(90°), not a right angle); the chip is really
    // turned 180° about its own x on the board: truth = M_c·Rx(180°). Known answer: that truth (1e-12).
    const Mat3 mc = Eigen::AngleAxisd(30 * kDeg, Vec3::UnitY()).toRotationMatrix() * rotation_from_rpy_deg(Vec3(90, 0, 0));
    const Mat3 truth = mc * Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitX()).toRotationMatrix();
    const Pairs p = level_turn_pairs(truth, 0.4);
    const MountingSuspect s = suspect_mounting(p.h, p.r, mc);
    ASSERT_TRUE(s.wrong) << s.message;
    EXPECT_LT((s.mounting - truth).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(s.change_deg, 180.0, 1e-6);
    const MountingSuspect right = suspect_mounting(level_turn_pairs(mc, 0.4).h, p.r, mc);
    EXPECT_TRUE(right.determined);
    EXPECT_FALSE(right.wrong);
}

TEST(MountingSuspect, NinetyDegreesAboutZFromTheArrayAndFromTheAlignment) {
    // The scenario of test_array_heading's NinetyDegreeMountingError: sensor 7 of the calibrated screw array
    // is configured as its true mounting turned by 90° about the platform's z. Known answer, from the real
    // pipeline (ALS calibrations, the array consensus of the others, estimate_alignment): the mounting
    // named is the true one, paper_mountings()[7] (1e-9); every other sensor: the configured one is right.
    const auto& c = calibrated();
    auto sensors = c.sensors;
    const Mat3 truth = paper_mountings()[7];
    sensors[7].mounting = rz_deg(90) * truth;
    sensors[7].alignment = Mat3::Identity();
    const auto turn = level_turn(c.truths, 600, 36.0, 12);
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kFieldNed));
    std::vector<std::vector<Vec3>> h(12), r(12);
    for (const auto& f : turn) {
        const auto rd = readings(sensors, f);
        const ArrayHeading a = est.estimate(rd);
        for (std::size_t i = 0; i < 12; ++i) {
            h[i].push_back(rd[i].field_sensor_uT);
            // the others' consensus: the array's, which rejected sensor 7 (test_array_heading)
            r[i].push_back(sensors[i].alignment.transpose() * a.field_platform_uT);
        }
    }
    for (std::size_t i = 0; i < 12; ++i) {
        const MountingSuspect s = suspect_mounting(h[i], r[i], sensors[i].mounting);
        ASSERT_TRUE(s.determined) << i << ": " << s.message;
        EXPECT_EQ(s.wrong, i == 7) << i << ": " << s.message;
        if (i == 7) {
            std::printf("%s\n", s.message.c_str());
            EXPECT_LT((s.mounting - truth).cwiseAbs().maxCoeff(), 1e-9);
        }
    }

    auto vectors = platform_vectors(sensors, turn);
    for (auto& row : vectors)
        for (std::size_t i = 0; i < sensors.size(); ++i) row[i] = sensors[i].alignment * row[i];
    const AlignmentResult al = estimate_alignment(vectors);
    ASSERT_TRUE(al.sensors[7].gross_error);
    const MountingSuspect s = suspect_mounting_from_alignment(al.sensors[7].rotation, sensors[7].mounting);
    ASSERT_TRUE(s.wrong) << s.message;
    EXPECT_LT((s.mounting - truth).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_GT(s.ratio, 4.0);
    const MountingSuspect ok = suspect_mounting_from_alignment(al.sensors[0].rotation, sensors[0].mounting);
    EXPECT_TRUE(ok.determined);
    EXPECT_FALSE(ok.wrong);
}

TEST(MountingSuspect, ConfigLine) {
    // Known answers: the exact TOML line of config/README.md's `mounting` key (rows of the matrix).
    EXPECT_EQ(mounting_config_line(rz_deg(90)), "mounting = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]");
    EXPECT_EQ(mounting_config_line(-Mat3::Identity() + 2 * Vec3::UnitZ() * Vec3::UnitZ().transpose()),
              "mounting = [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]");
    EXPECT_EQ(mounting_config_line(rz_deg(60)),
              "mounting = [[0.5, -0.866025404, 0], [0.866025404, 0.5, 0], [0, 0, 1]]");
}
