#include "fit/uncertainty.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace magcal {

CramerRaoBound cramer_rao_bound(std::span<const Vec3> raw_uT, const Mat3& correction, const Vec3& bias_uT,
                                double field_norm_uT, double sigma_uT) {
    using Mat9 = Eigen::Matrix<double, 9, 9>;
    using Vec9 = Eigen::Matrix<double, 9, 1>;
    CramerRaoBound out;
    const Mat3& p = correction;
    const Mat3 p_inv = p.inverse();
    // Entry k of (p11, p12, p22, p13, p23, p33) as the index pair of E_k.
    static constexpr int kPair[6][2] = {{0, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}, {2, 2}};
    Mat9 info = Mat9::Zero();
    for (const Vec3& x : raw_uT) {
        const Vec3 h = p * (x - bias_uT);
        if (!(h.squaredNorm() > 0)) continue;
        const Vec3 u = h.normalized();
        const Vec3 pu = p * u;
        const double pu_norm = pu.norm();
        const Vec3 w = p_inv * u;
        Vec9 g;
        for (int k = 0; k < 6; ++k) {
            const int i = kPair[k][0], j = kPair[k][1];
            const double uew = i == j ? u[i] * w[i] : u[i] * w[j] + u[j] * w[i];
            g[k] = -field_norm_uT * uew / pu_norm;
        }
        g.tail<3>() = pu / pu_norm;
        info.selfadjointView<Eigen::Lower>().rankUpdate(g);
    }
    info = info.selfadjointView<Eigen::Lower>();
    Eigen::SelfAdjointEigenSolver<Mat9> eig(info);
    const auto& ev = eig.eigenvalues();
    if (!(ev[0] > 1e-12 * ev[8])) {
        out.bias_rms_uT = out.correction_rel_rms = std::numeric_limits<double>::infinity();
        return out;
    }
    out.determined = true;
    out.covariance = sigma_uT * sigma_uT * eig.eigenvectors() * ev.cwiseInverse().asDiagonal() *
                     eig.eigenvectors().transpose();
    const auto& c = out.covariance;
    out.bias_rms_uT = std::sqrt(c(6, 6) + c(7, 7) + c(8, 8));
    const double p_var = c(0, 0) + c(2, 2) + c(5, 5) + 2 * (c(1, 1) + c(3, 3) + c(4, 4));
    out.correction_rel_rms = std::sqrt(p_var) / p.norm();
    return out;
}

}  // namespace magcal
