#pragma once
// Fixed-size Eigen types used throughout lib/: no heap allocation in hot paths.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace magcal {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

}  // namespace magcal
