// Known answers for the geodesic coverage grid: 20·4^k cells, unit centres that fall in their own
// cell, full coverage from a uniform sweep, half from a hemisphere with the missing side named, the
// per-cell cap, and "newly covered" reported exactly once per cell.
#include <gtest/gtest.h>

#include <random>

#include "fit/coverage.hpp"
#include "fit_test_support.hpp"

namespace magcal {
namespace {

TEST(CoverageGrid, CellCountsAreTwentyTimesFourToTheK) {
    for (int k = 0; k <= 3; ++k) {
        CoverageGrid::Options o;
        o.subdivisions = k;
        CoverageGrid g(o);
        EXPECT_EQ(g.cell_count(), 20 << (2 * k));
    }
}

TEST(CoverageGrid, CentresAreUnitAndInTheirOwnCell) {
    CoverageGrid g;
    ASSERT_EQ(g.cell_count(), 80);
    for (int i = 0; i < g.cell_count(); ++i) {
        EXPECT_NEAR(g.centres()[i].norm(), 1.0, 1e-12);
        EXPECT_EQ(g.cell_of(g.centres()[i]), i);
        EXPECT_EQ(g.cell_of(3.7 * g.centres()[i]), i);  // scale does not matter
    }
    EXPECT_EQ(g.cell_of(Vec3::Zero()), -1);
    EXPECT_EQ(g.cell_of(Vec3(NAN, 0, 0)), -1);
}

TEST(CoverageGrid, UniformDirectionsCoverAllCellsWithBalancedCounts) {
    // Known answer: 8000 uniform directions over 80 cells of nearly equal area → all covered, each ≈ 100.
    CoverageGrid g;
    std::mt19937_64 rng(5);
    int newly = 0;
    for (int i = 0; i < 8000; ++i) newly += g.add(test::random_direction(rng));
    EXPECT_EQ(newly, 80);  // true exactly once per cell
    EXPECT_DOUBLE_EQ(g.fraction(), 1.0);
    EXPECT_TRUE(g.missing_regions().empty());
    EXPECT_TRUE(g.missing_centres().empty());
    for (auto c : g.counts()) {
        EXPECT_GT(c, 60u);
        EXPECT_LT(c, 140u);
    }
}

TEST(CoverageGrid, HemisphereLeavesTheOtherHalfAndNamesIt) {
    // Known answer: field directions only with z > 0 → about half the cells (0.45–0.6 with boundary
    // cells), and the most-missing region is "z axis pointing up (upside down)".
    CoverageGrid g;
    std::mt19937_64 rng(6);
    for (int i = 0; i < 5000; ++i) g.add(test::random_direction(rng, test::Region::cap, 90.0));
    EXPECT_GT(g.fraction(), 0.45);
    EXPECT_LT(g.fraction(), 0.6);
    const auto regions = g.missing_regions();
    ASSERT_FALSE(regions.empty());
    EXPECT_EQ(regions.front().phrase, "z axis pointing up (upside down)");
    EXPECT_LT(regions.front().direction.z(), -0.9);
    for (const auto& c : g.missing_centres()) EXPECT_LT(c.z(), 0.2);
    // Southern hemisphere wording swaps up and down.
    CoverageGrid::Options o;
    o.field_points_down = false;
    CoverageGrid s(o);
    s.add(Vec3(0, 0, 1));
    bool found = false;
    for (const auto& r : s.missing_regions()) found |= r.phrase == "z axis pointing down";
    EXPECT_TRUE(found);
}

TEST(CoverageGrid, CapStopsACellFromFlooding) {
    // Known answer: with cap 5, 1000 identical directions leave count 5 and accepts() false.
    CoverageGrid::Options o;
    o.cap_per_cell = 5;
    o.min_samples_per_cell = 3;
    CoverageGrid g(o);
    const Vec3 d(0.3, -0.2, 0.9);
    int newly = 0;
    for (int i = 0; i < 1000; ++i) newly += g.add(d);
    EXPECT_EQ(newly, 1);
    EXPECT_EQ(g.counts()[g.cell_of(d)], 5u);
    EXPECT_FALSE(g.accepts(d));
    EXPECT_TRUE(g.accepts(-d));
    EXPECT_EQ(g.covered_cells(), 1);
    g.clear();
    EXPECT_EQ(g.covered_cells(), 0);
    EXPECT_TRUE(g.accepts(d));
}

TEST(CoverageGrid, FlatCircleCoversAThinBand) {
    // Known answer: a yaw-only turn (directions on a near-horizontal circle) touches about 22 of the
    // 80 cells (a great circle crosses ~20 cells ~25° wide): below the calibrator's 0.4 rejection.
    CoverageGrid g;
    for (int i = 0; i < 3600; ++i) {
        const double a = i * M_PI / 1800;
        g.add(Vec3(std::cos(a), std::sin(a), 0.1));
    }
    EXPECT_LT(g.fraction(), 0.35);
    EXPECT_GT(g.fraction(), 0.15);
}

}  // namespace
}  // namespace magcal
