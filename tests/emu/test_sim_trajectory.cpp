// Trajectories: sphere coverage of the sweep, turn rates, yaw wrap, still attitudes, phases.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "emulation/trajectory.hpp"

namespace magcal::emu {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
const Vec3 kCalgaryField{15.85, 3.75, 52.66};   // WMM2025 at 51.08 N, 114.13 W, 1100 m, 2026-12-12 (µT)

// Fraction of an equal-area grid (nz bands uniform in z × 2nz azimuth sectors) that the field
// direction seen by a sensor with `mounting` visits within `seconds`.
double coverage(const Trajectory& path, const Vec3& field, const Mat3& mounting, double seconds, int nz) {
    const int na = 2 * nz;
    std::vector<char> hit(static_cast<std::size_t>(nz * na), 0);
    for (double t = 0; t <= seconds; t += 0.02) {
        const Vec3 d = (mounting.transpose() * (path.attitude(t).toRotationMatrix().transpose() * field)).normalized();
        const int iz = std::min(nz - 1, static_cast<int>((d.z() + 1.0) / 2.0 * nz));
        const double az = std::atan2(d.y(), d.x()) + std::numbers::pi;
        const int ia = std::min(na - 1, static_cast<int>(az / (2 * std::numbers::pi) * na));
        hit[static_cast<std::size_t>(iz * na + ia)] = 1;
    }
    int n = 0;
    for (char h : hit) n += h;
    return static_cast<double>(n) / (nz * na);
}

Vec3 axis_in_ned(const Quat& q, const Vec3& body_axis) { return q * body_axis; }

// Known answer: the spiral covers the sphere at ~9.5° spacing in ~114 s, so every cell of a 128-cell
// equal-area grid (~18° cells) is visited within 120 s, for any seed and any sensor mounting.
TEST(SimTrajectory, SweepCoversSphereWithin120s) {
    const Mat3 tilted = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    for (std::uint64_t seed : {1u, 2u, 7u, 42u}) {
        const auto path = make_sweep(60.0, seed, kCalgaryField);
        EXPECT_GE(coverage(*path, kCalgaryField, Mat3::Identity(), 120.0, 8), 0.95) << "seed " << seed;
        EXPECT_GE(coverage(*path, kCalgaryField, tilted, 120.0, 8), 0.95) << "seed " << seed;
        // Half the time covers clearly less: the test can tell a sweep from a complete one.
        EXPECT_LT(coverage(*path, kCalgaryField, Mat3::Identity(), 20.0, 8), 0.6) << "seed " << seed;
    }
    // A horizontal field works as well when the sweep is told the field.
    const Vec3 horizontal(20, -20, 5);
    EXPECT_GE(coverage(*make_sweep(60.0, 3, horizontal), horizontal, Mat3::Identity(), 120.0, 8), 0.95);
}

// Known answer: the body angular velocity has the constant norm rate_dps (60 °/s): finite differences
// over 20 ms stay within 1% of 60 °/s.
TEST(SimTrajectory, SweepTurnsAtRate) {
    const auto path = make_sweep(60.0, 5, kCalgaryField);
    const double dt = 0.02;
    for (double t = 0; t < 100; t += 0.37) {
        const double rate = path->attitude(t).angularDistance(path->attitude(t + dt)) / dt / kRadPerDeg;
        EXPECT_NEAR(rate, 60.0, 0.6) << "t " << t;
    }
}

// Known answer: the same seed gives the same attitude (any process, any order of calls); another
// seed gives another path.
TEST(SimTrajectory, SweepIsDeterministicPerSeed) {
    const auto a = make_sweep(60.0, 11, kCalgaryField);
    const auto b = make_sweep(60.0, 11, kCalgaryField);
    const auto c = make_sweep(60.0, 12, kCalgaryField);
    const Quat late = a->attitude(1234.5);
    EXPECT_EQ(a->attitude(37.3).coeffs(), b->attitude(37.3).coeffs());
    EXPECT_EQ(late.coeffs(), b->attitude(1234.5).coeffs());
    EXPECT_GT(a->attitude(37.3).angularDistance(c->attitude(37.3)), 1e-3);
}

// Known answer: yaw0 = 10°, 30 °/s → yaw 70° at t = 2 s (x axis to (cos70°, sin70°, 0) in NED), and
// 370° ≡ 10° at t = 12 s; z stays down (level).
TEST(SimTrajectory, YawRateAndWrap) {
    const auto path = make_yaw(30.0, 10.0);
    const Vec3 x2 = axis_in_ned(path->attitude(2.0), Vec3::UnitX());
    EXPECT_NEAR(x2.x(), std::cos(70 * kRadPerDeg), 1e-12);
    EXPECT_NEAR(x2.y(), std::sin(70 * kRadPerDeg), 1e-12);
    EXPECT_NEAR(x2.z(), 0.0, 1e-12);
    EXPECT_NEAR(path->attitude(12.0).angularDistance(path->attitude(0.0)), 0.0, 1e-9);
    EXPECT_NEAR((axis_in_ned(path->attitude(5.5), Vec3::UnitZ()) - Vec3::UnitZ()).norm(), 0.0, 1e-12);
    // After a day the wrap keeps precision: 86400 s · 30 °/s is a whole number of turns.
    EXPECT_NEAR(path->attitude(86400.0).angularDistance(path->attitude(0.0)), 0.0, 1e-9);
}

// Known answers for the aerospace ZYX convention (platform → NED).
TEST(SimTrajectory, RpyConventionAndStill) {
    EXPECT_NEAR((rpy_deg_to_quat({0, 0, 90}) * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-12);   // yaw 90: nose east
    EXPECT_NEAR((rpy_deg_to_quat({0, 30, 0}) * Vec3::UnitX() - Vec3(std::cos(30 * kRadPerDeg), 0, -std::sin(30 * kRadPerDeg))).norm(),
                0.0, 1e-12);                                                                           // pitch up: nose up (−z)
    EXPECT_NEAR((rpy_deg_to_quat({90, 0, 0}) * Vec3::UnitY() - Vec3::UnitZ()).norm(), 0.0, 1e-12);   // roll 90: right wing down
    const auto still = make_still({5, -10, 200});
    EXPECT_EQ(still->attitude(0.0).coeffs(), still->attitude(999.0).coeffs());
    EXPECT_NEAR(still->attitude(3.0).angularDistance(rpy_deg_to_quat({5, -10, 200})), 0.0, 1e-12);
}

// Known answers: still for 5 s at yaw 30°, then yaw turns at 10 °/s from yaw 0 for 10 s, then a sweep
// that starts where the yaw phase ended (yaw 100°) and runs forever, at 60 °/s after its blend.
TEST(SimTrajectory, PhasesRunInOrderAndSweepStartsContinuously) {
    std::vector<Phase> phases(3);
    phases[0] = {Phase::Kind::still, 5.0, 0.0, Vec3(0, 0, 30)};
    phases[1] = {Phase::Kind::yaw, 10.0, 10.0, Vec3(0, 0, 0)};
    phases[2] = {Phase::Kind::sweep, 20.0, 60.0, Vec3::Zero()};
    const auto path = make_phases(phases, 9, kCalgaryField);
    EXPECT_NEAR(path->attitude(2.0).angularDistance(rpy_deg_to_quat({0, 0, 30})), 0.0, 1e-12);
    EXPECT_NEAR(path->attitude(8.0).angularDistance(rpy_deg_to_quat({0, 0, 30})), 0.0, 1e-9);   // 3 s · 10 °/s
    EXPECT_NEAR(path->attitude(15.0).angularDistance(rpy_deg_to_quat({0, 0, 100})), 0.0, 1e-9);
    EXPECT_LT(path->attitude(15.0 - 1e-6).angularDistance(path->attitude(15.0 + 1e-6)), 1e-4);   // continuous
    double max_rate = 0;
    for (double t = 15.0; t < 200.0; t += 0.05)   // the last phase continues forever, never jumps
        max_rate = std::max(max_rate, path->attitude(t).angularDistance(path->attitude(t + 0.01)) / 0.01 / kRadPerDeg);
    EXPECT_LT(max_rate, 2.6 * 60.0);
    EXPECT_NEAR(path->attitude(150.0).angularDistance(path->attitude(150.02)) / 0.02 / kRadPerDeg, 60.0, 0.6);
}

}  // namespace
}  // namespace magcal::emu
