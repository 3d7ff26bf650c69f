// Service commands of interference from current (no acquisition). Known answers: SetLoad refuses NaN, −1 and
// 20000 A (invalid_argument) and keeps the last valid value (12.5 A); mode interference is refused
// (not_allowed, naming the sensor) while a selected sensor has no calibration in force, and starts once
// it has one (CalibrationMode interference); AcceptCalibration with the load never changed is refused
// (not_allowed) and the sweep keeps collecting.
#include <gtest/gtest.h>

#include <cmath>

#include "core/service.hpp"
#include "emulated_platform.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;

TEST(ServiceInterference, SetLoadAndTheModesPreconditions) {
    auto rig = EmulatedRig::paper_like(2, magcal::emu::Phase::Kind::yaw, 90);
    TempDir d;
    Service s(magcald::test::sweep_config(*rig, d / "state"), magcald::test::rig_options(*rig, false));
    s.start();
    EXPECT_EQ(magcald::test::status_code(s.set_load(std::nan(""))), "invalid_argument");
    EXPECT_EQ(magcald::test::status_code(s.set_load(-1)), "invalid_argument");
    EXPECT_EQ(magcald::test::status_code(s.set_load(20000)), "invalid_argument");
    ASSERT_TRUE(s.set_load(12.5));
    EXPECT_EQ(s.set_load(-1).error().message, "the load must be 0 A or more (got -1)");
    EXPECT_EQ(s.load_a(), 12.5);

    CalibrationRequest interference;
    interference.mode = CalibrationMode::interference;
    const magcal::Status refused = s.start_calibration({}, interference);
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, "not_allowed");
    EXPECT_NE(refused.error().message.find("sensor s00 has no calibration in force"), std::string::npos) << refused.error().message;
    for (const std::string& n : s.sensor_names())
        ASSERT_TRUE(s.import_calibration(n, magcald::test::plausible_calibration(*s.config().field_norm_uT), "test", true));
    EXPECT_TRUE(std::isnan(s.sensor("s00")->interference_uT_per_A.x()));   // none yet
    ASSERT_TRUE(s.start_calibration({}, interference));
    EXPECT_EQ(s.manager().calibration_mode, CalibrationMode::interference);
    const magcal::Status early = s.accept_calibration({});
    ASSERT_FALSE(early);
    EXPECT_EQ(early.error().code, "not_allowed");
    EXPECT_EQ(s.manager().calibration_state, SweepState::collecting);
    s.stop();
}
