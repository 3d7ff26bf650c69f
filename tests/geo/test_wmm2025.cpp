// Known answers: NOAA's WMM2025 test values (data/magnetic/WMM2025_TEST_VALUES.txt, 100 points, and the
// 12-point table of the WMM2025 report quoted in data/magnetic/README.md), GeographicLib's MagneticField
// for Zurich (toolchain.md §3), and the model's published validity window.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "geo/field_request.hpp"
#include "geo/magnetic_field.hpp"
#include "geo_test_paths.hpp"

using magcal::geo::GeomagneticModel;

namespace {

const GeomagneticModel& wmm() {
    static const GeomagneticModel m = GeomagneticModel::load("wmm2025", shipped_model_dir()).value();
    return m;
}

struct NoaaPoint {
    double year, alt_km, lat, lon, d, i, h, x, y, z, f;
};

std::vector<NoaaPoint> read_noaa_points() {
    std::ifstream in(shipped_model_dir() + "/WMM2025_TEST_VALUES.txt");
    std::vector<NoaaPoint> pts;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ss(line);
        NoaaPoint p{};
        if (ss >> p.year >> p.alt_km >> p.lat >> p.lon >> p.d >> p.i >> p.h >> p.x >> p.y >> p.z >> p.f) pts.push_back(p);
    }
    return pts;
}

}  // namespace

TEST(Wmm2025, LoadsTheShippedModel) {
    const auto& m = wmm();
    EXPECT_EQ(m.name(), "wmm2025");
    EXPECT_EQ(m.description(), "World Magnetic Model 2025");
    EXPECT_DOUBLE_EQ(m.min_year(), 2025.0);
    EXPECT_DOUBLE_EQ(m.max_year(), 2030.0);
}

TEST(Wmm2025, ReproducesNoaaTestValuesToPrintedPrecision) {
    const auto pts = read_noaa_points();
    ASSERT_EQ(pts.size(), 100u);
    // D and I are printed to 0.01°: they must agree to half a unit of the last digit (0.005°).
    // X, Y, Z, H, F are printed to 1e-6 nT, but NOAA's and GeographicLib's arithmetic differ by up to
    // 7e-4 nT (data/magnetic/README.md): the bound is 1e-3 nT, 1 pT.
    constexpr double kAngle = 0.005 + 1e-9, kNt = 1e-3;
    double worst_angle = 0, worst_nt = 0;
    for (const auto& p : pts) {
        auto r = wmm().field(p.lat, p.lon, p.alt_km * 1000.0, p.year);
        ASSERT_TRUE(r.ok());
        const auto& f = r.value();
        EXPECT_NEAR(f.declination_deg, p.d, kAngle) << p.year << " " << p.lat << " " << p.lon;
        EXPECT_NEAR(f.inclination_deg, p.i, kAngle);
        EXPECT_NEAR(f.horizontal_nT, p.h, kNt);
        EXPECT_NEAR(f.north_nT, p.x, kNt);
        EXPECT_NEAR(f.east_nT, p.y, kNt);
        EXPECT_NEAR(f.down_nT, p.z, kNt);   // NOAA Z is down-positive, as ours
        EXPECT_NEAR(f.total_nT, p.f, kNt);
        worst_angle = std::max({worst_angle, std::abs(f.declination_deg - p.d), std::abs(f.inclination_deg - p.i)});
        worst_nt = std::max({worst_nt, std::abs(f.north_nT - p.x), std::abs(f.east_nT - p.y),
                             std::abs(f.down_nT - p.z), std::abs(f.total_nT - p.f), std::abs(f.horizontal_nT - p.h)});
        // The file's points with H < 2000 nT (near the poles) must come back flagged, the others valid.
        EXPECT_EQ(f.valid, p.h >= 2000.0) << f.warning;
    }
    std::printf("worst |dD|,|dI| = %.4f deg, worst |dX..dF| = %.5f nT over %zu points\n", worst_angle, worst_nt,
                pts.size());
}

