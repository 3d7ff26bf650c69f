#pragma once
// The Cramér–Rao bound of a magnitude-only calibration (uncertainty.md §1). Parameters
// θ = (p11, p12, p22, p13, p23, p33, b1, b2, b3) of x = b + Hm·P⁻¹u + e, P the symmetric correction A⁻¹,
// e ~ N(0, σ²I), unknown unit directions u. Each sample informs θ through its displacement along the
// ellipsoid's normal:
//   n = P u/|P u|,  g[b] = n,  g[p_k] = −Hm·uᵀE_k P⁻¹u/|P u|,  F = σ⁻² Σ g gᵀ,  C = F⁻¹,
// with u = normalize(P(x − b)) at the estimate. One O(N) pass over the samples kept for the fit.
#include <Eigen/Core>
#include <span>

#include "common/types.hpp"

namespace magcal {

struct CramerRaoBound {
    Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();  // C (µT², and 1 for P)
    double bias_rms_uT = 0.0;         // sqrt(C_b1b1 + C_b2b2 + C_b3b3)
    double correction_rel_rms = 0.0;  // sqrt(Σ_diag C_kk + 2 Σ_offdiag C_kk) / ‖P‖_F (a fraction, not %)
    bool determined = false;          // false: F singular (geometry cannot determine θ); bounds are +inf
};

CramerRaoBound cramer_rao_bound(std::span<const Vec3> raw_uT, const Mat3& correction, const Vec3& bias_uT,
                                double field_norm_uT, double sigma_uT);

}  // namespace magcal
