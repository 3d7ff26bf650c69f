// Known answers for the known-heading calibration (mode `heading`): four held headings give the bias
// within 0.5 µT and the horizontal soft iron; one heading with the soft iron known gives the bias alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "fit/heading_fit.hpp"
#include "level_test_support.hpp"

namespace magcal {
namespace {

Vec3 field_ned() {
    const double i = test::kLevelIncl * M_PI / 180;
    return {test::kLevelHm * std::cos(i), 0.0, test::kLevelHm * std::sin(i)};
}

std::vector<HeadingObservation> holds(std::mt19937_64& rng, const std::vector<double>& headings, const Mat3& a,
                                      const Vec3& b, double sigma) {
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<HeadingObservation> obs;
    for (double psi : headings) {
        HeadingObservation o;
        o.heading_deg = psi;
        o.expected_uT = expected_field_sensor(field_ned(), psi, Vec3::UnitZ(), Mat3::Identity());
        const int n = 200;
        for (int k = 0; k < n; ++k) o.mean_raw_uT += a * o.expected_uT + b + sigma * Vec3(g(rng), g(rng), g(rng));
        o.mean_raw_uT /= n;
        o.samples = n;
        o.scatter_uT = sigma;
        obs.push_back(o);
    }
    return obs;
}

TEST(HeadingFit, FourHeadingsBiasWithinHalfMicroTesla) {
    // Holds at 0°, 90°, 180°, 270°, 200 samples each, σ = 0.3 µT, truth with horizontal soft iron.
    // Known answer: ‖b̂ − b‖ ≤ 0.5 µT, a_xx within 0.01, determined has the horizontal soft iron.
    std::mt19937_64 rng(11);
    const auto obs = holds(rng, {0, 90, 180, 270}, test::level_truth_A(), test::level_truth_b(), 0.3);
    const auto r = fit_heading(obs);
    EXPECT_EQ(r.report.verdict, Verdict::good) << ::testing::PrintToString(r.report.reason_codes());
    EXPECT_LT((r.report.bias_uT - test::level_truth_b()).norm(), 0.5);
    EXPECT_NEAR(r.report.distortion(0, 0), 1.08, 0.01);
    EXPECT_NEAR(r.report.distortion(0, 1), 0.05, 0.01);
    EXPECT_TRUE(std::find(r.determined.begin(), r.determined.end(), "a_xy") != r.determined.end());
    EXPECT_NEAR(r.heading_spread_deg, 180.0, 1e-9);
}

TEST(HeadingFit, OneHeadingGivesTheBiasThroughTheCurrentCorrection) {
    // One hold at 090° with the soft iron known (current calibration): known answer b within 0.1 µT,
    // determined = bx, by, bz only.
    std::mt19937_64 rng(12);
    const auto obs = holds(rng, {90}, test::level_truth_A(), test::level_truth_b(), 0.3);
    HeadingFitOptions o;
    Calibration cur;
    cur.correction = test::level_truth_A().inverse();
    o.current = cur;
    const auto r = fit_heading(obs, o);
    EXPECT_LT((r.report.bias_uT - test::level_truth_b()).norm(), 0.1);
    EXPECT_EQ(r.determined, (std::vector<std::string>{"bx", "by", "bz"}));
}

TEST(HeadingFit, ExpectedFieldAtEast) {
    // Known answer: level, heading 090°, field (H, 0, Z) NED → platform (0, −H, Z).
    const Vec3 h = expected_field_sensor(Vec3(20, 0, 45), 90, Vec3::UnitZ(), Mat3::Identity());
    EXPECT_NEAR(h.x(), 0, 1e-12);
    EXPECT_NEAR(h.y(), -20, 1e-12);
    EXPECT_NEAR(h.z(), 45, 1e-12);
}

}  // namespace
}  // namespace magcal
