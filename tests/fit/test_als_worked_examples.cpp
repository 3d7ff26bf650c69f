// Known answers: the worked examples of als.md §8.2 (tests 1 and 2) and §8.3 (N = 1000 file), to the
// tolerances of als.md §8.3: 1e-8 relative on σ̂, 1e-8 µT on b̂, 1e-9 on the entries of Â and Â⁻¹.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "fit/als_matrices.hpp"
#include "fit/ellipsoid_fit.hpp"
#include "fit_test_support.hpp"

namespace magcal {
namespace {

using test::kHm;

MomentAccumulator accumulate(const std::vector<Vec3>& x) {
    MomentAccumulator acc(x.front(), 50.0);  // a provisional centre: the result must not depend on it
    for (const auto& p : x) acc.add(p);
    return acc;
}

void expect_mat_near(const Mat3& got, const Mat3& want, double tol, const char* what) {
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(got(i, j), want(i, j), tol) << what << "(" << i << "," << j << ")";
}
void expect_vec_near(const Vec3& got, const Vec3& want, double tol, const char* what) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], want[i], tol) << what << "[" << i << "]";
}

// §8.2 test 2 input (µT), d = (i,j,k) with i slowest.
std::vector<Vec3> test2_points() {
    const double t[26][3] = {
        {-28.542, 13.002, -58.810}, {-37.747, 4.345, -26.551},  {-30.166, 12.023, 6.338},
        {-35.332, 45.516, -66.927}, {-53.940, 45.843, -26.491}, {-37.217, 44.073, 12.661},
        {-28.160, 77.459, -59.442}, {-36.369, 84.779, -27.170}, {-29.476, 77.127, 5.009},
        {4.619, 4.261, -67.162},    {3.198, -12.323, -27.307},  {3.194, 3.513, 12.673},
        {5.483, 44.241, -83.584},   {2.769, 43.534, 27.794},    {5.214, 84.775, -68.380},
        {5.708, 101.509, -28.370},  {3.684, 84.024, 11.845},    {37.693, 11.082, -60.295},
        {44.865, 3.589, -28.824},   {36.216, 10.773, 3.991},    {45.875, 43.392, -68.797},
        {61.826, 42.860, -28.763},  {43.893, 43.379, 11.085},   {39.137, 76.152, -61.530},
        {46.717, 83.450, -28.933},  {37.782, 76.350, 3.445}};
    std::vector<Vec3> x;
    for (const auto& r : t) x.emplace_back(r[0], r[1], r[2]);
    return x;
}

TEST(AlsWorkedExample, Test1NoiseFreeGivesExactTruthAndZeroSigma) {
    // Known answer (§8.2 test 1): ŝ = 0, σ̂ = 0, b̂ = b, Â⁻¹ = P⁻¹ to 1e-9, for ALS and OLS.
    std::vector<Vec3> x;
    for (const auto& d : test::directions26()) x.push_back(kHm * test::table3_A() * d + test::table3_b());
    const auto acc = accumulate(x);
    for (FitMethod m : {FitMethod::als, FitMethod::ols}) {
        auto fit = fit_ellipsoid(acc, m, kHm);
        ASSERT_TRUE(fit.ok()) << fit.error().message;
        EXPECT_EQ(fit->s_hat, 0.0);
        EXPECT_EQ(fit->sigma_uT, 0.0);
        expect_vec_near(fit->bias_uT, test::table3_b(), 1e-9, "b");
        expect_mat_near(fit->correction, test::table3_P_inverse(), 1e-9, "Ainv");
        expect_mat_near(fit->distortion, test::table3_P(), 1e-9, "A");
    }
}

TEST(AlsWorkedExample, Test2IntermediateValues) {
    // Known answers: the intermediate values printed in §8.2 (normalised coordinates, sums).
    const auto x = test2_points();
    const auto acc = accumulate(x);
    const Vec3 mean = acc.mean_uT();
    expect_vec_near(mean, Vec3(4.2663076923, 44.1818461538, -27.7882692308), 1e-9, "mean");
    const double rho = std::sqrt(acc.covariance_uT2().trace());
    EXPECT_NEAR(rho, 56.948576152268, 1e-10);
    const auto y = acc.recentred(mean, rho);
    const PsiMatrices psi = build_psi(y.sums());
    EXPECT_NEAR(psi.psi0.trace(), 89.3819871056, 1e-9);
    EXPECT_NEAR(psi.psi0(0, 0), 5.2426131449, 1e-9);
    EXPECT_NEAR(psi.psi0(9, 9), 26.0, 1e-12);
    EXPECT_NEAR(psi.psi1.trace(), -442.0, 1e-9);
    EXPECT_NEAR(psi.psi1(0, 0), -53.8312083427, 1e-9);
    for (int p : {0, 2, 5}) EXPECT_NEAR(psi.psi2(p, p), 78.0, 1e-12);
    for (int p : {1, 3, 4}) EXPECT_NEAR(psi.psi2(p, p), 104.0, 1e-12);
    EXPECT_NEAR(psi.psi2(0, 2), 26.0, 1e-12);
    EXPECT_NEAR(psi.psi2(0, 5), 26.0, 1e-12);
    EXPECT_NEAR(psi.psi2(2, 5), 26.0, 1e-12);
    EXPECT_NEAR(psi.psi2.cwiseAbs().sum(), 3 * 78.0 + 3 * 104.0 + 6 * 26.0, 1e-9);  // zeros elsewhere
    Eigen::SelfAdjointEigenSolver<Mat10> e0(psi.psi0);
    EXPECT_NEAR(e0.eigenvalues()[0] / 6.113949376e-4, 1.0, 1e-8);
    Eigen::SelfAdjointEigenSolver<Mat3> ec(acc.covariance_uT2() / (rho * rho));
    EXPECT_NEAR(ec.eigenvalues()[0], 0.3142711736, 1e-10);
    const AlsRoot root = find_als_root(psi, ec.eigenvalues()[0]);
    EXPECT_FALSE(root.below_resolution);
    EXPECT_FALSE(root.bracket_failed);
    EXPECT_NEAR(root.s / 2.357012644e-5, 1.0, 1e-9);
    // The root is the first zero of φ: φ > 0 just below, < 0 just above.
    EXPECT_GT(als_phi(psi, 0.999 * root.s), 0.0);
    EXPECT_LT(als_phi(psi, 1.001 * root.s), 0.0);
}

