#include "model/error_model.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

namespace magcal {

Mat3 ErrorModel::A() const { return scale.asDiagonal() * non_orthogonality * soft_iron; }

Vec3 ErrorModel::b_uT() const { return scale.asDiagonal() * non_orthogonality * hard_iron_uT + offset_uT; }

Mat3 non_orthogonality_from_axes(const Mat3& axis_directions) {
    Mat3 n = axis_directions;
    for (int i = 0; i < 3; ++i) n.col(i).normalize();
    return n.inverse();
}

namespace {
// f(AAᵀ) for a symmetric positive-definite AAᵀ via its eigen-decomposition.
template <typename F>
Mat3 symmetric_function_of_AAt(const Mat3& A, F f) {
    Eigen::SelfAdjointEigenSolver<Mat3> eig(A * A.transpose());
    Vec3 d = eig.eigenvalues().unaryExpr(f);
    return eig.eigenvectors() * d.asDiagonal() * eig.eigenvectors().transpose();
}
}  // namespace

Mat3 symmetric_distortion(const Mat3& A) {
    return symmetric_function_of_AAt(A, [](double l) { return std::sqrt(l); });
}

Mat3 symmetric_correction(const Mat3& A) {
    return symmetric_function_of_AAt(A, [](double l) { return 1.0 / std::sqrt(l); });
}

double unrecoverable_rotation_deg(const Mat3& A) {
    const Mat3 u = symmetric_correction(A) * A;
    // atan2(sin, cos) stays accurate near 0°, where acos((tr − 1)/2) loses half the digits.
    const Vec3 skew(u(2, 1) - u(1, 2), u(0, 2) - u(2, 0), u(1, 0) - u(0, 1));
    return std::atan2(0.5 * skew.norm(), 0.5 * (u.trace() - 1.0)) * 180.0 / std::numbers::pi;
}

}  // namespace magcal
