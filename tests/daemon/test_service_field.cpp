// The field reference the Service reports: its norm and where the norm truly came from. Known answers:
// [field] norm_uT wins over a location ("given"); a location alone takes the magnetic model's norm
// (WMM2025 at Calgary, 51.08° N 114.13° W 1100 m: about 56 µT, "model"); neither, or a model that cannot
// be loaded, leaves Hm unknown ("estimated": each fit estimates it).
#include <gtest/gtest.h>

#include <cmath>

#include "core/service.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::TempDir;

namespace {

ManagerView field_of(const Config& base, const TempDir& d, std::optional<std::filesystem::path> model_dir = std::nullopt) {
    Config c = base;
    c.daemon.state_dir = (d / "state").string();
    ServiceOptions o;
    o.acquire = false;
    o.magnetic_model_dir = std::move(model_dir);
    Service s(c, o);
    s.start();
    return s.manager();
}

Config calgary() {
    Config c;
    c.location = LocationConfig{51.08, -114.13, 1100};
    return c;
}

}  // namespace

TEST(ServiceField, GivenNormWinsOverTheModel) {
    TempDir d;
    Config c = calgary();
    c.field_norm_uT = 50.0;
    const ManagerView m = field_of(c, d);
    EXPECT_EQ(m.field_norm_source, FieldNormSource::given);
    EXPECT_DOUBLE_EQ(m.field_norm_uT, 50.0);
    EXPECT_TRUE(std::isfinite(m.declination_deg));   // the location still gives the direction
}

TEST(ServiceField, ALocationAloneTakesTheModelsNorm) {
    TempDir d;
    const ManagerView m = field_of(calgary(), d);
    EXPECT_EQ(m.field_norm_source, FieldNormSource::model) << m.field_warning;
    EXPECT_NEAR(m.field_norm_uT, 56.0, 2.0);
}

TEST(ServiceField, NeitherOrAMissingModelIsEstimated) {
    TempDir d;
    const ManagerView none = field_of(Config{}, d);
    EXPECT_EQ(none.field_norm_source, FieldNormSource::estimated);
    EXPECT_TRUE(std::isnan(none.field_norm_uT));
    // A location whose model cannot be loaded does not pretend to be the model.
    TempDir empty;
    const ManagerView missing = field_of(calgary(), d, empty / "no-models-here");
    EXPECT_EQ(missing.field_norm_source, FieldNormSource::estimated);
    EXPECT_TRUE(std::isnan(missing.field_norm_uT));
    EXPECT_FALSE(missing.field_warning.empty());
    EXPECT_EQ(to_string(FieldNormSource::given), "given");
    EXPECT_EQ(to_string(FieldNormSource::estimated), "estimated");
}
