#include "heading/frames.hpp"

#include <Eigen/SVD>
#include "common/eigen_solvers.hpp"  // their solvers compiled once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace magcal {

Mat3 rotation_from_rpy_deg(const Vec3& rpy_deg) {
    const Vec3 r = rpy_deg * (std::numbers::pi / 180.0);
    return (Eigen::AngleAxisd(r.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3::UnitY()) *
            Eigen::AngleAxisd(r.x(), Vec3::UnitX()))
        .toRotationMatrix();
}

bool is_rotation(const Mat3& m, double tol) {
    if (!m.allFinite()) return false;
    return (m.transpose() * m - Mat3::Identity()).cwiseAbs().maxCoeff() <= tol && m.determinant() > 0;
}

Mat3 nearest_rotation(const Mat3& m) {
    Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 d = Mat3::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    return svd.matrixU() * d * svd.matrixV().transpose();
}

double rotation_angle_deg(const Mat3& r) {
    const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
    // acos is ill-conditioned near 0; use the skew part there.
    const Vec3 s(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
    return std::atan2(0.5 * s.norm(), c) * 180.0 / std::numbers::pi;
}

Mat3 levelling_rotation(const Vec3& g) {
    const double roll = std::atan2(g.y(), g.z());
    const double pitch = std::atan2(-g.x(), std::hypot(g.y(), g.z()));
    return (Eigen::AngleAxisd(pitch, Vec3::UnitY()) * Eigen::AngleAxisd(roll, Vec3::UnitX())).toRotationMatrix();
}

}  // namespace magcal
