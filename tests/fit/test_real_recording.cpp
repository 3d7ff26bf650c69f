// Known answers on a real sensor (tests/data/real/sunsided_hmc5883l, HMC5883L, Gauss): the full-sphere
// recording's |h| relative spread (std/mean) is 13.6% raw (SOURCE.md: 0.0761/0.5584) and must fall
// below 1% after calibration; the same calibration must also round the separate roll-and-tilt
// recording (raw 12.6%: 0.0603/0.4801), since SOURCE.md finds the distortion stable between the two.
// (The three static poses are not used: after calibration their |h| still differ by ~19%, so they
// were evidently not recorded in the same field as the sweeps.)
#include <gtest/gtest.h>

#include <fstream>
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
    EXPECT_EQ(rep.field_norm_source, "estimated");
    EXPECT_NEAR(rep.raw_norm_rel_spread, 0.136, 0.001);
    EXPECT_LT(rep.calibrated_norm_rel_spread, 0.01);
    // SOURCE.md's own fit: centre ≈ (−0.01, −0.11, 0.02) G, radii 0.47/0.55/0.58 G.
    EXPECT_NEAR(rep.bias_uT.y(), -11.0, 1.5);
    EXPECT_GT(rep.coverage, 0.7);
    EXPECT_NE(rep.verdict, Verdict::rejected);
    std::printf("sunsided full-sphere: raw spread %.4f -> %.4f, Hm_est %.2f uT, sigma %.3f uT, b (%.2f %.2f %.2f), "
                "coverage %.2f, verdict %s, outliers %lld\n",
                rep.raw_norm_rel_spread, rep.calibrated_norm_rel_spread, rep.field_norm_uT, rep.sigma_uT,
                rep.bias_uT.x(), rep.bias_uT.y(), rep.bias_uT.z(), rep.coverage,
                std::string(to_string(rep.verdict)).c_str(), (long long)rep.outliers_removed);

    const Calibration cal = rep.calibration();
    // Raw roll-and-tilt spread is 12.6% (0.0603/0.4801); the full-sphere calibration must round it too.
    EXPECT_LT(rel_spread(cal, read_gauss_csv_as_uT("roll-and-tilt-at-45-90")), 0.015);
}

}  // namespace
}  // namespace magcal
