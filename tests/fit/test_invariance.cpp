// Known answers (als.md §3.5, §10 step 9): ALS2 is equivariant under similarities. Shifting all samples
// by t gives the same Â and b̂ + t; rotating by R gives b̂ → R b̂ and Q → R Q Rᵀ (Â⁻¹ → R Â⁻¹ Rᵀ);
// the provisional centre/scale of the accumulator does not change the result (als.md §2).
#include <gtest/gtest.h>

#include <random>

#include "fit/ellipsoid_fit.hpp"
#include "fit_test_support.hpp"

namespace magcal {
namespace {

EllipsoidFit fit_points(const std::vector<Vec3>& x, const Vec3& centre, double scale) {
    MomentAccumulator acc(centre, scale);
    for (const auto& p : x) acc.add(p);
    auto f = fit_ellipsoid(acc, FitMethod::als, test::kHm);
    EXPECT_TRUE(f.ok());
    return *f;
}

std::vector<Vec3> base_points() {
    std::mt19937_64 rng(11);
    return test::synth(rng, 500, 0.39);
}

TEST(AlsInvariance, ShiftMovesBiasOnly) {
    const auto x = base_points();
    const Vec3 t(100, -50, 20);  // als.md §2: changes the result by < 1e-8
    std::vector<Vec3> xs;
    for (const auto& p : x) xs.push_back(p + t);
    const auto a = fit_points(x, x[0], 50);
    const auto b = fit_points(xs, xs[0], 50);
    EXPECT_LT((b.bias_uT - (a.bias_uT + t)).norm(), 1e-8);
    EXPECT_LT((b.correction - a.correction).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(b.sigma_uT / a.sigma_uT, 1.0, 1e-7);
}

TEST(AlsInvariance, RotationRotatesBiasAndQuadric) {
    const auto x = base_points();
    const Mat3 r = Eigen::AngleAxisd(0.7, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
    std::vector<Vec3> xr;
    for (const auto& p : x) xr.push_back(r * p);
    const auto a = fit_points(x, x[0], 50);
    const auto b = fit_points(xr, xr[0], 50);
    EXPECT_LT((b.bias_uT - r * a.bias_uT).norm(), 1e-8);
    EXPECT_LT((b.correction - r * a.correction * r.transpose()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(b.sigma_uT / a.sigma_uT, 1.0, 1e-7);
}

TEST(AlsInvariance, ProvisionalCentreAndScaleDoNotMatter) {
    // als.md §2: offsets of (40,40,0) µT with a scale twice too large, or (56,56,56) µT, match to ≤ 1e-11
    // in the reference; we allow 1e-8 µT (our accumulation rounds differently).
    const auto x = base_points();
    const auto ref = fit_points(x, x[0], 56);
    for (const auto& [c, s] : {std::pair{Vec3(40, 40, 0), 112.0}, std::pair{Vec3(56, 56, 56), 56.0},
                               std::pair{Vec3::Zero().eval(), 30.0}}) {
        const auto f = fit_points(x, c, s);
        EXPECT_LT((f.bias_uT - ref.bias_uT).norm(), 1e-8);
        EXPECT_LT((f.correction - ref.correction).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_NEAR(f.sigma_uT / ref.sigma_uT, 1.0, 1e-7);
    }
}

TEST(AlsInvariance, UniformScalingScalesBiasAndSigma) {
    // y → a·y: b̂ → a·b̂, σ̂ → a·σ̂, the estimated field norm → a·Hm, the correction (Hm estimated) unchanged.
    const auto x = base_points();
    std::vector<Vec3> xs;
    for (const auto& p : x) xs.push_back(2.5 * p);
    MomentAccumulator a(x[0], 50), b(xs[0], 50);
    for (size_t i = 0; i < x.size(); ++i) {
        a.add(x[i]);
        b.add(xs[i]);
    }
    auto fa = fit_ellipsoid(a, FitMethod::als, std::nullopt);
    auto fb = fit_ellipsoid(b, FitMethod::als, std::nullopt);
    ASSERT_TRUE(fa.ok() && fb.ok());
    EXPECT_TRUE(fa->field_norm_estimated);
    EXPECT_LT((fb->bias_uT - 2.5 * fa->bias_uT).norm(), 1e-8);
    EXPECT_NEAR(fb->sigma_uT / fa->sigma_uT, 2.5, 1e-7);
    EXPECT_NEAR(fb->field_norm_uT / fa->field_norm_uT, 2.5, 1e-9);
    EXPECT_LT((fb->correction - fa->correction).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(fa->correction.determinant(), 1.0, 1e-12);  // geometric-mean Hm keeps the volume
}

}  // namespace
}  // namespace magcal
