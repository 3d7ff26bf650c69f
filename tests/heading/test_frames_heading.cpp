// Known answers: rotations by hand, headings of hand-made vectors in every quadrant and at the 0/360
// wrap, and tilt-compensated headings against the simulator's true attitude.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "array_sim.hpp"
#include "heading/frames.hpp"
#include "heading/heading.hpp"

using namespace magcal;

namespace {
Vec3 level_field(double psi_deg, double h = 17.0, double z = 52.9) {
    return {h * std::cos(psi_deg * kDeg), -h * std::sin(psi_deg * kDeg), z};   // frames.hpp, E = 0
}
}  // namespace

TEST(Frames, RpyMountingTurnsSensorXToPlatformRight) {
    // Yaw +90°: the sensor's x axis points to the platform's right (+y).
    EXPECT_TRUE((rotation_from_rpy_deg(Vec3(0, 0, 90)) * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-12));
    // Roll +90°: the sensor's y axis points down (+z).
    EXPECT_TRUE((rotation_from_rpy_deg(Vec3(90, 0, 0)) * Vec3::UnitY()).isApprox(Vec3::UnitZ(), 1e-12));
    EXPECT_TRUE(is_rotation(rotation_from_rpy_deg(Vec3(12, -40, 170))));
}

TEST(Frames, RotationChecks) {
    EXPECT_TRUE(is_rotation(Mat3::Identity()));
    EXPECT_FALSE(is_rotation(Vec3(1, 1, -1).asDiagonal().toDenseMatrix()));   // a reflection
    EXPECT_FALSE(is_rotation(1.01 * Mat3::Identity()));
    Mat3 typed;   // Rz(30°) typed with three decimals
    typed << 0.866, -0.5, 0, 0.5, 0.866, 0, 0, 0, 1;
    EXPECT_FALSE(is_rotation(typed));
    const Mat3 r = nearest_rotation(typed);
    EXPECT_TRUE(is_rotation(r, 1e-12));
    EXPECT_NEAR(rotation_angle_deg(r), 30.0, 0.01);
    EXPECT_NEAR(rotation_angle_deg(Eigen::AngleAxisd(0.3 * kDeg, Vec3(1, 2, 3).normalized()).toRotationMatrix()), 0.3,
                1e-9);
    EXPECT_NEAR(rotation_angle_deg(Eigen::AngleAxisd(179.9 * kDeg, Vec3::UnitX()).toRotationMatrix()), 179.9, 1e-6);
}

TEST(Frames, LevellingRotationMapsGravityToDown) {
    for (const Vec3& g : {Vec3(0, 0, 9.81), Vec3(1, -2, 9), Vec3(-5, 5, 2), Vec3(0.3, 0.1, -9)}) {
        const Vec3 lg = levelling_rotation(g) * g;
        EXPECT_NEAR(lg.x(), 0.0, 1e-12);
        EXPECT_NEAR(lg.y(), 0.0, 1e-12);
        EXPECT_NEAR(lg.z(), g.norm(), 1e-12);
    }
}

TEST(Heading, WrapTo0_360And180) {
    EXPECT_EQ(wrap_360(0.0), 0.0);
    EXPECT_EQ(wrap_360(360.0), 0.0);
    EXPECT_EQ(wrap_360(-1e-15), 0.0);   // would round to 360.0
    EXPECT_DOUBLE_EQ(wrap_360(-90.0), 270.0);
    EXPECT_DOUBLE_EQ(wrap_360(720.5), 0.5);
    EXPECT_DOUBLE_EQ(wrap_180(190.0), -170.0);
    EXPECT_DOUBLE_EQ(wrap_180(-180.0), 180.0);
    EXPECT_TRUE(std::isnan(wrap_360(kNaN)));
}

TEST(Heading, LevelHeadingInEveryQuadrantAndAtTheWrap) {
    for (double psi : {0.0, 0.05, 30.0, 89.99, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0, 359.95}) {
        const double got = magnetic_heading_level(level_field(psi));
        EXPECT_NEAR(wrap_180(got - psi), 0.0, 1e-9) << psi;
        EXPECT_GE(got, 0.0);
        EXPECT_LT(got, 360.0);
    }
    EXPECT_TRUE(std::isnan(magnetic_heading_level(Vec3(0, 0, 50))));   // field straight down: undefined
}