TEST(AlsWorkedExample, Test2OutputsAlsAndOls) {
    // Known answers: the §8.2 output table (σ̂, b̂, Â⁻¹, Â for OLS and ALS).
    const auto acc = accumulate(test2_points());
    auto als = fit_ellipsoid(acc, FitMethod::als, kHm);
    auto ols = fit_ellipsoid(acc, FitMethod::ols, kHm);
    ASSERT_TRUE(als.ok() && ols.ok());
    EXPECT_NEAR(als->sigma_uT / 0.2764800672, 1.0, 1e-8);
    expect_vec_near(als->bias_uT, Vec3(4.2573212904, 44.3822780365, -27.7804449083), 1e-8, "ALS b");
    expect_vec_near(ols->bias_uT, Vec3(4.2573214880, 44.3822775946, -27.7804448237), 1e-8, "OLS b");
    Mat3 als_ainv, als_a, ols_ainv, ols_a;
    als_ainv << 0.9682840332, -0.0018714247, 0.0238024512, -0.0018714247, 0.9804033248, 0.0104545205,
        0.0238024512, 0.0104545205, 1.0040185108;
    als_a << 1.0333619217, 0.0022339970, -0.0245213627, 0.0022339970, 1.0201064781, -0.0106750011,
        -0.0245213627, -0.0106750011, 0.9966900607;
    ols_ainv << 0.9682360949, -0.0018707386, 0.0238017971, -0.0018707386, 0.9803578754, 0.0104541070,
        0.0238017971, 0.0104541070, 1.0039726236;
    ols_a << 1.0334131059, 0.0022334823, -0.0245230174, 0.0022334823, 1.0201537690, -0.0106755476,
        -0.0245230174, -0.0106755476, 0.9967356396;
    expect_mat_near(als->correction, als_ainv, 1e-9, "ALS Ainv");
    expect_mat_near(als->distortion, als_a, 1e-9, "ALS A");
    expect_mat_near(ols->correction, ols_ainv, 1e-9, "OLS Ainv");
    expect_mat_near(ols->distortion, ols_a, 1e-9, "OLS A");
    // The dof-corrected σ̂ of §8.2's note: 0.2764800672·√(26/17) = 0.342.
    EXPECT_NEAR(als->sigma_dof_corrected_uT, 0.342, 0.0005);
}

std::vector<Vec3> read_points_csv(const std::string& path) {
    std::ifstream in(path);
    std::vector<Vec3> x;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream s(line);
        Vec3 p;
        s >> p.x() >> p.y() >> p.z();
        x.push_back(p);
    }
    return x;
}

Mat3 json_mat(const nlohmann::json& j) {
    Mat3 m;
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) m(i, k) = j[i][k].get<double>();
    return m;
}
Vec3 json_vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

TEST(AlsWorkedExample, FileN1000MatchesExpectedJson) {
    // Known answers: als_test_expected_N1000.json (§8.3), OLS and ALS.
    const auto x = read_points_csv(MAGCAL_TEST_DATA_DIR "/als/als_test_points_N1000_sigma0.39.csv");
    ASSERT_EQ(x.size(), 1000u);
    std::ifstream jf(MAGCAL_TEST_DATA_DIR "/als/als_test_expected_N1000.json");
    const auto expected = nlohmann::json::parse(jf);
    const auto acc = accumulate(x);
    for (FitMethod m : {FitMethod::als, FitMethod::ols}) {
        const auto& e = expected[std::string(to_string(m))];
        auto fit = fit_ellipsoid(acc, m, kHm);
        ASSERT_TRUE(fit.ok());
        SCOPED_TRACE(std::string(to_string(m)));
        EXPECT_NEAR(fit->data_rms_radius_uT, e["r"].get<double>(), 1e-9);
        expect_vec_near(fit->data_mean_uT, json_vec(e["mean"]), 1e-10, "mean");
        if (m == FitMethod::als) {
            EXPECT_NEAR(fit->s_hat / e["s_norm"].get<double>(), 1.0, 2e-8);
            EXPECT_NEAR(fit->sigma_uT / e["sigma_hat"].get<double>(), 1.0, 1e-8);
        }
        expect_vec_near(fit->bias_uT, json_vec(e["b"]), 1e-8, "b");
        expect_mat_near(fit->correction, json_mat(e["Ainv"]), 1e-9, "Ainv");
        expect_mat_near(fit->distortion, json_mat(e["A"]), 1e-9, "A");
    }
    // And against the truth (§8.3 remark): ‖b̂ − b‖ = 0.047 µT, max|Â − P| = 6.5e-4.
    auto als = fit_ellipsoid(acc, FitMethod::als, kHm);
    EXPECT_NEAR((als->bias_uT - test::table3_b()).norm(), 0.047, 0.0015);
    EXPECT_NEAR((als->distortion - test::table3_P()).cwiseAbs().maxCoeff(), 6.5e-4, 0.3e-4);
}

}  // namespace
}  // namespace magcal
