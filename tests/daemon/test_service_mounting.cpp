// Wrong mountings named through the Service (SensorView::mounting_suspect, Sensor1.MountingSuspect): four
// emulated sensors of the paper rig, all truly mounted as the identity, swept at 300 °/s; s01's config
// says it is turned 90° about z. Known answers: after the sweep s01's view names the identity (the true
// mounting, entries exact) and its result says so with the config line; the three others name nothing;
// the finding survives the accept; a reload that puts the named mounting in the config makes it go.
#include <gtest/gtest.h>

#include "core/service.hpp"
#include "emulated_platform.hpp"
#include "heading/frames.hpp"
#include "heading/mounting_suspect.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;
using magcald::test::rig_options;
using magcald::test::run_service_until;
using magcald::test::sweep_config;
using magcal::Mat3;
using magcal::Vec3;

TEST(ServiceMounting, ASensorTypedNinetyDegreesOffIsNamedWithItsTrueMountingAndTheOthersAreNot) {
    auto rig = EmulatedRig::paper_like(4, magcal::emu::Phase::Kind::sweep, 300);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    c.sensors[1].mounting = magcal::rotation_from_rpy_deg(Vec3(0, 0, 90));   // the truth is the identity
    Service s(c, rig_options(*rig));
    EXPECT_TRUE(s.start().empty());
    for (const char* n : {"s00", "s01", "s02", "s03"}) EXPECT_FALSE(s.sensor(n)->mounting_suspect) << n;   // no sweep yet
    ASSERT_TRUE(s.start_calibration({}));
    run_service_until(s, [&](const ProcessResult&) { return s.manager().calibration_state != SweepState::collecting; });
    ASSERT_EQ(s.manager().calibration_state, SweepState::fitted) << s.manager().calibration_failure;

    const auto v = s.sensor("s01");
    ASSERT_TRUE(v->mounting_suspect);
    EXPECT_LT((*v->mounting_suspect - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12) << *v->mounting_suspect;
    for (const char* n : {"s00", "s02", "s03"}) EXPECT_FALSE(s.sensor(n)->mounting_suspect) << n;
    // The sweep's result says it, with the line for the config file.
    bool said = false;
    for (const SweepReport& r : s.sweep_report()) {
        for (const std::string& e : r.explanations) {
            std::printf("%s: %s\n", r.name.c_str(), e.c_str());
            if (r.name == "s01" && e.find("mounting = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]") != std::string::npos) said = true;
            EXPECT_TRUE(r.name == "s01" || e.find("wrong") == std::string::npos) << r.name << ": " << e;
        }
    }
    EXPECT_TRUE(said);

    ASSERT_TRUE(s.accept_calibration({}, true));
    ASSERT_TRUE(s.sensor("s01")->mounting_suspect);   // still what the config should say

    Config fixed = c;
    fixed.sensors[1].mounting = Mat3::Identity();
    ASSERT_TRUE(s.reload(fixed));
    EXPECT_FALSE(s.sensor("s01")->mounting_suspect);
    s.stop();
}
