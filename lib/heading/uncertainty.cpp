#include "heading/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "heading/heading.hpp"

namespace magcal {
namespace {

// Index pairs (row, col) of the six independent entries of symmetric P, in θ order.
constexpr int kP[6][2] = {{0, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}, {2, 2}};

}  // namespace

bool accuracy_known(const Calibration& cal) { return std::isfinite(cal.sigma_uT) && cal.sigma_uT > 0; }

ParamCovariance full_sphere_covariance(double sigma_uT, int samples, double field_norm_uT) {
    ParamCovariance c = ParamCovariance::Zero();
    if (samples <= 0 || !(field_norm_uT > 0)) return c;
    const double s2n = sigma_uT * sigma_uT / samples;
    const double p = 15.0 * s2n / (field_norm_uT * field_norm_uT);
    for (int k = 0; k < 6; ++k) {
        for (int l = 0; l < 6; ++l) {
            const bool dk = kP[k][0] == kP[k][1], dl = kP[l][0] == kP[l][1];
            if (dk && dl) c(k, l) = p * ((k == l ? 0.5 : 0.0) - 0.1);   // inverse of (2I + 11ᵀ)/15 block
            else if (k == l) c(k, l) = p / 4.0;                          // off-diagonal p_kl: 1 / (4/15)
        }
    }
    for (int i = 6; i < 9; ++i) c(i, i) = 3.0 * s2n;
    return c;
}

std::optional<ParamCovariance> effective_covariance(const Calibration& cal, const CalibrationQuality& q) {
    if (q.covariance) return q.covariance;
    if (q.samples > 0 && cal.sigma_uT > 0 && cal.field_norm_uT > 0)
        return full_sphere_covariance(cal.sigma_uT, q.samples, cal.field_norm_uT);
    return std::nullopt;
}

FieldCovariance field_covariance(const Calibration& cal, const std::optional<ParamCovariance>& cov,
                                 const Vec3& h_sensor) {
    FieldCovariance out;
    const Mat3& p = cal.correction;
    out.noise = cal.sigma_uT * cal.sigma_uT * p * p.transpose();
    if (!cov) return out;
    const Vec3 d = p.ldlt().solve(h_sensor);   // x − b = P⁻¹ h
    Eigen::Matrix<double, 3, 9> g;
    for (int k = 0; k < 6; ++k) {
        const int r = kP[k][0], c = kP[k][1];
        Vec3 col = Vec3::Zero();
        col(r) += d(c);
        if (r != c) col(c) += d(r);   // E_k has two 1s off the diagonal
        g.col(k) = col;
    }
    g.rightCols<3>() = -p;
    out.calibration = g * (*cov) * g.transpose();
    return out;
}

double heading_sigma_deg(const Vec3& h, const Mat3& sigma, const Vec3* gravity) {
    const Eigen::RowVector3d j = heading_jacobian(h, gravity);
    if (j.isZero(0.0)) return kNaN;
    const double var = (j * sigma * j.transpose())(0, 0);
    return std::sqrt(std::max(var, 0.0)) * 180.0 / std::numbers::pi;
}

}  // namespace magcal
