// Monte Carlo with asserted statistics (als.md §9 setup: truth of §8.1, x = Hm·A·d + b + σn, directions
// uniform on the full sphere, the scale error measured on 2000 noise-free evaluation points):
//  * σ = 5 µT, N = 2000, 100 trials: ALS's mean field-norm bias within ±0.05 µT (reference −0.004),
//    OLS biased by more than 0.5 µT (reference −0.84);
//  * σ = 5 µT, N = 3000, 40 trials: mean σ̂ within 1% of σ and at least 90% of the trials within 3%;
//  * σ = 0.39 µT, N = 3000, 100 trials: the RMS bias error is within 15% of the mean Cramér–Rao bound
//    (uncertainty.md §2: ALS 0.0225 µT against a bound of 0.0217 µT).
#include <gtest/gtest.h>

#include <random>

#include "fit/ellipsoid_fit.hpp"
#include "fit/uncertainty.hpp"
#include "fit_test_support.hpp"

namespace magcal {
namespace {

using test::kHm;

EllipsoidFit fit_of(const std::vector<Vec3>& x, FitMethod m) {
    MomentAccumulator acc(x.front(), 50.0);
    for (const auto& p : x) acc.add(p);
    auto f = fit_ellipsoid(acc, m, kHm);
    EXPECT_TRUE(f.ok());
    return *f;
}

// Mean over the evaluation set of ‖Â⁻¹(x0 − b̂)‖ − Hm (als.md §9 "scale").
double scale_error(const EllipsoidFit& f, const std::vector<Vec3>& x0) {
    double s = 0;
    for (const auto& p : x0) s += (f.correction * (p - f.bias_uT)).norm() - kHm;
    return s / double(x0.size());
}

TEST(MonteCarlo, AlsIsUnbiasedInFieldNormWhereOlsIsNot) {
    std::mt19937_64 eval_rng(1000);
    const auto x0 = test::synth(eval_rng, 2000, 0.0);
    std::mt19937_64 rng(2024);
    const int trials = 100;
    double als = 0, ols = 0;
    for (int t = 0; t < trials; ++t) {
        const auto x = test::synth(rng, 2000, 5.0);
        als += scale_error(fit_of(x, FitMethod::als), x0);
        ols += scale_error(fit_of(x, FitMethod::ols), x0);
    }
    als /= trials;
    ols /= trials;
    std::printf("sigma=5 N=2000: mean field-norm bias ALS %+.4f uT, OLS %+.4f uT\n", als, ols);
    EXPECT_NEAR(als, 0.0, 0.05);
    EXPECT_LT(ols, -0.5);
}

TEST(MonteCarlo, SigmaHatWithinThreePercentAtN3000) {
    std::mt19937_64 rng(77);
    const int trials = 40;
    double sum = 0;
    int within = 0;
    for (int t = 0; t < trials; ++t) {
        const double ratio = fit_of(test::synth(rng, 3000, 5.0), FitMethod::als).sigma_uT / 5.0;
        sum += ratio;
        within += std::abs(ratio - 1) < 0.03;
    }
    std::printf("sigma=5 N=3000: mean sigma_hat/sigma %.4f, %d/%d trials within 3%%\n", sum / trials, within, trials);
    EXPECT_NEAR(sum / trials, 1.0, 0.01);
    EXPECT_GE(within, trials * 9 / 10);
}

TEST(MonteCarlo, AlsBiasErrorIsNearTheCramerRaoBound) {
    std::mt19937_64 rng(99);
    const int trials = 100;
    double err2 = 0, bound = 0;
    for (int t = 0; t < trials; ++t) {
        const auto x = test::synth(rng, 3000, 0.39);
        const auto f = fit_of(x, FitMethod::als);
        err2 += (f.bias_uT - test::table3_b()).squaredNorm();
        bound += cramer_rao_bound(x, f.correction, f.bias_uT, kHm, f.sigma_uT).bias_rms_uT;
    }
    const double rms = std::sqrt(err2 / trials);
    bound /= trials;
    std::printf("sigma=0.39 N=3000: ALS RMS bias error %.4f uT, Cramer-Rao bound %.4f uT\n", rms, bound);
    EXPECT_NEAR(bound, 0.0217, 0.0217 * 0.05);
    EXPECT_NEAR(rms / bound, 1.0, 0.15);
}

}  // namespace
}  // namespace magcal
