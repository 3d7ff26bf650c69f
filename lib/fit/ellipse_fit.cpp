#include "fit/ellipse_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>

namespace magcal {

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// Exponents (of y1, y2) and factors c_p of z(y) = [y1², 2y1y2, y2², y1, y2, 1].
constexpr std::array<std::array<int, 2>, 6> kExp{{{2, 0}, {1, 1}, {0, 2}, {1, 0}, {0, 1}, {0, 0}}};
constexpr std::array<double, 6> kFactor{1, 2, 1, 1, 1, 1};
// t_k(x; s) = Σ_j h[k][j] s^j x^(k−2j) (als.md §3.1).
constexpr double kHermite[5][3] = {{1, 0, 0}, {1, 0, 0}, {1, -1, 0}, {1, -3, 0}, {1, -6, 3}};

struct Moments {
    double m[5][5] = {};  // m[a][b] = Σ y1^a y2^b, a + b ≤ 4
};

// Ψ(s): entry (p, q) is c_p c_q Σ E-corrected y1^(e1) y2^(e2) with e = e_p + e_q (als.md §3.3).
Mat6 psi(const Moments& mo, double s) {
    Mat6 out;
    for (int p = 0; p < 6; ++p)
        for (int q = p; q < 6; ++q) {
            const int e1 = kExp[p][0] + kExp[q][0], e2 = kExp[p][1] + kExp[q][1];
            double v = 0;
            for (int j1 = 0; 2 * j1 <= e1; ++j1)
                for (int j2 = 0; 2 * j2 <= e2; ++j2)
                    v += kHermite[e1][j1] * kHermite[e2][j2] * std::pow(s, j1 + j2) * mo.m[e1 - 2 * j1][e2 - 2 * j2];
            out(p, q) = out(q, p) = kFactor[p] * kFactor[q] * v;
        }
    return out;
}

bool positive_definite(const Mat6& m) {
    Eigen::LLT<Mat6> llt(m);
    return llt.info() == Eigen::Success;
}

}  // namespace

Mat2 EllipseFit::circle_map(double radius) const {
    Eigen::SelfAdjointEigenSolver<Mat2> e(radius * radius * shape);
    return e.operatorSqrt();
}

Result<EllipseFit> fit_ellipse(std::span<const Vec2> points) {
    const auto n = std::int64_t(points.size());
    if (n < 6) return Result<EllipseFit>::fail("too_few_samples", "an ellipse needs at least 6 points");
    Vec2 mean = Vec2::Zero();
    for (const auto& p : points) mean += p;
    mean /= double(n);
    double ms = 0;
    Mat2 cov = Mat2::Zero();
    for (const auto& p : points) {
        const Vec2 d = p - mean;
        ms += d.squaredNorm();
        cov += d * d.transpose();
    }
    const double rho = std::sqrt(ms / double(n));
    if (!(rho > 0) || !std::isfinite(rho))
        return Result<EllipseFit>::fail("degenerate_samples", "the points do not spread in the plane");
    cov /= double(n) * rho * rho;

    Moments mo;
    for (const auto& p : points) {
        const Vec2 y = (p - mean) / rho;
        double a1 = 1;
        for (int a = 0; a <= 4; ++a, a1 *= y.x()) {
            double b1 = 1;
            for (int b = 0; a + b <= 4; ++b, b1 *= y.y()) mo.m[a][b] += a1 * b1;
        }
    }

    EllipseFit f;
    f.samples = n;
    // Bisection for the first s at which Ψ(s) stops being positive definite (als.md §3.4, root finder R1).
    const double upper = Eigen::SelfAdjointEigenSolver<Mat2>(cov, Eigen::EigenvaluesOnly).eigenvalues()(0);
    double lo = 0, hi = upper;
    if (!positive_definite(psi(mo, 0.0))) {
        hi = 0;  // noise-free (or below resolution): ŝ = 0
    } else if (positive_definite(psi(mo, hi))) {
        f.root_fallback = true;
        hi = 0;
    } else {
        while (hi - lo > 1e-12 * hi) {
            const double mid = 0.5 * (lo + hi);
            (positive_definite(psi(mo, mid)) ? lo : hi) = mid;
        }
    }
    f.s_hat = hi;
    Eigen::SelfAdjointEigenSolver<Mat6> es(psi(mo, f.s_hat));
    const Vec6 beta = es.eigenvectors().col(0);
    const auto ev = es.eigenvalues().cwiseAbs();
    f.conditioning = ev.maxCoeff() > 0 ? es.eigenvalues()(1) / ev.maxCoeff() : 0.0;

    // Sign-invariant centre and shape (als.md §4.1): c = −½Q̃⁻¹ũ, E = Q̃ / (cᵀQ̃c − k̃).
    Mat2 q;
    q << beta(0), beta(1), beta(1), beta(2);
    const Vec2 u(beta(3), beta(4));
    if (!(std::abs(q.determinant()) > 1e-14 * q.squaredNorm()))
        return Result<EllipseFit>::fail("not_an_ellipse", "the points fit no ellipse (parabola or degenerate conic)");
    const Vec2 cy = -0.5 * q.ldlt().solve(u);
    const double r = cy.dot(q * cy) - beta(5);
    const Mat2 ey = q / r;
    Eigen::SelfAdjointEigenSolver<Mat2> ee(ey, Eigen::EigenvaluesOnly);
    if (!std::isfinite(r) || !(ee.eigenvalues()(0) > 0))
        return Result<EllipseFit>::fail("not_an_ellipse", "the points fit a hyperbola or an imaginary ellipse, not an ellipse");

    f.centre = mean + rho * cy;
    f.shape = ey / (rho * rho);
    f.sigma = rho * std::sqrt(f.s_hat);
    f.mean_radius = std::pow(f.shape.determinant(), -0.25);
    return f;
}

}  // namespace magcal
