// The calibration report (lib/report): statistics, headings and self-contained figures/HTML.
// Rendering in Chromium is in tests/integration/ctl_report.cmake (it needs the browser).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <regex>

#include "emulation/simulator.hpp"
#include "fit/level_fit.hpp"
#include "heading/deviation.hpp"
#include "report/report.hpp"
#include "report/svg.hpp"

using namespace magcal;
using namespace magcal::report;

namespace {

// Evenly spread unit directions (Fibonacci sphere), optionally only z >= 0.
std::vector<Vec3> fibonacci(int n, double radius, bool upper_only = false) {
    std::vector<Vec3> out;
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n;
        if (upper_only && z < 0) continue;
        const double r = std::sqrt(1 - z * z);
        out.emplace_back(radius * r * std::cos(golden * i), radius * r * std::sin(golden * i), radius * z);
    }
    return out;
}

SensorReport screw_report(int samples, emu::Orientations orientations) {
    const emu::SensorTruth truth = emu::paper_screw();
    emu::SimOptions o;
    o.samples = samples;
    o.seed = 11;
    o.orientations = orientations;
    o.rate_dps = 30;
    const auto sim = emu::simulate(o, truth);
    SensorReport r;
    r.name = "s<00>";
    for (const auto& s : sim) r.raw_uT.push_back(s.raw_uT);
    r.calibration.correction = truth.A.inverse();
    r.calibration.bias_uT = truth.b_uT;
    r.calibration.field_norm_uT = o.field_ned_uT.norm();
    r.calibration.sigma_uT = truth.noise_uT;
    r.verdict = "good";
    r.reasons = {"calibration looks fine"};
    return r;
}

double yaw_deg(const Quat& q) {
    const double y = std::atan2(2 * (q.w() * q.z() + q.x() * q.y()), 1 - 2 * (q.y() * q.y() + q.z() * q.z()));
    return std::fmod(y * 180 / std::numbers::pi + 360.0, 360.0);
}

}  // namespace

// Known answer: x forward = 0°, field to the left (−y, heading east) = 90°, wrap of a−b into (−180, 180].
TEST(ReportHeading, LevelHeadingAndWrap) {
    EXPECT_NEAR(level_heading_deg(Vec3(20, 0, 40)), 0.0, 1e-12);
    EXPECT_NEAR(level_heading_deg(Vec3(0, -20, 40)), 90.0, 1e-12);
    EXPECT_NEAR(level_heading_deg(Vec3(-20, 0, 40)), 180.0, 1e-12);
    EXPECT_NEAR(level_heading_deg(Vec3(0, 20, 40)), 270.0, 1e-12);
    EXPECT_NEAR(angle_diff_deg(350, 10), -20.0, 1e-12);
    EXPECT_NEAR(angle_diff_deg(10, 350), 20.0, 1e-12);
    EXPECT_NEAR(angle_diff_deg(180, 0), 180.0, 1e-12);
    EXPECT_NEAR(angle_diff_deg(0, 180), 180.0, 1e-12);
}

// Known answer: norms 49, 50, 51 against Hm = 50 → mean 0, RMS √(2/3), min −1, max 1.
TEST(ReportStats, NormErrorStats) {
    std::vector<Vec3> v{{49, 0, 0}, {0, 50, 0}, {0, 0, -51}};
    const NormStats s = norm_error_stats(v, 50.0);
    EXPECT_EQ(s.n, 3u);
    EXPECT_NEAR(s.mean, 0.0, 1e-12);
    EXPECT_NEAR(s.rms, std::sqrt(2.0 / 3.0), 1e-12);
    EXPECT_DOUBLE_EQ(s.min, -1.0);
    EXPECT_DOUBLE_EQ(s.max, 1.0);
}

// Known answer: a full sphere hits every equal-area cell, a hemisphere half, a flat circle 1/12.
TEST(ReportStats, EqualAreaCoverage) {
    EXPECT_DOUBLE_EQ(equal_area_coverage(fibonacci(5000, 50.0)), 1.0);
    EXPECT_NEAR(equal_area_coverage(fibonacci(5000, 50.0, true)), 0.5, 1e-12);
    std::vector<Vec3> circle;
    for (int i = 0; i < 360; ++i) circle.emplace_back(std::cos(i * 0.0174533), std::sin(i * 0.0174533), 0.0);
    EXPECT_NEAR(equal_area_coverage(circle), 1.0 / 12.0, 1e-12);
    EXPECT_DOUBLE_EQ(equal_area_coverage({}), 0.0);
}

