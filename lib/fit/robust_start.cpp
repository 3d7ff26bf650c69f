#include "fit/robust_start.hpp"

#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

#include "fit/als_matrices.hpp"
#include "fit/moment_accumulator.hpp"

namespace magcal {

namespace {

// SplitMix64: tiny, fast, and the same sequence on every platform (std:: distributions are not).
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    }
    std::size_t below(std::size_t n) { return std::size_t(next() % n); }
};

struct Candidate {
    Vec3 centre = Vec3::Zero();
    Mat3 shape = Mat3::Identity();
};

// The ellipsoid of a quadric β in the normalised frame (the sign-invariant route of als.md §4.1).
// False for anything else, and for ellipsoids no magnetometer makes: an axis ratio above 4 (the
// implausible_scale bounds [0.5, 2]) or radii far from the data's RMS radius (1 in this frame).
bool ellipsoid_of(const Vec10& beta, Candidate& out) {
    const Mat3 q = quadric_matrix(beta);
    Eigen::SelfAdjointEigenSolver<Mat3> es(q);
    const Vec3 d = es.eigenvalues();
    const double dmax = d.cwiseAbs().maxCoeff();
    if (!(dmax > 0) || !(d.cwiseAbs().minCoeff() > 1e-10 * dmax)) return false;
    const Mat3& v = es.eigenvectors();
    const Vec3 c = -0.5 * (v * (d.cwiseInverse().asDiagonal() * (v.transpose() * quadric_linear(beta))));
    const double k = c.dot(q * c) - quadric_constant(beta);
    const Vec3 e = d / k;
    if (!(e.minCoeff() > 0) || e.maxCoeff() > 16.0 * e.minCoeff()) return false;
    if (e.minCoeff() < 1e-2 || e.maxCoeff() > 1e2) return false;  // radii outside [0.1, 10]
    out.centre = c;
    out.shape = v * e.asDiagonal() * v.transpose();
    return out.centre.allFinite() && out.shape.allFinite();
}

double median_of(std::vector<double>& v) {
    const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

}  // namespace

RobustStart robust_start(std::span<const Vec3> x, const RobustStartOptions& o) {
    RobustStart out;
    const std::size_t n = x.size();
    if (n < 10) return out;
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : x) mean += p;
    mean /= double(n);
    double ms = 0;
    for (const Vec3& p : x) ms += (p - mean).squaredNorm();
    const double rho = std::sqrt(ms / double(n));
    if (!(rho > 0) || !std::isfinite(rho) || !mean.allFinite()) return out;

    // Candidates are scored on an evenly strided subsample (bounded cost, all of a sweep's time).
    const std::size_t m = std::min(n, std::size_t(std::max(o.subsample, 10)));
    std::vector<Vec3> y(m);
    for (std::size_t i = 0; i < m; ++i) y[i] = (x[i * n / m] - mean) / rho;
    std::vector<double> a(m);
    SplitMix64 rng{o.seed};
    double best = std::numeric_limits<double>::infinity();
    Candidate best_c;
    int needed = o.max_trials;
    int t = 0;
    for (; t < o.max_trials && (t < o.min_trials || t < needed); ++t) {
        std::size_t idx[9];
        for (int k = 0; k < 9; ++k) {
            bool again = true;
            while (again) {
                idx[k] = rng.below(m);
                again = std::find(idx, idx + k, idx[k]) != idx + k;
            }
        }
        // The quadric through the 9 samples: null vector of their design matrix (last column of Q of Mᵀ).
        Eigen::Matrix<double, 10, 9> mt;
        for (int k = 0; k < 9; ++k) mt.col(k) = monomial_vector(y[idx[k]]);
        Eigen::HouseholderQR<Eigen::Matrix<double, 10, 9>> qr(mt);
        const Vec10 beta = qr.householderQ() * Vec10::Unit(9);
        Candidate c;
        if (!ellipsoid_of(beta, c)) continue;
        for (std::size_t j = 0; j < m; ++j) a[j] = std::abs(relative_radial_residual(y[j], c.centre, c.shape));
        const double med = median_of(a);
        if (!(med < best)) continue;
        best = med;
        best_c = c;
        // Adaptive stop (RANSAC): trials for a clean 9-subset at the inlier fraction this candidate sees.
        const double gate = o.inlier_sigmas * 1.4826 * med;
        const double w = double(std::count_if(a.begin(), a.end(), [gate](double r) { return r <= gate; })) / double(m);
        const double w9 = std::pow(w, 9);
        needed = w9 >= 1.0 ? 0 : w9 <= 0.0 ? o.max_trials
                                           : int(std::ceil(std::log(1.0 - o.confidence) / std::log(1.0 - w9)));
    }
    out.trials = t;
    if (!std::isfinite(best)) return out;

    // C-steps (least trimmed squares): the OLS ellipsoid of the half of all samples closest to the
    // current one, repeated; from a candidate whose closest half is mostly inliers this converges to the
    // majority even when the candidate itself is poor. Then the inliers: |r| ≤ k·1.4826·median|r|.
    out.centre_uT = mean + rho * best_c.centre;
    out.shape = best_c.shape / (rho * rho);
    std::vector<double> r(n), abs_r(n);
    auto residuals = [&] {
        for (std::size_t i = 0; i < n; ++i) abs_r[i] = std::abs(r[i] = relative_radial_residual(x[i], out.centre_uT, out.shape));
        std::vector<double> tmp = abs_r;
        return median_of(tmp);
    };
    double med = residuals();
    for (int step = 0; step < o.refinements; ++step) {
        MomentAccumulator acc(mean, rho);
        for (std::size_t i = 0; i < n; ++i)
            if (abs_r[i] <= med) acc.add(x[i]);
        auto f = fit_ellipsoid(acc, FitMethod::ols);
        if (!f) break;
        Eigen::SelfAdjointEigenSolver<Mat3> es(f->shape, Eigen::EigenvaluesOnly);
        if (!(es.eigenvalues().minCoeff() > 0) || es.eigenvalues().maxCoeff() > 16.0 * es.eigenvalues().minCoeff()) break;
        const Vec3 keep_c = out.centre_uT;
        const Mat3 keep_e = out.shape;
        out.centre_uT = f->bias_uT;
        out.shape = f->shape;
        const double next = residuals();
        if (!(next < med)) {  // no better: keep the previous ellipsoid
            out.centre_uT = keep_c;
            out.shape = keep_e;
            med = residuals();
            break;
        }
        med = next;
    }
    out.residual_sigma = 1.4826 * med;
    const double gate = std::max(o.inlier_sigmas * out.residual_sigma, 1e-9);
    out.inlier.assign(n, 0);
    out.inliers = 0;
    for (std::size_t i = 0; i < n; ++i) out.inliers += (out.inlier[i] = abs_r[i] <= gate);
    out.found = true;
    return out;
}

Result<EllipsoidFit> fit_ellipsoid_robust(std::span<const Vec3> x, FitMethod method, std::optional<double> field_norm_uT,
                                          const RobustStartOptions& options) {
    const RobustStart rs = robust_start(x, options);
    if (!rs.found)
        return Result<EllipsoidFit>::fail("not_an_ellipsoid", "no consistent subset of the samples forms an ellipsoid");
    MomentAccumulator acc(rs.centre_uT, std::max(1e-9, std::pow(rs.shape.determinant(), -1.0 / 6.0)));
    for (std::size_t i = 0; i < x.size(); ++i)
        if (rs.inlier[i]) acc.add(x[i]);
    return fit_ellipsoid(acc, method, field_norm_uT);
}

}  // namespace magcal
