// Known answers on a real sensor (tests/data/real/sunsided_hmc5883l, HMC5883L, Gauss): the full-sphere
// recording's |h| relative spread (std/mean) is 13.6% raw (SOURCE.md: 0.0761/0.5584) and must fall
// below 1% after calibration; the same calibration must also round the separate roll-and-tilt
// recording (raw 12.6%: 0.0603/0.4801), since SOURCE.md finds the distortion stable between the two.
// The full-sphere recording stays `good` (no state change, no false range or noise verdict), and with
// 5 % of its rows replaced by a copy shifted by 0.3 G (a second hard-iron state), at random rows or as
// one block, it is still fitted and never `not_an_ellipsoid`.
// (The three static poses are not used: after calibration their |h| still differ by ~19%, so they
// were evidently not recorded in the same field as the sweeps.)
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "fit/calibrator.hpp"

namespace magcal {
namespace {

std::vector<Vec3> read_gauss_csv_as_uT(const std::string& recording) {
    std::ifstream in(std::string(MAGCAL_TEST_DATA_DIR) + "/real/sunsided_hmc5883l/set-2/" + recording +
                     "/hmc5883l_mag_derived.csv");
    std::vector<Vec3> x;
    std::string line;
    std::getline(in, line);  // header t_s,mx_gauss,my_gauss,mz_gauss
    while (std::getline(in, line)) {
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream s(line);
        double t, a, b, c;
        if (s >> t >> a >> b >> c) x.emplace_back(100.0 * a, 100.0 * b, 100.0 * c);  // 1 G = 100 µT
    }
    return x;
}

double mean_norm(const Calibration& cal, const std::vector<Vec3>& x) {
    double s = 0;
    for (const auto& p : x) s += cal.apply(p).norm();
    return s / double(x.size());
}

double rel_spread(const Calibration& cal, const std::vector<Vec3>& x) {
    const double m = mean_norm(cal, x);
    double v = 0;
    for (const auto& p : x) v += std::pow(cal.apply(p).norm() - m, 2);
    return std::sqrt(v / double(x.size())) / m;
}

TEST(RealRecording, SunsidedFullSphereBecomesRound) {
    const auto x = read_gauss_csv_as_uT("full-sphere");
    ASSERT_EQ(x.size(), 8190u);
    const auto rep = calibrate(x);  // no reference field is known: Hm estimated
    ASSERT_TRUE(rep.fitted);
    EXPECT_EQ(rep.field_norm_source, magcal::FieldNormSource::estimated);
    EXPECT_NEAR(rep.raw_norm_rel_spread, 0.136, 0.001);
    EXPECT_LT(rep.calibrated_norm_rel_spread, 0.01);
    // SOURCE.md's own fit: centre ≈ (−0.01, −0.11, 0.02) G, radii 0.47/0.55/0.58 G.
    EXPECT_NEAR(rep.bias_uT.y(), -11.0, 1.5);
    EXPECT_GT(rep.coverage, 0.7);
    EXPECT_EQ(rep.verdict, Verdict::good) << ::testing::PrintToString(rep.reason_codes());
    EXPECT_EQ(rep.segments.size(), 1u);
    std::printf("sunsided full-sphere: raw spread %.4f -> %.4f, Hm_est %.2f uT, sigma %.3f uT, b (%.2f %.2f %.2f), "
                "coverage %.2f, verdict %s, outliers %lld\n",
                rep.raw_norm_rel_spread, rep.calibrated_norm_rel_spread, rep.field_norm_uT, rep.sigma_uT,
                rep.bias_uT.x(), rep.bias_uT.y(), rep.bias_uT.z(), rep.coverage,
                std::string(to_string(rep.verdict)).c_str(), (long long)rep.outliers_removed);

    const Calibration cal = rep.calibration();
    // Raw roll-and-tilt spread is 12.6% (0.0603/0.4801); the full-sphere calibration must round it too.
    EXPECT_LT(rel_spread(cal, read_gauss_csv_as_uT("roll-and-tilt-at-45-90")), 0.015);
}

TEST(RealRecording, SunsidedWithAShiftedFivePercentIsNotNotAnEllipsoid) {
    const auto clean = read_gauss_csv_as_uT("full-sphere");
    const auto ref = calibrate(clean);
    const Vec3 shift(30.0, 0.0, 0.0);  // 0.3 G
    const std::size_t k = clean.size() / 20;
    std::vector<std::vector<Vec3>> variants;
    {
        auto x = clean;
        std::mt19937_64 rng(5);
        std::vector<std::size_t> idx(x.size());
        for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
        std::shuffle(idx.begin(), idx.end(), rng);
        for (std::size_t j = 0; j < k; ++j) x[idx[j]] += shift;
        variants.push_back(std::move(x));
    }
    {
        auto x = clean;
        for (std::size_t j = 0; j < k; ++j) x[x.size() / 3 + j] += shift;
        variants.push_back(std::move(x));
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
        const auto rep = calibrate(variants[v]);
        std::printf("sunsided + 5%% shifted (%s): verdict %s, reasons %s, |db| %.3f uT vs clean, %lld outliers\n",
                    v == 0 ? "random rows" : "one block", std::string(to_string(rep.verdict)).c_str(),
                    ::testing::PrintToString(rep.reason_codes()).c_str(), (rep.bias_uT - ref.bias_uT).norm(),
                    (long long)rep.outliers_removed);
        EXPECT_TRUE(rep.fitted) << v;
        EXPECT_FALSE(rep.has_reason("not_an_ellipsoid")) << v;
        EXPECT_TRUE(rep.has_reason("outliers_removed") || rep.has_reason("state_change")) << v;
        EXPECT_LT((rep.bias_uT - ref.bias_uT).norm(), 1.0) << v;
    }
}

}  // namespace
}  // namespace magcal