// Known answer: a level yaw turn of the paper's screw sensor (Table 3) with its true calibration:
// raw headings are off by degrees, calibrated ones only by noise (σ 0.39 µT over H ≈ 17 µT ≈ 1.3°).
TEST(ReportHeading, TraceBeforeAfterOnScrewConfiguration) {
    const emu::SensorTruth truth = emu::paper_screw();
    emu::SimOptions o;
    o.samples = 1500;
    o.orientations = emu::Orientations::yaw_only;
    o.rate_dps = 24;
    const auto sim = emu::simulate(o, truth);
    std::vector<double> t, ref;
    std::vector<Vec3> raw;
    for (const auto& s : sim) {
        t.push_back(s.t_s);
        raw.push_back(s.raw_uT);
        ref.push_back(yaw_deg(s.attitude));
    }
    Calibration cal;
    cal.correction = truth.A.inverse();
    cal.bias_uT = truth.b_uT;
    const double declination = std::atan2(o.field_ned_uT.y(), o.field_ned_uT.x()) * 180 / std::numbers::pi;
    const HeadingTrace tr = heading_trace(t, raw, cal, ref, declination);
    ASSERT_EQ(tr.t_s.size(), 1500u);
    auto rms = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v) s += x * x;
        return std::sqrt(s / double(v.size()));
    };
    EXPECT_LT(rms(tr.error_after_deg), 1.5);
    EXPECT_GT(rms(tr.error_before_deg), 10.0);
}

// Known answer: three figures without a reference heading, four with; each a complete SVG with no
// script and no external reference; names are escaped in the HTML.
TEST(ReportFigures, SelfContainedSvgAndHtml) {
    SensorReport r = screw_report(3000, emu::Orientations::uniform);
    auto figs = make_figures(r);
    ASSERT_EQ(figs.size(), 3u);
    EXPECT_EQ(figs[0].name, "projections");
    EXPECT_EQ(figs[1].name, "norm_error");
    EXPECT_EQ(figs[2].name, "coverage");
    const std::regex external(R"((href|src)\s*=)");
    for (const Figure& f : figs) {
        EXPECT_EQ(f.svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u);
        EXPECT_NE(f.svg.find("</svg>"), std::string::npos);
        EXPECT_EQ(f.svg.find("<script"), std::string::npos);
        EXPECT_FALSE(std::regex_search(f.svg, external)) << f.name;
        EXPECT_GT(f.svg.size(), 2000u) << f.name;
    }
    // The coverage figure states the fraction: a uniform sweep covers all 288 cells.
    EXPECT_NE(figs[2].svg.find("100% of cells hit"), std::string::npos);

    r.heading = HeadingTrace{{0, 1, 2}, {10, -12, 8}, {0.5, -0.2, 0.1}, "test"};
    EXPECT_EQ(make_figures(r).size(), 4u);

    std::vector<SensorReport> both{r, screw_report(500, emu::Orientations::cap)};
    both[1].name = "s01";
    const std::string html = make_html("Report & test", both);
    EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
    EXPECT_NE(html.find("<title>Report &amp; test</title>"), std::string::npos);
    EXPECT_NE(html.find("s&lt;00&gt;"), std::string::npos);
    EXPECT_EQ(html.find("s<00>"), std::string::npos);
    EXPECT_EQ(html.find("<script"), std::string::npos);
    EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));  // only the SVG namespace
    // Seven figures in all (4 + 3), each inline.
    std::size_t count = 0;
    for (std::size_t p = html.find("<svg xmlns"); p != std::string::npos; p = html.find("<svg xmlns", p + 1)) ++count;
    EXPECT_EQ(count, 7u);
}

// Known answer: ticks are round numbers inside the range; fmt never prints "-0.0".
TEST(ReportSvg, TicksAndFormatting) {
    const auto t = nice_ticks(-47.3, 52.1, 5);
    ASSERT_FALSE(t.empty());
    EXPECT_DOUBLE_EQ(t.front(), -40.0);
    EXPECT_DOUBLE_EQ(t.back(), 40.0);
    EXPECT_EQ(fmt(-0.04, 1), "0.0");
    EXPECT_EQ(fmt(2.25, 1), "2.2");
    EXPECT_EQ(fmt(-3.14159, 2), "-3.14");
    EXPECT_EQ(xml_escape("a<b>&\"c\x01"), "a&lt;b&gt;&amp;&quot;c");
    EXPECT_TRUE(nice_ticks(1, 1).empty());
}

