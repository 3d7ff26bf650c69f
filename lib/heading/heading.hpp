#pragma once
// Compass headings from a calibrated field vector in the platform frame (frames.hpp).
//
// CONVENTION: heading = yaw ψ of the platform's x axis (forward), measured clockwise seen from above
// (north 0°, east 90°, south 180°, west 270°), in degrees, always in [0, 360).
//   magnetic heading: relative to magnetic north (the horizontal field direction);
//   true heading     = magnetic heading + declination D (D positive east), wrapped to [0, 360).
// Level platform:   ψ = atan2(−h_y, h_x)                               (from h = (H cosψ, −H sinψ, Z))
// Tilted platform:  h_l = L·h with L the levelling rotation of the gravity vector (frames.hpp), then
//                   ψ = atan2(−h_l,y, h_l,x).  Undefined (NaN) at pitch ±90° (gimbal lock) or when the
//                   horizontal part of the field vanishes.
#include <limits>

#include "common/angles.hpp"   // wrap_360, wrap_180
#include "common/types.hpp"

namespace magcal {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Level-platform magnetic heading in degrees [0, 360); NaN when |h_xy| < min_horizontal_uT.
double magnetic_heading_level(const Vec3& h_platform_uT, double min_horizontal_uT = 1e-6);

// Tilt-compensated magnetic heading. gravity_platform points down (frames.hpp); NaN when the platform
// is within ~0.5° of vertical (cos θ < 0.01), gravity is zero, or the levelled horizontal field vanishes.
double magnetic_heading_tilted(const Vec3& h_platform_uT, const Vec3& gravity_platform,
                               double min_horizontal_uT = 1e-6);

// True heading = magnetic + declination (east positive), wrapped to [0, 360).
double true_heading(double magnetic_heading_deg, double declination_deg);

// Dip angle of the field below the platform-levelled horizontal, degrees, positive down (compare with
// the model inclination I). NaN for a degenerate gravity vector.
double dip_angle_deg(const Vec3& h_platform_uT, const Vec3& gravity_platform);

// ∂ψ/∂h_platform in rad/µT (uncertainty.md §3): level J = (h_y, −h_x, 0)/H²; tilted J = J_l(L·h)·L.
// Zero vector when the heading is undefined.
Eigen::RowVector3d heading_jacobian(const Vec3& h_platform_uT, const Vec3* gravity_platform);

}  // namespace magcal
