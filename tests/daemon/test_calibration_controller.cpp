// CalibrationController::allow, the one place that refuses a command the sweep's state does not permit.
// Known answers: the D-Bus error each command gets in each state (idle, collecting, cancelled), as
// dbus/org.magcald.Manager1.xml documents them.
#include <gtest/gtest.h>

#include "core/calibration_controller.hpp"

using namespace magcald;
using Command = CalibrationController::Command;

namespace {

std::string code(const magcal::Status& st) { return st ? std::string("ok") : st.error().code; }

SensorConfig sensor(const std::string& name) {
    SensorConfig c;
    c.name = name;
    return c;
}

}  // namespace

TEST(CalibrationController, IdleAllowsOnlyAStartAndChanges) {
    CalibrationController c;
    EXPECT_EQ(code(c.allow(Command::start)), "ok");
    EXPECT_EQ(code(c.allow(Command::next_heading)), "not_running");
    EXPECT_EQ(code(c.allow(Command::cancel)), "not_running");
    EXPECT_EQ(code(c.allow(Command::accept)), "not_running");
    EXPECT_EQ(code(c.allow(Command::import_calibration, "s00")), "ok");
    EXPECT_EQ(code(c.allow(Command::reconfigure, "s00")), "ok");
    EXPECT_FALSE(c.collecting());
    EXPECT_TRUE(c.report().empty());
    const auto samples = c.samples("s00");
    ASSERT_FALSE(samples);
    EXPECT_EQ(samples.error().code, "not_running");
}

TEST(CalibrationController, ACollectingSweepRefusesWhatWouldDisturbIt) {
    CalibrationController c;
    SweepOptions o;
    o.field_norm_uT = 50;
    c.start({SweepSensor{"s00"}}, o, {{"s00", identity_of(sensor("s00"))}}, std::nullopt, std::nullopt, 0);
    EXPECT_TRUE(c.collecting());
    EXPECT_TRUE(c.collecting("s00"));
    EXPECT_FALSE(c.collecting("s01"));
    EXPECT_EQ(code(c.allow(Command::start)), "already_running");
    EXPECT_EQ(code(c.allow(Command::next_heading)), "ok");
    EXPECT_EQ(code(c.allow(Command::cancel)), "ok");
    const magcal::Status accept = c.allow(Command::accept);
    EXPECT_EQ(code(accept), "not_running");
    EXPECT_NE(accept.error().message.find("still collecting"), std::string::npos);
    EXPECT_EQ(code(c.allow(Command::import_calibration, "s00")), "already_running");
    EXPECT_EQ(code(c.allow(Command::import_calibration, "s01")), "ok");
    EXPECT_EQ(code(c.allow(Command::reconfigure, "s00")), "invalid_argument");
    EXPECT_EQ(code(c.allow(Command::reconfigure, "s01")), "ok");
    EXPECT_TRUE(c.progress_of("s00").has_value());
    EXPECT_EQ(c.pending_result("s00"), nullptr);   // nothing finished yet
    // Mode sphere takes no heading holds: the session refuses, the controller let it through.
    EXPECT_EQ(code(c.next_heading(90)), "not_allowed");

    ASSERT_EQ(code(c.cancel()), "ok");
    EXPECT_FALSE(c.collecting());
    EXPECT_EQ(code(c.allow(Command::cancel)), "not_running");
    EXPECT_EQ(code(c.allow(Command::accept)), "not_running");
    EXPECT_EQ(code(c.allow(Command::start)), "ok");
    EXPECT_EQ(c.pending_result("s00"), nullptr);   // a cancelled sweep's results are not shown
    ManagerView m;
    c.fill(m);
    EXPECT_EQ(m.calibration_state, "cancelled");
    EXPECT_EQ(m.calibration_sensors, std::vector<std::string>{"s00"});
}

TEST(CalibrationController, RequestsTheModesDoNotTakeAreInvalid) {
    EarthField none;
    EXPECT_EQ(code(CalibrationController::check_request({}, none)), "ok");
    CalibrationRequest bad_mode;
    bad_mode.mode = "circle";
    EXPECT_EQ(code(CalibrationController::check_request(bad_mode, none)), "invalid_argument");
    CalibrationRequest heading;
    heading.mode = "heading";
    EXPECT_EQ(code(CalibrationController::check_request(heading, none)), "invalid_argument");   // no model field
    EarthField model;
    model.norm_uT = 55;
    model.inclination_deg = 72;
    model.source = FieldNormSource::model;
    EXPECT_EQ(code(CalibrationController::check_request(heading, model)), "ok");
    const SweepOptions o = CalibrationController::options_for(heading, CalibrationConfig{}, model);
    EXPECT_EQ(o.mode, "heading");
    EXPECT_EQ(o.field_norm_uT, 55);
    EXPECT_EQ(o.field_norm_source, "model");
}
