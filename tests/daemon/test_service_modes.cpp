// magcald::Service in mode level on emulated hardware turning level at 90 °/s: StartCalibrationWithOptions'
// request reaches the session, the result names its mode and what it determined, a force-accepted level
// calibration is stored with its mode and survives a restart; unknown modes and heading_deg outside
// mode heading are invalid_argument; mode heading without a model field is refused.
#include <gtest/gtest.h>
#include <poll.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <chrono>
#include <functional>

#include "core/service.hpp"
#include "emulated_platform.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;
using magcald::test::rig_options;
using magcald::test::run_service_until;

TEST(ServiceModes, LevelRequestCalibratesStoresItsModeAndRefusesBadRequests) {
    auto rig = EmulatedRig::paper_like(1, magcal::emu::Phase::Kind::yaw, 90);
    TempDir d;
    Config c;
    c.field_norm_uT = rig->emulation.field_ned_uT.norm();   // no [location]: no inclination, bz not determined
    c.daemon.state_dir = (d / "state").string();
    c.sensors = rig->sensors;
    c.calibration.min_samples = 300;
    c.calibration.timeout_s = 40;
    const ServiceOptions o = rig_options(*rig);
    {
        Service s(c, o);
        s.start();
        CalibrationRequest bad;   // an unknown mode cannot be expressed here: the D-Bus layer refuses it (proof.dbus_input)
        bad.mode = CalibrationMode::level;
        bad.heading_deg = 90;
        EXPECT_EQ(s.start_calibration({}, bad).error().code, "invalid_argument");
        CalibrationRequest heading;
        heading.mode = CalibrationMode::heading;
        EXPECT_EQ(s.start_calibration({}, heading).error().code, "invalid_argument");   // no model field
        CalibrationRequest level;
        level.mode = CalibrationMode::level;
        ASSERT_TRUE(s.start_calibration({}, level));
        EXPECT_EQ(s.manager().calibration_mode, CalibrationMode::level);
        run_service_until(s, [&] { return s.manager().calibration_state != SweepState::collecting; });
        ASSERT_EQ(s.manager().calibration_state, SweepState::fitted) << s.manager().calibration_failure;
        auto v = s.sensor("s00");
        EXPECT_EQ(v->calibration_mode, CalibrationMode::level);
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
    EXPECT_EQ(v->calibration_mode, CalibrationMode::level);
    EXPECT_FALSE(v->determined.empty());
    EXPECT_EQ(v->deviation.before.size(), 24u);
}

namespace {

// The truth's calibration of a rig sensor: b and the symmetric root sqrtm((A·Aᵀ)⁻¹) (als.md §4.1).
magcal::Calibration truth_calibration(const EmulatedRig& rig, std::size_t i) {
    const auto& t = rig.emulation.buses[0].sensors[i];
    Eigen::SelfAdjointEigenSolver<magcal::Mat3> es((t.A * t.A.transpose()).inverse());
    magcal::Calibration c;
    c.correction = es.operatorSqrt();
    c.bias_uT = t.b_uT;
    c.field_norm_uT = rig.emulation.field_ned_uT.norm();
    c.sigma_uT = t.noise_uT;
    return c;
}

bool has(const std::vector<std::string>& v, const char* s) { return std::find(v.begin(), v.end(), s) != v.end(); }

Config level_config(const EmulatedRig& rig, const TempDir& d) {
    Config c;
    c.field_norm_uT = rig.emulation.field_ned_uT.norm();
    c.daemon.state_dir = (d / "state").string();
    c.sensors = rig.sensors;
    c.calibration.min_samples = 300;
    c.calibration.timeout_s = 40;
    return c;
}

}  // namespace

TEST(ServiceModes, LevelAfterSphereKeepsTheSpheresZTermsChecksItOnTheTurnAndSaysSo) {
    // A sphere calibration in force (the truth's, imported: an import is a full 3-D calibration, mode
    // sphere), then a level turn at 90 °/s. Known answers: the level result replaces only what it
    // determined: the accepted record's z row of A and b_z are the sphere's (1e-9), its mode is level, its
    // reasons say kept_sphere_terms, Determined names no z term. The turn checks the calibration in force:
    // DeviationBefore (the truth read on the turn) stays within 0.5°, Deviation (after) within 0.5° too,
    // 24 entries each, 5 Smith coefficients. A second level turn still keeps the sphere's z terms (sphere
    // results stay preferred, also through a level result that kept them).
    auto rig = EmulatedRig::paper_like(1, magcal::emu::Phase::Kind::yaw, 90);
    TempDir d;
    const Config c = level_config(*rig, d);
    const ServiceOptions o = rig_options(*rig);
    Service s(c, o);
    s.start();
    const magcal::Calibration sphere = truth_calibration(*rig, 0);
    ASSERT_TRUE(s.import_calibration("s00", sphere, "truth.json"));
    ASSERT_EQ(s.sensor("s00")->calibration_mode, CalibrationMode::sphere);
    for (int round = 0; round < 2; ++round) {
        SCOPED_TRACE(round == 0 ? "level after sphere" : "level after level-after-sphere");
        CalibrationRequest level;
        level.mode = CalibrationMode::level;
        ASSERT_TRUE(s.start_calibration({}, level));
        run_service_until(s, [&] { return s.manager().calibration_state != SweepState::collecting; });
        ASSERT_EQ(s.manager().calibration_state, SweepState::fitted) << s.manager().calibration_failure;
        auto pending = s.sensor("s00");
        ASSERT_EQ(pending->deviation.before.size(), 24u);
        double worst_before = 0;
        for (const auto& [h, dev] : pending->deviation.before) worst_before = std::max(worst_before, std::abs(dev));
        EXPECT_LT(worst_before, 0.5) << "the calibration in force, checked on the turn";
        ASSERT_TRUE(s.accept_calibration({}, false)) << ::testing::PrintToString(pending->reasons);
        auto v = s.sensor("s00");
        EXPECT_EQ(v->calibration_mode, CalibrationMode::level);
        EXPECT_TRUE(has(v->reasons, "kept_sphere_terms")) << ::testing::PrintToString(v->reasons);
        for (const char* p : {"bz", "a_xz", "a_yz", "a_zz"}) EXPECT_FALSE(has(v->determined, p)) << p;
        for (const char* p : {"bx", "by", "a_xx", "a_xy", "a_yy"}) EXPECT_TRUE(has(v->determined, p)) << p;
        magcal::Calibration now;
        now.correction = v->correction;
        now.bias_uT = v->bias_uT;
        EXPECT_LT((now.distortion().row(2) - sphere.distortion().row(2)).norm(), 1e-9);
        EXPECT_NEAR(now.bias_uT.z(), sphere.bias_uT.z(), 1e-9);
        EXPECT_LT((now.bias_uT - sphere.bias_uT).head<2>().norm(), 0.3);
        ASSERT_EQ(v->deviation.after.size(), 24u);
        for (const auto& [h, dev] : v->deviation.after) EXPECT_LT(std::abs(dev), 0.5) << h;
        EXPECT_EQ(v->deviation.after_coefficients.size(), 5u);
        EXPECT_EQ(v->deviation.before_coefficients.size(), 5u);
    }
    s.stop();
}

TEST(ServiceModes, TumblingSweepSubmittedAsLevelIsRefusedWithAReason) {
    // The platform tumbles (sweep at 90 °/s) but the request says level. Known answer: the result is
    // rejected with tilt_unknown (its sentence says why), AcceptCalibration is refused, and the sensor
    // stays uncalibrated.
    auto rig = EmulatedRig::paper_like(1, magcal::emu::Phase::Kind::sweep, 90);
    TempDir d;
    const Config c = level_config(*rig, d);
    const ServiceOptions o = rig_options(*rig);
    Service s(c, o);
    s.start();
    CalibrationRequest level;
    level.mode = CalibrationMode::level;
    ASSERT_TRUE(s.start_calibration({}, level));
    run_service_until(s, [&] { return s.manager().calibration_state != SweepState::collecting; });
    const auto st = s.manager().calibration_state;
    ASSERT_TRUE(st == SweepState::fitted || st == SweepState::failed) << to_string(st);
    auto v = s.sensor("s00");
    EXPECT_EQ(v->verdict, magcal::Verdict::rejected);
    EXPECT_TRUE(has(v->reasons, "tilt_unknown")) << ::testing::PrintToString(v->reasons);
    EXPECT_FALSE(s.accept_calibration({}, false));
    EXPECT_FALSE(s.sensor("s00")->calibrated);
    s.stop();
}
