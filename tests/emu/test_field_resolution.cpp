// Known answers: an emulation file's platform.location is evaluated with WMM2025, so the emulated
// sensors see the field the daemon's [location] predicts (Calgary, 1100 m, 2026-12-12:
// F = 55.12 µT, I = 72.8°, from `magcalctl field` / NOAA's calculator for the same inputs).
#include <gtest/gtest.h>

#include <cmath>

#include "emulation/field_resolution.hpp"

namespace magcal::emu {
namespace {

TEST(FieldResolution, LocationGivesTheWmmFieldAtCalgary) {
    EmulationConfig cfg;
    cfg.source = "test.toml";
    cfg.field_ned_uT = Vec3(1, 2, 3);  // a fallback that must NOT be used when the model is found
    cfg.field_ned_given = true;
    cfg.location = EmulationLocation{51.08, -114.13, 1100.0, "2026-12-12"};
    ASSERT_TRUE(resolve_field(cfg).ok());
    EXPECT_NEAR(cfg.field_ned_uT.norm(), 55.12, 0.05);
    const double inclination = std::atan2(cfg.field_ned_uT.z(), cfg.field_ned_uT.head<2>().norm()) * 180.0 / M_PI;
    EXPECT_NEAR(inclination, 72.82, 0.05);
    EXPECT_GT(cfg.field_ned_uT.y(), 0.0);  // declination is east (about +13°) at Calgary
}

TEST(FieldResolution, NoLocationLeavesTheGivenFieldAlone) {
    EmulationConfig cfg;
    cfg.field_ned_uT = Vec3(16.5, 4.0, 52.9);
    ASSERT_TRUE(resolve_field(cfg).ok());
    EXPECT_EQ(cfg.field_ned_uT, Vec3(16.5, 4.0, 52.9));
}

TEST(FieldResolution, AnImpossibleDateWithoutFallbackIsRefusedByName) {
    EmulationConfig cfg;
    cfg.source = "bad.toml";
    cfg.location = EmulationLocation{51.08, -114.13, 1100.0, "not-a-date"};
    const Status st = resolve_field(cfg);
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.error().code, "field_unresolved");
    EXPECT_NE(st.error().message.find("bad.toml: platform.location"), std::string::npos);
}

}  // namespace
}  // namespace magcal::emu
