#pragma once
// The ALS moment matrices Ψ(s) = Ψ0 + sΨ1 + s²Ψ2 (als.md §3.2, §3.3), built from the 35 raw moments.
// Parameter order (als.md §1.2, column-wise upper triangle):
//   β = [q11, q12, q22, q13, q23, q33, u1, u2, u3, k],  z(y) = [y1², 2y1y2, y2², 2y1y3, 2y2y3, y3², y1, y2, y3, 1]
// so that βᵀz(y) = yᵀQ̃y + ũᵀy + k̃.
#include <Eigen/Core>
#include <array>

#include "common/types.hpp"
#include "fit/moments.hpp"

namespace magcal {

using Vec10 = Eigen::Matrix<double, 10, 1>;
using Mat10 = Eigen::Matrix<double, 10, 10>;

// Exponent vector e_p and factor c_p of basis function p (als.md §1.2 table).
struct BasisTerm {
    int e[3];
    double c;
};
inline constexpr std::array<BasisTerm, 10> kBasis = {{
    {{2, 0, 0}, 1}, {{1, 1, 0}, 2}, {{0, 2, 0}, 1}, {{1, 0, 1}, 2}, {{0, 1, 1}, 2},
    {{0, 0, 2}, 1}, {{1, 0, 0}, 1}, {{0, 1, 0}, 1}, {{0, 0, 1}, 1}, {{0, 0, 0}, 1},
}};

// z(y) of als.md §1.2.
Vec10 monomial_vector(const Vec3& y);

struct PsiMatrices {
    Mat10 psi0;  // Z^T Z (OLS matrix)
    Mat10 psi1;
    Mat10 psi2;  // data-independent apart from N (als.md §3.3)
    Mat10 at(double s) const { return psi0 + s * (psi1 + s * psi2); }
};

// [Ψ_j]_pq = c_p c_q Σ_{j1+j2+j3=j} Π_i h_{r_i,j_i} · S(r − 2j),  r = e_p + e_q  (als.md §3.3).
PsiMatrices build_psi(const MomentSums& sums);

// β → (Q̃, ũ, k̃) and back (als.md §1.2).
Mat3 quadric_matrix(const Vec10& beta);
Vec3 quadric_linear(const Vec10& beta);
inline double quadric_constant(const Vec10& beta) { return beta[9]; }
Vec10 quadric_vector(const Mat3& Q, const Vec3& u, double k);

}  // namespace magcal