TEST(Wmm2025, ReproducesTheReportTableToPrintedPrecision) {
    // WMM2025 report test table: year, h km, lat, lon, X, Y, Z, H, F (0.1 nT), I, D (0.01°).
    const double t[12][11] = {
        {2025.0, 0, 80, 0, 6521.6, 145.9, 54791.5, 6523.2, 55178.5, 83.21, 1.28},
        {2025.0, 0, 0, 120, 39677.8, -109.6, -10580.2, 39677.9, 41064.3, -14.93, -0.16},
        {2025.0, 0, -80, 240, 6117.5, 15751.9, -52022.5, 16898.1, 54698.2, -72.00, 68.78},
        {2025.0, 100, 80, 0, 6216.0, 92.4, 52598.8, 6216.7, 52964.9, 83.26, 0.85},
        {2025.0, 100, 0, 120, 37688.6, -96.2, -10152.1, 37688.7, 39032.1, -15.08, -0.15},
        {2025.0, 100, -80, 240, 5907.6, 14780.3, -49540.7, 15917.1, 52035.0, -72.19, 68.21},
        {2027.5, 0, 80, 0, 6500.8, 294.5, 54869.4, 6507.5, 55253.9, 83.24, 2.59},
        {2027.5, 0, 0, 120, 39701.6, -167.4, -10381.8, 39702.0, 41036.9, -14.65, -0.24},
        {2027.5, 0, -80, 240, 6200.7, 15730.3, -51783.7, 16908.3, 54474.2, -71.92, 68.49},
        {2027.5, 100, 80, 0, 6196.7, 233.8, 52670.5, 6201.1, 53034.3, 83.29, 2.16},
        {2027.5, 100, 0, 120, 37711.5, -148.7, -9969.8, 37711.8, 39007.4, -14.81, -0.23},
        {2027.5, 100, -80, 240, 5984.0, 14760.1, -49317.7, 15927.0, 51825.7, -72.10, 67.93},
    };
    for (const auto& r : t) {
        const auto f = wmm().field(r[2], r[3], r[1] * 1000.0, r[0]).value();
        EXPECT_NEAR(f.north_nT, r[4], 0.05);
        EXPECT_NEAR(f.east_nT, r[5], 0.05);
        EXPECT_NEAR(f.down_nT, r[6], 0.05);
        EXPECT_NEAR(f.horizontal_nT, r[7], 0.05);
        EXPECT_NEAR(f.total_nT, r[8], 0.05);
        EXPECT_NEAR(f.inclination_deg, r[9], 0.005);
        EXPECT_NEAR(f.declination_deg, r[10], 0.005);
        EXPECT_TRUE(f.valid);
    }
}

TEST(Wmm2025, ZurichMatchesMagneticFieldTool) {
    // `MagneticField -n wmm2025` at 47.3769 N 8.5417 E 400 m, 2025-07-01: D 3.48, I 63.49, H 21573.9,
    // X 21534.0, Y 1310.5, Z 43254.8, F 48336.4 (toolchain.md §3).
    auto f = magcal::geo::compute_field({47.3769, 8.5417, 400.0, "2025-07-01", "wmm2025", shipped_model_dir()}).value();
    EXPECT_NEAR(f.declination_deg, 3.48, 0.005);
    EXPECT_NEAR(f.inclination_deg, 63.49, 0.005);
    EXPECT_NEAR(f.horizontal_nT, 21573.9, 0.05);
    EXPECT_NEAR(f.north_nT, 21534.0, 0.05);
    EXPECT_NEAR(f.east_nT, 1310.5, 0.05);
    EXPECT_NEAR(f.down_nT, 43254.8, 0.05);
    EXPECT_NEAR(f.total_nT, 48336.4, 0.05);
    EXPECT_NEAR(f.ned_uT().norm(), f.total_uT(), 1e-9);
    EXPECT_TRUE(f.valid);
    EXPECT_TRUE(f.warning.empty());
    EXPECT_EQ(f.model_dir, shipped_model_dir());
}

