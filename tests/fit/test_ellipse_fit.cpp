// Known answers for the adjusted-least-squares ellipse: centre, shape and σ̂ of a noisy ellipse; the
// estimate does not shrink with noise (consistency), unlike the ordinary algebraic fit it corrects.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <random>

#include "fit/ellipse_fit.hpp"

namespace magcal {
namespace {

std::vector<Vec2> noisy_ellipse(std::mt19937_64& rng, int n, double sigma, const Mat2& m, const Vec2& c) {
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<Vec2> p;
    for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * i / n;
        p.push_back(m * Vec2(std::cos(t), std::sin(t)) + c + sigma * Vec2(g(rng), g(rng)));
    }
    return p;
}

TEST(EllipseFit, KnownEllipseCentreShapeAndSigma) {
    // Truth: p = M u + c, M = [[22, 1.5], [1.5, 19]], c = (12, −7.5), σ = 0.3 µT, N = 4000.
    // Known answer: centre within 0.05 µT, circle map M⁻¹·R within 0.3%, σ̂ within 5% of 0.3.
    std::mt19937_64 rng(5);
    Mat2 m;
    m << 22, 1.5, 1.5, 19;
    const Vec2 c(12, -7.5);
    const auto p = noisy_ellipse(rng, 4000, 0.3, m, c);
    auto f = fit_ellipse(p);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_LT((f->centre - c).norm(), 0.05);
    const Mat2 expect_shape = (m * m.transpose()).inverse();
    EXPECT_LT((f->shape - expect_shape).norm() / expect_shape.norm(), 0.006);
    EXPECT_NEAR(f->sigma, 0.3, 0.015);
    EXPECT_FALSE(f->root_fallback);
}

TEST(EllipseFit, ConsistentAtHighNoise) {
    // σ = 3 µT on a 20 µT circle: the ALS mean radius stays within 1% of 20 (averaged over 20 sets),
    // where noise inflates the plain radius √(R² + 2σ²) by 2.2%.
    double sum = 0;
    for (int k = 0; k < 20; ++k) {
        std::mt19937_64 rng(100 + k);
        const auto p = noisy_ellipse(rng, 2000, 3.0, 20 * Mat2::Identity(), Vec2(3, 4));
        auto f = fit_ellipse(p);
        ASSERT_TRUE(f.ok());
        sum += f->mean_radius;
    }
    EXPECT_NEAR(sum / 20, 20.0, 0.2);
}

TEST(EllipseFit, LineIsNotAnEllipse) {
    // Known answer: collinear points fit no ellipse.
    std::vector<Vec2> p;
    for (int i = 0; i < 100; ++i) p.push_back(Vec2(i, 2 * i + 1));
    auto f = fit_ellipse(p);
    EXPECT_FALSE(f.ok());
}

}  // namespace
}  // namespace magcal
