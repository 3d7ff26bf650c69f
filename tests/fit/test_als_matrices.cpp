// Known answers for the Ψ assembly (als.md §3.2, §3.3, §10 step 3): the moment form equals the
// per-sample t_k product formula, Ψ0 = ZᵀZ, and the closed quadratic forms; plus the bracket identity
// of §3.4 fact 3 (a plane β gives βᵀΨ(s)β = N(λ_min(C) − s)).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "fit/als_matrices.hpp"
#include "fit/moment_accumulator.hpp"
#include "fit_test_support.hpp"

namespace magcal {
namespace {

// t_k(x; s) by the recurrence t_{k+1} = x t_k − k s t_{k−1} (als.md §3.1).
double hermite_t(int k, double x, double s) {
    double t0 = 1, t1 = x;
    if (k == 0) return t0;
    for (int j = 1; j < k; ++j) {
        const double t2 = x * t1 - j * s * t0;
        t0 = t1;
        t1 = t2;
    }
    return t1;
}

struct Fixture {
    std::vector<Vec3> y;  // normalised samples
    MomentAccumulator acc{Vec3::Zero(), 1.0};
    Fixture() {
        std::mt19937_64 rng(42);
        auto x = test::synth(rng, 200, 3.0);
        MomentAccumulator raw(x[0], 40.0);
        for (auto& p : x) raw.add(p);
        const Vec3 m = raw.mean_uT();
        const double rho = std::sqrt(raw.covariance_uT2().trace());
        for (auto& p : x) y.push_back((p - m) / rho);
        for (auto& p : y) acc.add(p);
    }
};

TEST(AlsMatrices, MomentFormEqualsPerSampleHermiteProducts) {
    // Known answer: Ψ(s)_pq = c_p c_q Σ_l Π_i t_{r_i}(y_li; s) (als.md §3.2) at s = 0, 0.01, 0.2.
    Fixture f;
    const PsiMatrices psi = build_psi(f.acc.sums());
    for (double s : {0.0, 0.01, 0.2}) {
        Mat10 direct = Mat10::Zero();
        for (int p = 0; p < 10; ++p)
            for (int q = 0; q < 10; ++q) {
                int r[3];
                for (int i = 0; i < 3; ++i) r[i] = kBasis[p].e[i] + kBasis[q].e[i];
                double sum = 0;
                for (const auto& y : f.y) sum += hermite_t(r[0], y.x(), s) * hermite_t(r[1], y.y(), s) * hermite_t(r[2], y.z(), s);
                direct(p, q) = kBasis[p].c * kBasis[q].c * sum;
            }
        EXPECT_LT((psi.at(s) - direct).cwiseAbs().maxCoeff(), 1e-10 * direct.cwiseAbs().maxCoeff()) << "s=" << s;
    }
}

TEST(AlsMatrices, Psi0EqualsZtZ) {
    // Known answer: Ψ0 = Σ z(y)z(y)ᵀ (als.md §3.3).
    Fixture f;
    Mat10 ztz = Mat10::Zero();
    for (const auto& y : f.y) ztz += monomial_vector(y) * monomial_vector(y).transpose();
    EXPECT_LT((build_psi(f.acc.sums()).psi0 - ztz).cwiseAbs().maxCoeff(), 1e-11 * ztz.norm());
}

TEST(AlsMatrices, ClosedQuadraticForms) {
    // Known answers (als.md §3.3): βᵀΨ0β = Σf², βᵀΨ1β = −Σ[2trQ̃ f + ‖2Q̃y+ũ‖²], βᵀΨ2β = N[(trQ̃)² + 2‖Q̃‖²_F].
    Fixture f;
    const PsiMatrices psi = build_psi(f.acc.sums());
    std::mt19937_64 rng(7);
    std::normal_distribution<double> g;
    for (int trial = 0; trial < 5; ++trial) {
        Vec10 beta;
        for (int i = 0; i < 10; ++i) beta[i] = g(rng);
        const Mat3 q = quadric_matrix(beta);
        const Vec3 u = quadric_linear(beta);
        double f2 = 0, f1 = 0;
        for (const auto& y : f.y) {
            const double fy = y.dot(q * y) + u.dot(y) + beta[9];
            EXPECT_NEAR(fy, beta.dot(monomial_vector(y)), 1e-12 * (1 + std::abs(fy)));
            f2 += fy * fy;
            f1 += 2 * q.trace() * fy + (2 * q * y + u).squaredNorm();
        }
        const double n = double(f.y.size());
        EXPECT_NEAR(beta.dot(psi.psi0 * beta), f2, 1e-10 * f2);
        EXPECT_NEAR(beta.dot(psi.psi1 * beta), -f1, 1e-10 * std::abs(f1));
        const double f0 = n * (q.trace() * q.trace() + 2 * q.squaredNorm());
        EXPECT_NEAR(beta.dot(psi.psi2 * beta), f0, 1e-10 * f0);
    }
}

TEST(AlsMatrices, PlaneBracketIdentity) {
    // Known answer (als.md §3.4 fact 3): β = (0, g, −gᵀȳ) with g the λ_min(C) eigenvector gives
    // βᵀΨ(s)β = N(λ_min(C) − s), so φ(λ_min(C)) ≤ 0.
    Fixture f;
    const PsiMatrices psi = build_psi(f.acc.sums());
    const double n = double(f.y.size());
    const Vec3 ybar = f.acc.mean_uT();
    const Mat3 c = f.acc.covariance_uT2();
    Eigen::SelfAdjointEigenSolver<Mat3> e(c);
    const Vec3 gv = e.eigenvectors().col(0);
    const Vec10 beta = quadric_vector(Mat3::Zero(), gv, -gv.dot(ybar));
    for (double s : {0.0, 0.5 * e.eigenvalues()[0], e.eigenvalues()[0]})
        EXPECT_NEAR(beta.dot(psi.at(s) * beta), n * (e.eigenvalues()[0] - s), 1e-9 * n);
}

}  // namespace
}  // namespace magcal