TEST(Wmm2025, OutsideTheValidityWindowIsFlaggedNotSilent) {
    for (double year : {2024.99, 2030.01, 2035.0}) {
        auto f = wmm().field(51.08, -114.13, 1100.0, year).value();
        EXPECT_FALSE(f.valid) << year;
        EXPECT_NE(f.warning.find("outside the model's validity window 2025.0-2030.0"), std::string::npos) << f.warning;
        EXPECT_GT(f.total_nT, 40000.0);   // the extrapolated numbers are still there, labelled
    }
    EXPECT_TRUE(wmm().field(51.08, -114.13, 1100.0, 2025.0).value().valid);   // both ends are inside
    EXPECT_TRUE(wmm().field(51.08, -114.13, 1100.0, 2030.0).value().valid);
}

TEST(Wmm2025, HeightOutsideRangeIsFlagged) {
    auto f = wmm().field(0.0, 0.0, 900e3, 2026.0).value();
    EXPECT_FALSE(f.valid);
    EXPECT_NE(f.warning.find("height"), std::string::npos);
}

TEST(Wmm2025, GeomagneticPoleZoneIsFlagged) {
    // NOAA test point 2025.0, 28 km, 89 N, 121 W: H = 1504.3 nT < 2000 nT.
    auto f = wmm().field(89.0, -121.0, 28e3, 2025.0).value();
    EXPECT_NEAR(f.horizontal_nT, 1504.298146, 1e-3);
    EXPECT_FALSE(f.valid);
    EXPECT_NE(f.warning.find("below 2000 nT"), std::string::npos) << f.warning;
}

TEST(Wmm2025, BadPositionsAreErrors) {
    EXPECT_EQ(wmm().field(91.0, 0.0, 0.0, 2026.0).error().code, "bad_position");
    EXPECT_EQ(wmm().field(NAN, 0.0, 0.0, 2026.0).error().code, "bad_position");
    EXPECT_EQ(wmm().field(0.0, INFINITY, 0.0, 2026.0).error().code, "bad_position");
    EXPECT_EQ(wmm().field(0.0, 0.0, 0.0, NAN).error().code, "bad_date");
}

TEST(Igrf14, LoadsAndMatchesTheReadmeCheckPoint) {
    // data/magnetic/README.md: IGRF-14 at 2025.0, 80 N 0 E, 0 km: X 6527.4, Y 141.6, Z 54782.5, F 55170.2 nT, D 1.24°.
    auto m = GeomagneticModel::load("igrf14", shipped_model_dir());
    ASSERT_TRUE(m.ok()) << m.error().message;
    auto f = m->field(80.0, 0.0, 0.0, 2025.0).value();
    EXPECT_NEAR(f.north_nT, 6527.4, 0.05);
    EXPECT_NEAR(f.east_nT, 141.6, 0.05);
    EXPECT_NEAR(f.down_nT, 54782.5, 0.05);
    EXPECT_NEAR(f.total_nT, 55170.2, 0.05);
    EXPECT_NEAR(f.declination_deg, 1.24, 0.005);
    EXPECT_EQ(f.model, "igrf14");
    EXPECT_TRUE(f.valid);
    EXPECT_TRUE(m->field(80.0, 0.0, 0.0, 1950.0).value().valid);   // IGRF covers 1900-2030
}

TEST(GeomagneticModelErrors, MissingAndCorruptModelsAreErrors) {
    auto missing = GeomagneticModel::load("wmm2099", shipped_model_dir());
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, "model_not_found");

    const std::string dir = ::testing::TempDir() + "magcal_bad_model";
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/wmm2025.wmm") << "this is not a model\n";
    std::ofstream(dir + "/wmm2025.wmm.cof") << "12345678";
    auto bad = GeomagneticModel::load("wmm2025", dir);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, "model_unreadable");
    EXPECT_NE(bad.error().message.find("WMMF"), std::string::npos) << bad.error().message;
    std::filesystem::remove_all(dir);

    auto date = magcal::geo::compute_field({0, 0, 0, "2025-02-30", "wmm2025", shipped_model_dir()});
    EXPECT_EQ(date.error().code, "bad_date");
}
