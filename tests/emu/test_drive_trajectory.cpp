// trajectory = "drive": a level vehicle on straight legs and turns, seeded; its true course, speed and
// position (Platform::motion, the truth log's extra columns) agree with its attitude.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "emulation/emulation_config.hpp"
#include "emulation/platform.hpp"
#include "emulation/trajectory.hpp"
#include "emulation/truth_log.hpp"

namespace magcal::emu {
namespace {

constexpr double kDriveDeg = std::numbers::pi / 180.0;

double drive_wrap180(double d) { return std::remainder(d, 360.0); }

// Known answers: starts level at yaw0 = 30°, course 30°, 12 m/s; the first leg is a straight line.
TEST(DriveTrajectory, StartsAtYaw0OnAStraightLeg) {
    auto d = make_drive(DriveOptions{}, 7, 30.0);
    const Vec3 rpy = quat_to_rpy_deg(d->attitude(0.0));
    EXPECT_NEAR(rpy.x(), 0.0, 1e-9);
    EXPECT_NEAR(rpy.y(), 0.0, 1e-9);
    EXPECT_NEAR(rpy.z(), 30.0, 1e-9);
    const Motion m = d->motion(5.0);   // the first leg lasts at least 0.5·15 s
    EXPECT_NEAR(m.course_deg, 30.0, 1e-9);
    EXPECT_EQ(m.speed_mps, 12.0);
    EXPECT_NEAR(m.north_m, 60.0 * std::cos(30 * kDriveDeg), 1e-9);
    EXPECT_NEAR(m.east_m, 60.0 * std::sin(30 * kDriveDeg), 1e-9);
}

// Known answers over 2 h: the heading is the course and always level; it moves at 0 or ±turn_dps
// (12 °/s); the straight legs last 15 s on average (uniform in [7.5, 22.5] s: mean within 1 s of 15
// over ~200 legs); turns are 30..150°; the position moves 12 m/s along the course (a continuous path).
TEST(DriveTrajectory, LegsTurnsAndAPathAlongTheCourse) {
    auto d = make_drive(DriveOptions{12.0, 15.0, 12.0}, 11, 0.0);
    const double dt = 0.05;
    double leg_start = 0, legs_total = 0, turn_deg = 0;
    int legs = 0, turns = 0;
    bool turning = false;
    Motion prev = d->motion(0.0);
    for (double t = dt; t < 7200.0; t += dt) {
        const Motion m = d->motion(t);
        const double yaw = quat_to_rpy_deg(d->attitude(t)).z();
        ASSERT_NEAR(drive_wrap180(yaw - m.course_deg), 0.0, 1e-6) << t;
        const double rate = drive_wrap180(m.course_deg - prev.course_deg) / dt;
        // A sample that straddles a leg/turn boundary has a rate between 0 and 12.
        ASSERT_LE(std::abs(rate), 12.0 + 1e-6) << t;
        const double step = std::hypot(m.north_m - prev.north_m, m.east_m - prev.east_m);
        ASSERT_NEAR(step, 12.0 * dt, 1e-3) << t;   // chord of an arc of radius 57 m: 0.6 m, error < 1e-4
        const double mid = (prev.course_deg + drive_wrap180(m.course_deg - prev.course_deg) / 2) * kDriveDeg;
        ASSERT_NEAR((m.north_m - prev.north_m) * std::sin(mid) - (m.east_m - prev.east_m) * std::cos(mid), 0.0, 2e-3) << t;   // exact on a leg or an arc; a straddling step is off by < 1 mm
        const bool now_turning = std::abs(rate) > 6.0;
        if (now_turning && !turning) {
            legs_total += t - leg_start;
            ++legs;
            turn_deg = 0;
        }
        if (now_turning) turn_deg += std::abs(rate) * dt;
        if (!now_turning && turning) {
            leg_start = t;
            ++turns;
            EXPECT_GT(turn_deg, 29.0);
            EXPECT_LT(turn_deg, 151.0);
        }
        turning = now_turning;
        prev = m;
    }
    ASSERT_GT(legs, 150);
    EXPECT_NEAR(legs_total / legs, 15.0, 1.0);
    EXPECT_GT(turns, 150);
}

// Known answers: the same seed gives the same path; another seed another one.
TEST(DriveTrajectory, Seeded) {
    auto a = make_drive(DriveOptions{}, 3, 0.0), b = make_drive(DriveOptions{}, 3, 0.0), c = make_drive(DriveOptions{}, 4, 0.0);
    EXPECT_EQ(a->motion(600.0).north_m, b->motion(600.0).north_m);
    EXPECT_NE(a->motion(600.0).north_m, c->motion(600.0).north_m);
}

// Known answers: the keys reach the trajectory ([platform] and a phase), the truth log gets the motion
// columns and its yaw is the course.
TEST(DriveTrajectory, ConfigKeysAndTruthLog) {
    auto c = parse_emulation(R"(
[platform]
trajectory = "drive"
speed_mps = 20
leg_s = 30
turn_dps = 6
attitude_deg = [0, 0, 90]
[[bus]]
number = 1
[[bus.sensor]]
name = "a"
)", "drive.toml");
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->phases[0].kind, Phase::Kind::drive);
    EXPECT_EQ(c->phases[0].drive.speed_mps, 20.0);
    EXPECT_EQ(c->phases[0].drive.leg_s, 30.0);
    EXPECT_EQ(c->phases[0].drive.turn_dps, 6.0);
    const Platform p(c.value());
    EXPECT_TRUE(p.moves());
    const Motion m = p.motion(10.0);   // first leg (>= 15 s), east at 20 m/s
    EXPECT_NEAR(m.course_deg, 90.0, 1e-9);
    EXPECT_NEAR(m.east_m, 200.0, 1e-9);
    TruthLogWriter w(p);
    EXPECT_NE(w.header().find(",a_z_uT,north_m,east_m,speed_mps,course_deg\n"), std::string::npos);
    EXPECT_NE(w.row(10.0).find(",200.000,20.000,90.0000\n"), std::string::npos) << w.row(10.0);

    auto phased = parse_emulation(R"(
[[platform.phase]]
trajectory = "still"
seconds = 10
[[platform.phase]]
trajectory = "drive"
speed_mps = 5
[[bus]]
number = 1
)", "drive.toml");
    ASSERT_TRUE(phased.ok()) << phased.error().message;
    const Platform q(phased.value());
    EXPECT_EQ(q.motion(5.0).speed_mps, 0.0);
    EXPECT_NEAR(q.motion(12.0).north_m, 10.0, 1e-9);   // 2 s at 5 m/s north

    auto bad = parse_emulation("[platform]\ntrajectory = \"drive\"\nspeed_mps = 0\n[[bus]]\nnumber = 1\n", "d.toml");
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().message, "d.toml:3: platform.speed_mps: expected a number > 0");
    auto bad2 = parse_emulation("[[platform.phase]]\ntrajectory = \"drive\"\nleg = 3\n[[bus]]\nnumber = 1\n", "d.toml");
    ASSERT_FALSE(bad2.ok());
    EXPECT_EQ(bad2.error().message.substr(0, 37), "d.toml:3: platform.phase.leg: unknown");
}

}  // namespace
}  // namespace magcal::emu