TEST(Heading, DeclinationIsAddedEastPositive) {
    // A platform pointing to TRUE north sees the simulator's field (16.5, 4.0, 52.9) µT as is: the field
    // points 13.627° east of it, so the magnetic heading is 360 − 13.627 = 346.373° and true = 0°.
    const double d = test::declination_deg(test::kFieldNed);
    EXPECT_NEAR(d, 13.62699, 1e-4);   // atan(4.0 / 16.5)
    const double mag = magnetic_heading_level(test::kFieldNed);
    EXPECT_NEAR(mag, 360.0 - d, 1e-9);
    EXPECT_NEAR(wrap_180(true_heading(mag, d)), 0.0, 1e-9);
    EXPECT_DOUBLE_EQ(true_heading(350.0, 13.0), 3.0);
    EXPECT_DOUBLE_EQ(true_heading(5.0, -10.0), 355.0);   // west declination
}

TEST(Heading, TiltCompensatedMatchesSimulatorTruthOnASmoothPath) {
    // Exact data (no noise, identity calibration) along the simulator's smooth random rotation path: the
    // tilt-compensated heading + D must equal the true yaw; the level formula must not (the path tilts).
    emu::SensorTruth t;
    emu::SimOptions o;
    o.samples = 4000;
    o.seed = 11;
    o.orientations = emu::Orientations::smooth;
    const double d = test::declination_deg(o.field_ned_uT);
    int finite = 0, quadrants[4] = {0, 0, 0, 0};
    double worst = 0, worst_level = 0;
    for (const auto& s : emu::simulate(o, t)) {
        const Vec3 g = test::gravity_platform(s.attitude);
        if (std::abs(g.x()) > std::sin(80 * kDeg)) continue;   // within 10° of vertical: ill-conditioned
        const double mag = magnetic_heading_tilted(s.true_sensor_uT, g);
        ASSERT_TRUE(std::isfinite(mag));
        ++finite;
        const double truth = test::true_yaw_deg(s.attitude);
        worst = std::max(worst, std::abs(wrap_180(true_heading(mag, d) - truth)));
        worst_level = std::max(worst_level, std::abs(wrap_180(magnetic_heading_level(s.true_sensor_uT) + d - truth)));
        ++quadrants[static_cast<int>(truth / 90.0) % 4];
        EXPECT_NEAR(dip_angle_deg(s.true_sensor_uT, g), std::atan2(52.9, std::hypot(16.5, 4.0)) / kDeg, 1e-9);
    }
    EXPECT_GT(finite, 3000);
    for (int q : quadrants) EXPECT_GT(q, 300);
    EXPECT_LT(worst, 1e-8);
    EXPECT_GT(worst_level, 20.0);
}

TEST(Heading, GimbalLockAndZeroGravityAreUndefined) {
    EXPECT_TRUE(std::isnan(magnetic_heading_tilted(level_field(10), Vec3(9.81, 0, 0))));   // nose down
    EXPECT_TRUE(std::isnan(magnetic_heading_tilted(level_field(10), Vec3::Zero())));
    EXPECT_FALSE(std::isnan(magnetic_heading_tilted(level_field(10), Vec3(9.0, 0, 1.0))));   // 84° pitch
}

TEST(Heading, JacobianMatchesNumericalDerivative) {
    const Vec3 g(1.5, -2.0, 9.3);
    for (const Vec3* grav : {static_cast<const Vec3*>(nullptr), &g}) {
        for (double psi : {10.0, 100.0, 200.0, 300.0}) {
            const Vec3 h = level_field(psi) + Vec3(0.7, -1.1, 0.4);
            const auto f = [&](const Vec3& v) {
                return grav ? magnetic_heading_tilted(v, *grav) : magnetic_heading_level(v);
            };
            const Eigen::RowVector3d j = heading_jacobian(h, grav);
            for (int a = 0; a < 3; ++a) {
                const double e = 1e-5;
                const Vec3 dv = Vec3::Unit(a) * e;
                const double num = wrap_180(f(h + dv) - f(h - dv)) * kDeg / (2 * e);
                EXPECT_NEAR(j(a), num, 1e-7) << psi << " axis " << a;
            }
        }
    }
}