// Known answer: no samples, all-identical samples, or a zero Hm still give complete SVG documents
// (nothing to draw is drawn as empty axes, never a crash or a NaN coordinate).
TEST(ReportFigures, DegenerateInputsGiveEmptyButValidFigures) {
    for (int variant = 0; variant < 3; ++variant) {
        SensorReport r;
        r.name = "degenerate";
        if (variant == 1) r.raw_uT.assign(50, Vec3(10, 20, 30));
        if (variant == 2) r.raw_uT = fibonacci(200, 50.0);
        r.field_norm_uT = variant == 2 ? 0.0 : 50.0;
        r.heading = HeadingTrace{};
        const auto figs = make_figures(r);
        ASSERT_EQ(figs.size(), 3u) << variant;  // an empty heading trace adds no figure
        for (const Figure& f : figs) {
            EXPECT_NE(f.svg.find("</svg>"), std::string::npos);
            EXPECT_EQ(f.svg.find("nan"), std::string::npos) << variant << " " << f.name;
            EXPECT_EQ(f.svg.find("inf"), std::string::npos) << variant << " " << f.name;
        }
        const std::vector<SensorReport> one{r};
        EXPECT_NE(make_html("t", one).find("</html>"), std::string::npos);
    }
}

// Known answers for the deviation card of a level result: a level turn of the screw configuration fitted
// in mode level (lib/fit/level_fit.hpp), its card against the turn's own fit (turn_deviation). The report
// then has a fifth figure, "deviation", inline in the HTML, followed by the table every 15° (000 … 345,
// before and after with two decimals exactly as the card holds them) and Smith's A–E before and after.
TEST(ReportFigures, LevelResultHasTheDeviationFigureAndTableEvery15Degrees) {
    SensorReport r = screw_report(1500, emu::Orientations::yaw_only);
    LevelFitOptions lo;
    lo.field_norm_uT = Vec3(16.5, 4.0, 52.9).norm();
    lo.inclination_deg = std::atan2(52.9, std::hypot(16.5, 4.0)) * 180 / std::numbers::pi;
    const LevelFitReport level = fit_level(r.raw_uT, {}, lo);
    ASSERT_TRUE(level.report.fitted);
    r.calibration = level.report.calibration();
    r.deviation = turn_deviation(r.raw_uT, {}, r.calibration, Calibration::identity(), r.calibration);
    r.deviation_note = "test";
    const DeviationTable& t = *r.deviation;
    EXPECT_GT(t.max_before_deg, 10.0);    // b = (4.3, 44, −28) µT on H = 17 µT: the raw compass is useless
    EXPECT_LT(t.max_after_deg, 1e-9);     // the turn is its own reference
    const auto figs = make_figures(r);
    ASSERT_EQ(figs.size(), 4u);
    EXPECT_EQ(figs[3].name, "deviation");
    EXPECT_NE(figs[3].svg.find("deviation: before max " + fmt(t.max_before_deg, 2) + "°"), std::string::npos);
    const std::string html = make_html("level", std::vector<SensorReport>{r});
    const std::size_t fig = html.find("<figure id=\"s&lt;00&gt;-deviation\">");
    ASSERT_NE(fig, std::string::npos);
    const std::size_t table = html.find("<table class=\"deviation\">", fig);
    ASSERT_NE(table, std::string::npos);
    for (int i = 0; i < kDeviationBins; ++i) {
        char h[8];
        std::snprintf(h, sizeof h, "%03d", 15 * i);
        const std::string row = std::string("<tr><td class=\"num\">") + h + "</td><td class=\"num\">" + fmt(t.before_deg[size_t(i)], 2) +
                                "</td><td class=\"num\">" + fmt(t.after_deg[size_t(i)], 2) + "</td></tr>";
        EXPECT_NE(html.find(row, table), std::string::npos) << row;
    }
    const std::size_t coef = html.find("<table class=\"deviation-coefficients\">", table);
    ASSERT_NE(coef, std::string::npos);
    EXPECT_NE(html.find("<tr><th>before</th><td class=\"num\">" + fmt(t.before_coefficients.abcde[0], 2) + "</td>", coef), std::string::npos);
    EXPECT_NE(html.find("<tr><th>after</th><td class=\"num\">" + fmt(t.after_coefficients.abcde[0], 2) + "</td>", coef), std::string::npos);
}
