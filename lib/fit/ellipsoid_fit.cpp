#include "fit/ellipsoid_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once
#include <cmath>
#include <string>

namespace magcal {

std::string_view to_string(FitMethod m) {
    switch (m) {
        case FitMethod::als: return "als";
        case FitMethod::ols: return "ols";
        case FitMethod::sphere: return "sphere";
    }
    return "?";
}

std::optional<FitMethod> fit_method_from_string(std::string_view s) {
    if (s == "als") return FitMethod::als;
    if (s == "ols") return FitMethod::ols;
    if (s == "sphere") return FitMethod::sphere;
    return std::nullopt;
}

Calibration EllipsoidFit::calibration() const {
    Calibration c;
    c.correction = correction;
    c.bias_uT = bias_uT;
    c.field_norm_uT = field_norm_uT;
    c.sigma_uT = sigma_uT;
    return c;
}

namespace {

bool positive_definite(const Mat10& m) {
    Eigen::LLT<Mat10> llt(m);
    return llt.info() == Eigen::Success;
}

Mat3 moment_matrix2(const MomentAccumulator& a) {
    Mat3 s;
    s << a.moment(2, 0, 0), a.moment(1, 1, 0), a.moment(1, 0, 1),
         a.moment(1, 1, 0), a.moment(0, 2, 0), a.moment(0, 1, 1),
         a.moment(1, 0, 1), a.moment(0, 1, 1), a.moment(0, 0, 2);
    return s;
}

Result<EllipsoidFit> too_few(std::int64_t n, int needed) {
    return Result<EllipsoidFit>::fail(
        "too_few_samples", std::to_string(n) + " samples cannot determine the fit (at least " +
                               std::to_string(needed) + " are needed, several hundred recommended)");
}

// Sphere fit in normalised coordinates y (mean 0, RMS radius 1): minimise Σ(‖y‖² + uᵀy + k)².
Result<EllipsoidFit> fit_sphere_normalised(const MomentAccumulator& y, EllipsoidFit fit,
                                           std::optional<double> field_norm_uT) {
    Eigen::Matrix4d m;
    m.topLeftCorner<3, 3>() = moment_matrix2(y);
    const Vec3 s1(y.moment(1, 0, 0), y.moment(0, 1, 0), y.moment(0, 0, 1));
    m.topRightCorner<3, 1>() = s1;
    m.bottomLeftCorner<1, 3>() = s1.transpose();
    m(3, 3) = y.moment(0, 0, 0);
    Eigen::Vector4d rhs;
    rhs << y.moment(3, 0, 0) + y.moment(1, 2, 0) + y.moment(1, 0, 2),
        y.moment(2, 1, 0) + y.moment(0, 3, 0) + y.moment(0, 1, 2),
        y.moment(2, 0, 1) + y.moment(0, 2, 1) + y.moment(0, 0, 3),
        y.moment(2, 0, 0) + y.moment(0, 2, 0) + y.moment(0, 0, 2);
    rhs = -rhs;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(m);
    const Eigen::Vector4d ev = eig.eigenvalues();
    fit.conditioning = ev[3] > 0 ? ev[0] / ev[3] : 0.0;
    if (!(ev[0] > 1e-13 * ev[3]))
        return Result<EllipsoidFit>::fail("degenerate_samples",
                                          "the samples lie on a plane or a line: no sphere is determined");
    const Eigen::Vector4d w = eig.eigenvectors() * (ev.cwiseInverse().asDiagonal() *
                                                    (eig.eigenvectors().transpose() * rhs));
    const Vec3 c = -0.5 * w.head<3>();
    const double r2 = c.squaredNorm() - w[3];
    if (!(r2 > 0))
        return Result<EllipsoidFit>::fail("not_an_ellipsoid", "the sphere fit gave no real radius");
    const double rho = fit.data_rms_radius_uT;
    const double radius_uT = rho * std::sqrt(r2);
    fit.bias_uT = fit.data_mean_uT + rho * c;
    fit.field_norm_estimated = !field_norm_uT.has_value();
    fit.field_norm_uT = field_norm_uT ? *field_norm_uT : radius_uT;
    fit.correction = Mat3::Identity() * (fit.field_norm_uT / radius_uT);
    fit.distortion = Mat3::Identity() * (radius_uT / fit.field_norm_uT);
    fit.shape = Mat3::Identity() / (radius_uT * radius_uT);
    return fit;
}

}  // namespace

double als_phi(const PsiMatrices& psi, double s) {
    Eigen::SelfAdjointEigenSolver<Mat10> eig(psi.at(s), Eigen::EigenvaluesOnly);
    return eig.eigenvalues()[0];
}

AlsRoot find_als_root(const PsiMatrices& psi, double upper) {
    AlsRoot r;
    Eigen::SelfAdjointEigenSolver<Mat10> eig0(psi.psi0, Eigen::EigenvaluesOnly);
    r.phi0 = eig0.eigenvalues()[0];
    const double norm0 = eig0.eigenvalues()[9];
    // Fact 1 (als.md §3.4): data on a quadric to numerical resolution → ŝ = 0, ALS = OLS.
    if (r.phi0 <= 1e-13 * norm0 || !positive_definite(psi.psi0)) {
        r.below_resolution = true;
        return r;
    }
    // Fact 3: φ(upper) ≤ 0 in exact arithmetic. If not, fall back to OLS (als.md §7 row 4).
    if (!(upper > 0) || positive_definite(psi.at(upper))) {
        r.bracket_failed = true;
        return r;
    }
    double lo = 0.0, hi = upper;
    for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (positive_definite(psi.at(mid)))
            lo = mid;
        else
            hi = mid;
    }
    r.s = 0.5 * (lo + hi);
    return r;
}

