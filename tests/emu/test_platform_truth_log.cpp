// Truth log CSV: header, known-answer rows, round trip of the attitude angles.
#include <gtest/gtest.h>

#include <sstream>

#include "emulation/truth_log.hpp"

namespace magcal::emu {
namespace {

EmulationConfig two_sensors(const Vec3& attitude_deg) {
    EmulationConfig c;
    c.phases = {Phase{Phase::Kind::still, 0, 0, attitude_deg}};
    c.field_ned_uT = Vec3(16.0, 4.0, 52.0);
    EmulatedBus bus;
    EmulatedSensor a, b;
    a.name = "a";
    b.name = "b";
    b.address = 0x1f;
    b.mounting = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();   // b's x along platform y
    bus.sensors = {a, b};
    c.buses.push_back(bus);
    return c;
}

// Known answer: 11 attitude/platform columns plus 3 per sensor, named after the sensors.
TEST(PlatformTruthLog, HeaderNamesEveryColumn) {
    const Platform p(two_sensors(Vec3::Zero()));
    EXPECT_EQ(TruthLogWriter(p).header(),
              "t_s,roll_deg,pitch_deg,yaw_deg,qw,qx,qy,qz,platform_x_uT,platform_y_uT,platform_z_uT,"
              "a_x_uT,a_y_uT,a_z_uT,b_x_uT,b_y_uT,b_z_uT\n");
}

// Known answer: platform still at yaw 90° (nose east) in the field (16, 4, 52) µT NED: the platform
// frame sees (E, −N, D) = (4, −16, 52); sensor a (identity) the same; sensor b (turned 90° about z)
// sees (−16, −4, 52). The quaternion is (cos 45°, 0, 0, sin 45°).
TEST(PlatformTruthLog, RowHasKnownValues) {
    const Platform p(two_sensors(Vec3(0, 0, 90)));
    std::ostringstream out;
    TruthLogWriter w(p);
    w.write_header(out);
    w.write_row(out, 2.5);
    EXPECT_EQ(out.str().substr(out.str().find('\n') + 1),
              "2.5000,0.0000,0.0000,90.0000,0.707106781,0.000000000,0.000000000,0.707106781,"
              "4.00000,-16.00000,52.00000,4.00000,-16.00000,52.00000,-16.00000,-4.00000,52.00000\n");
}

// Known answer: quat_to_rpy_deg inverts rpy_deg_to_quat for angles inside its ranges.
TEST(PlatformTruthLog, AttitudeAnglesRoundTrip) {
    for (const Vec3& rpy : {Vec3(10, -20, 30), Vec3(-170, 80, -95), Vec3(45, -89, 179)})
        EXPECT_NEAR((quat_to_rpy_deg(rpy_deg_to_quat(rpy)) - rpy).norm(), 0.0, 1e-9) << rpy.transpose();
}

}  // namespace
}  // namespace magcal::emu
