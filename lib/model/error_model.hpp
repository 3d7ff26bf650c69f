#pragma once
// The paper's magnetometer error model (Renaudin et al. 2010, section 4):
//   raw = S·M·(A_si·h + b_hi) + b_so + ε                      (eq. 7)
//       = A·h + b + ε,   A = S·M·A_si,  b = S·M·b_hi + b_so    (eqs. 8, 9)
// S: per-axis scale factors (eq. 2), M = N⁻¹: non-orthogonality, N's columns are the directions of the
// sensor's x, y, z axes (eq. 3), A_si: soft iron (eq. 6), b_hi: hard iron (eq. 5), b_so: offset (eq. 4).
// A magnitude-only calibration can recover only the symmetric polar factor P = (A Aᵀ)^½ of A
// (als.md §4.3); symmetric_correction() gives the matching correction P⁻¹ that a fit converges to.
#include "common/types.hpp"

namespace magcal {

struct ErrorModel {
    Vec3 scale = Vec3::Ones();                 // S = diag(sx, sy, sz)
    Mat3 non_orthogonality = Mat3::Identity(); // M = N⁻¹
    Mat3 soft_iron = Mat3::Identity();         // A_si
    Vec3 hard_iron_uT = Vec3::Zero();          // b_hi
    Vec3 offset_uT = Vec3::Zero();             // b_so

    Mat3 A() const;       // S·M·A_si (eq. 9)
    Vec3 b_uT() const;    // S·M·b_hi + b_so (eq. 9)
    // raw = A·h + b without noise (eq. 8).
    Vec3 distort(const Vec3& h_uT) const { return A() * h_uT + b_uT(); }
};

// M = N⁻¹ from the directions of the three sensor axes, given as the columns of N (eq. 3).
// The columns need not be unit length; they are normalised first.
Mat3 non_orthogonality_from_axes(const Mat3& axis_directions);

// P = (A Aᵀ)^½, the symmetric positive-definite factor a fit returns as "distortion" (als.md §4.3, §8.1).
Mat3 symmetric_distortion(const Mat3& A);
// P⁻¹ = ((A Aᵀ)⁻¹)^½ = sqrtm((A Aᵀ)⁻¹), the correction a fit returns (als.md §8.1).
Mat3 symmetric_correction(const Mat3& A);
// U = P⁻¹·A, the rotation a symmetric-root calibration cannot see (als.md §4.3); its angle in degrees.
double unrecoverable_rotation_deg(const Mat3& A);

}  // namespace magcal