Result<EllipsoidFit> fit_ellipsoid(const MomentAccumulator& acc, FitMethod method,
                                   std::optional<double> field_norm_uT) {
    if (field_norm_uT && !(std::isfinite(*field_norm_uT) && *field_norm_uT > 0))
        return Result<EllipsoidFit>::fail("invalid_field_norm", "the given field norm must be a positive number");
    const std::int64_t n = acc.count();
    const int needed = method == FitMethod::sphere ? 4 : 10;
    if (n < needed) return too_few(n, needed);
    for (double v : acc.sums())
        if (!std::isfinite(v))
            return Result<EllipsoidFit>::fail("invalid_samples",
                                              "the sample values are too large to fit (the moments overflowed)");

    // Normalisation (als.md §2): re-express the moments about x̄ with scale ρ, exactly.
    EllipsoidFit fit;
    fit.method = method;
    fit.samples = n;
    const Mat3 cov = acc.covariance_uT2();
    const double rho2 = cov.trace();
    const Vec3 mean = acc.mean_uT();
    const double spread_floor = 1e-6 * (acc.scale_uT() + (mean - acc.centre_uT()).norm());
    if (!(rho2 > spread_floor * spread_floor) || !std::isfinite(rho2))
        return Result<EllipsoidFit>::fail("degenerate_samples",
                                          "all samples are (nearly) identical: the sensor did not turn, or it is stuck");
    const double rho = std::sqrt(rho2);
    fit.data_mean_uT = mean;
    fit.data_rms_radius_uT = rho;
    const MomentAccumulator y = acc.recentred(mean, rho);
    for (double v : y.sums())
        if (!std::isfinite(v))
            return Result<EllipsoidFit>::fail("invalid_samples", "the sample values are too large to fit");
    if (method == FitMethod::sphere) return fit_sphere_normalised(y, fit, field_norm_uT);

    const PsiMatrices psi = build_psi(y.sums());
    double s = 0.0;
    if (method == FitMethod::als) {
        Eigen::SelfAdjointEigenSolver<Mat3> ceig(cov / rho2, Eigen::EigenvaluesOnly);
        const AlsRoot root = find_als_root(psi, ceig.eigenvalues()[0]);
        s = root.s;
        fit.lambda_min_psi0 = root.phi0;
        fit.root_fallback = root.bracket_failed;
    }
    Eigen::SelfAdjointEigenSolver<Mat10> eig(psi.at(s));
    if (method == FitMethod::ols) fit.lambda_min_psi0 = eig.eigenvalues()[0];
    fit.s_hat = s;
    fit.conditioning = eig.eigenvalues()[9] > 0 ? eig.eigenvalues()[1] / eig.eigenvalues()[9] : 0.0;
    const Vec10 beta = eig.eigenvectors().col(0);

    // Sign-invariant route to the ellipsoid (als.md §4.1).
    const Mat3 qt = quadric_matrix(beta);
    const Vec3 ut = quadric_linear(beta);
    const double kt = quadric_constant(beta);
    Eigen::SelfAdjointEigenSolver<Mat3> qeig(qt);
    const Vec3 d = qeig.eigenvalues();
    const Mat3& v = qeig.eigenvectors();
    const double dmax = d.cwiseAbs().maxCoeff();
    if (!(d.cwiseAbs().minCoeff() > 1e-10 * dmax))
        return Result<EllipsoidFit>::fail("not_an_ellipsoid",
                                          "the fitted quadric is degenerate (a cylinder, paraboloid or plane), not an ellipsoid");
    const Vec3 c = -0.5 * (v * (d.cwiseInverse().asDiagonal() * (v.transpose() * ut)));
    const double k = c.dot(qt * c) - kt;
    const Vec3 e_y = d / k;  // eigenvalues of E_y = Q̃/K
    if (!(e_y.minCoeff() > 0)) {
        const bool mixed = d.minCoeff() < 0 && d.maxCoeff() > 0;
        return Result<EllipsoidFit>::fail(
            "not_an_ellipsoid", mixed ? "the fitted quadric is a hyperboloid, not an ellipsoid"
                                      : "the fitted quadric is an imaginary ellipsoid (no real points)");
    }
    // Back to raw coordinates: b = x̄ + ρ c_y, E_x = E_y/ρ², A⁻¹ = (Hm² E_x)^½ (als.md §2, §4.1).
    const Vec3 e_x = e_y / rho2;
    fit.bias_uT = mean + rho * c;
    fit.shape = v * e_x.asDiagonal() * v.transpose();
    fit.field_norm_estimated = !field_norm_uT.has_value();
    fit.field_norm_uT = field_norm_uT ? *field_norm_uT : std::pow(e_x.prod(), -1.0 / 6.0);
    const Vec3 root = e_x.cwiseSqrt() * fit.field_norm_uT;
    fit.correction = v * root.asDiagonal() * v.transpose();
    fit.distortion = v * root.cwiseInverse().asDiagonal() * v.transpose();
    fit.sigma_uT = rho * std::sqrt(s);
    fit.sigma_dof_corrected_uT = n > 9 ? fit.sigma_uT * std::sqrt(double(n) / double(n - 9)) : fit.sigma_uT;
    return fit;
}

}  // namespace magcal
