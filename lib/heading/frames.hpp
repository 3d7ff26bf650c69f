#pragma once
// Frames and rotations for headings.
//
// PLATFORM FRAME (body frame of the rigid platform carrying the sensors), right-handed:
//   x forward, y right, z down.   World frame: NED (north, east, down).
//   Attitude = rotation platform -> NED, ZYX (yaw ψ, pitch θ, roll φ): R = Rz(ψ)·Ry(θ)·Rx(φ).
//   Level (φ = θ = 0) with yaw ψ east of north: a field f_ned = (N, E, D) is seen as
//   h_platform = Rz(ψ)ᵀ f = (N cosψ + E sinψ, −N sinψ + E cosψ, D); with E = 0: (H cosψ, −H sinψ, D).
//
// MOUNTING: per sensor, the rotation sensor -> platform:  h_platform = mounting · h_sensor.
// ALIGNMENT: an estimated small rotation in the platform frame on top of the mounting
// (alignment.hpp):  h_platform = alignment · mounting · h_sensor.
//
// GRAVITY: callers pass the direction of gravity (pointing DOWN, towards the Earth) in the platform
// frame, any magnitude: (0, 0, +g) when level. An accelerometer at rest measures the specific force,
// which points UP: pass its reading negated.
#include "common/types.hpp"

namespace magcal {

// Rotation sensor -> platform from roll, pitch, yaw in degrees (ZYX, as config `mounting_rpy_deg`).
Mat3 rotation_from_rpy_deg(const Vec3& rpy_deg);

// True when m is a proper rotation: ‖mᵀm − I‖_max ≤ tol and det(m) > 0.
bool is_rotation(const Mat3& m, double tol = 1e-6);

// Nearest proper rotation (SVD projection), for matrices typed into a config with rounded entries.
Mat3 nearest_rotation(const Mat3& m);

// Rotation angle of R in degrees, [0, 180].
double rotation_angle_deg(const Mat3& r);

// Levelling rotation L (platform -> level frame that shares the platform's heading): L = Ry(θ)·Rx(φ)
// with roll φ = atan2(g_y, g_z) and pitch θ = atan2(−g_x, √(g_y² + g_z²)) from the down-pointing gravity
// vector g. L·g ∥ (0, 0, 1).
Mat3 levelling_rotation(const Vec3& gravity_platform);

}  // namespace magcal
