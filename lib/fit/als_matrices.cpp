#include "fit/als_matrices.hpp"

namespace magcal {

namespace {
// h_{k,j}: coefficients of the Hermite deconvolution polynomials t_k(x;s) = Σ_j h_{k,j} s^j x^{k−2j}
// (als.md §3.1 table).
constexpr double kHermite[5][3] = {{1, 0, 0}, {1, 0, 0}, {1, -1, 0}, {1, -3, 0}, {1, -6, 3}};
}  // namespace

Vec10 monomial_vector(const Vec3& y) {
    Vec10 z;
    z << y.x() * y.x(), 2 * y.x() * y.y(), y.y() * y.y(), 2 * y.x() * y.z(), 2 * y.y() * y.z(),
        y.z() * y.z(), y.x(), y.y(), y.z(), 1.0;
    return z;
}

PsiMatrices build_psi(const MomentSums& sums) {
    PsiMatrices m;
    for (int p = 0; p < 10; ++p) {
        for (int q = p; q < 10; ++q) {
            const int r[3] = {kBasis[p].e[0] + kBasis[q].e[0], kBasis[p].e[1] + kBasis[q].e[1],
                              kBasis[p].e[2] + kBasis[q].e[2]};
            const double cc = kBasis[p].c * kBasis[q].c;
            double psi[3] = {0, 0, 0};
            // j_i ≤ r_i / 2; total j = j1+j2+j3 ≤ 2 selects Ψ0, Ψ1, Ψ2.
            for (int j1 = 0; 2 * j1 <= r[0]; ++j1)
                for (int j2 = 0; 2 * j2 <= r[1]; ++j2)
                    for (int j3 = 0; 2 * j3 <= r[2]; ++j3) {
                        const int j = j1 + j2 + j3;
                        if (j > 2) continue;
                        const double h = kHermite[r[0]][j1] * kHermite[r[1]][j2] * kHermite[r[2]][j3];
                        psi[j] += h * sums[moment_index(r[0] - 2 * j1, r[1] - 2 * j2, r[2] - 2 * j3)];
                    }
            m.psi0(p, q) = m.psi0(q, p) = cc * psi[0];
            m.psi1(p, q) = m.psi1(q, p) = cc * psi[1];
            m.psi2(p, q) = m.psi2(q, p) = cc * psi[2];
        }
    }
    return m;
}

Mat3 quadric_matrix(const Vec10& beta) {
    Mat3 q;
    q << beta[0], beta[1], beta[3],
         beta[1], beta[2], beta[4],
         beta[3], beta[4], beta[5];
    return q;
}

Vec3 quadric_linear(const Vec10& beta) { return beta.segment<3>(6); }

Vec10 quadric_vector(const Mat3& Q, const Vec3& u, double k) {
    Vec10 b;
    b << Q(0, 0), Q(0, 1), Q(1, 1), Q(0, 2), Q(1, 2), Q(2, 2), u.x(), u.y(), u.z(), k;
    return b;
}

}  // namespace magcal
