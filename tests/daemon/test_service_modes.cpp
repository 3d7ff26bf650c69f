// magcald::Service in mode level on emulated hardware turning level at 90 °/s: StartCalibrationWithOptions'
// request reaches the session, the result names its mode and what it determined, a force-accepted level
// calibration is stored with its mode and survives a restart; unknown modes and heading_deg outside
// mode heading are invalid_argument; mode heading without a model field is refused.
#include <gtest/gtest.h>
#include <poll.h>

#include <algorithm>
#include <chrono>
#include <functional>

#include "core/service.hpp"
#include "emulated_platform.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;

namespace {

void run_until(Service& s, const std::function<bool()>& done, double limit_s = 60) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
    while (std::chrono::steady_clock::now() < end) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 100);
        s.process();
        if (done()) return;
    }
}

}  // namespace

TEST(ServiceModes, LevelRequestCalibratesStoresItsModeAndRefusesBadRequests) {
    auto rig = EmulatedRig::paper_like(1, magcal::emu::Phase::Kind::yaw, 90);
    TempDir d;
    Config c;
    c.field_norm_uT = rig->emulation.field_ned_uT.norm();   // no [location]: no inclination, bz not determined
    c.daemon.state_dir = (d / "state").string();
    c.sensors = rig->sensors;
    c.calibration.min_samples = 300;
    c.calibration.timeout_s = 40;
    ServiceOptions o;
    o.bus_factory = rig->factory;
    {
        Service s(c, o);
        s.start();
        CalibrationRequest bad;
        bad.mode = "upside";
        EXPECT_EQ(s.start_calibration({}, bad).error().code, "invalid_argument");
        bad.mode = "level";
        bad.heading_deg = 90;
        EXPECT_EQ(s.start_calibration({}, bad).error().code, "invalid_argument");
        CalibrationRequest heading;
        heading.mode = "heading";
        EXPECT_EQ(s.start_calibration({}, heading).error().code, "invalid_argument");   // no model field
        CalibrationRequest level;
        level.mode = "level";
        ASSERT_TRUE(s.start_calibration({}, level));
        EXPECT_EQ(s.manager().calibration_mode, "level");
        run_until(s, [&] { return s.manager().calibration_state != "collecting"; });
        ASSERT_EQ(s.manager().calibration_state, "fitted") << s.manager().calibration_failure;
        auto v = s.sensor("s00");
        EXPECT_EQ(v->calibration_mode, "level");
        EXPECT_TRUE(std::find(v->determined.begin(), v->determined.end(), "a_xy") != v->determined.end());
        EXPECT_TRUE(std::find(v->determined.begin(), v->determined.end(), "bz") == v->determined.end());
        EXPECT_FALSE(v->deviation.before.empty());
        EXPECT_NE(v->verdict, magcal::Verdict::rejected) << ::testing::PrintToString(v->reasons);
        ASSERT_TRUE(s.accept_calibration({}, true));
        s.stop();
    }
    Service again(c, o);
    EXPECT_TRUE(again.start().empty());
    auto v = again.sensor("s00");
    EXPECT_TRUE(v->calibrated);
    EXPECT_EQ(v->calibration_mode, "level");
    EXPECT_FALSE(v->determined.empty());
    EXPECT_EQ(v->deviation.before.size(), 24u);
}
