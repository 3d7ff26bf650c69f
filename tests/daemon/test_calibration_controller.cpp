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
    EXPECT_EQ(m.calibration_state, SweepState::cancelled);
    EXPECT_EQ(m.calibration_sensors, std::vector<std::string>{"s00"});
}

TEST(CalibrationController, RequestsTheModesDoNotTakeAreInvalid) {
    EarthField none;
    EXPECT_EQ(code(CalibrationController::check_request({}, none)), "ok");
    CalibrationRequest heading_elsewhere;   // heading_deg belongs to mode heading
    heading_elsewhere.mode = CalibrationMode::level;
    heading_elsewhere.heading_deg = 90;
    EXPECT_EQ(code(CalibrationController::check_request(heading_elsewhere, none)), "invalid_argument");
    CalibrationRequest heading;
    heading.mode = CalibrationMode::heading;
    EXPECT_EQ(code(CalibrationController::check_request(heading, none)), "invalid_argument");   // no model field
    EarthField model;
    model.norm_uT = 55;
    model.inclination_deg = 72;
    model.source = FieldNormSource::model;
    EXPECT_EQ(code(CalibrationController::check_request(heading, model)), "ok");
    const SweepOptions o = CalibrationController::options_for(heading, CalibrationConfig{}, model);
    EXPECT_EQ(o.mode, CalibrationMode::heading);
    EXPECT_EQ(o.field_norm_uT, 55);
    EXPECT_EQ(o.field_norm_source, magcal::FieldNormSource::model);
}

// A calibration is made at one scale setting: the gain of an HMC58xx, the range of a QMC5883L. Known
// answers: a QMC5883L's identity carries its range and differs when only the range changes; an HMC5843's
// carries no range (0), so its range_gauss key (unused by that chip) changes nothing.
TEST(CalibrationController, TheIdentityHoldsTheSettingThatSetsTheScale) {
    SensorConfig qmc = sensor("s00");
    qmc.chip = "qmc5883l";
    qmc.range_gauss = 2;
    SensorConfig qmc8 = qmc;
    qmc8.range_gauss = 8;
    EXPECT_EQ(identity_of(qmc).range_gauss, 2);
    EXPECT_FALSE(same_identity(identity_of(qmc), identity_of(qmc8)));
    EXPECT_NE(describe(identity_of(qmc8)).find("range 8 G"), std::string::npos) << describe(identity_of(qmc8));

    SensorConfig hmc = sensor("s01");
    SensorConfig hmc_range = hmc;
    hmc_range.range_gauss = 2;
    EXPECT_EQ(identity_of(hmc).range_gauss, 0);
    EXPECT_TRUE(same_identity(identity_of(hmc), identity_of(hmc_range)));
    SensorConfig hmc_gain = hmc;
    hmc_gain.gain = 3;
    EXPECT_FALSE(same_identity(identity_of(hmc), identity_of(hmc_gain)));
    EXPECT_NE(describe(identity_of(hmc_gain)).find("gain 3"), std::string::npos);
}
