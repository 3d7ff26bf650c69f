#pragma once
// Synthetic level turns for the level/heading fit tests: a sensor whose truth is x = A h + b + σn
// (paper eq. 8) on a platform turning about the vertical at a fixed (or per-turn) roll and pitch.
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "common/types.hpp"
#include "fit/level_fit.hpp"

namespace magcal::test {

inline constexpr double kLevelHm = 50.0;
inline constexpr double kLevelIncl = 65.0;  // degrees: H ≈ 21.1 µT, Z ≈ 45.3 µT

inline Vec3 level_field(double heading_deg) {
    const double p = heading_deg * std::numbers::pi / 180.0, i = kLevelIncl * std::numbers::pi / 180.0;
    const double h = kLevelHm * std::cos(i), z = kLevelHm * std::sin(i);
    return {h * std::cos(p), -h * std::sin(p), z};
}

// Gravity (down) in the sensor frame of a platform at roll/pitch (degrees), sensor = platform.
inline Vec3 gravity_at(double roll_deg, double pitch_deg) {
    const double r = roll_deg * std::numbers::pi / 180.0, p = pitch_deg * std::numbers::pi / 180.0;
    const Mat3 rot = (Eigen::AngleAxisd(p, Vec3::UnitY()) * Eigen::AngleAxisd(r, Vec3::UnitX())).toRotationMatrix();
    return rot.transpose() * Vec3::UnitZ();
}

struct Turn {
    std::vector<Vec3> raw;
    std::vector<Vec3> gravity;
    std::vector<double> heading_deg;
};

// `turns` full turns, samples every step_deg, at a fixed tilt; appended to t.
inline void add_turns(Turn& t, std::mt19937_64& rng, const Mat3& a, const Vec3& b, double sigma, double turns,
                      double roll_deg = 0, double pitch_deg = 0, double step_deg = 0.5, double start_deg = 0) {
    std::normal_distribution<double> g(0.0, 1.0);
    const Vec3 grav = gravity_at(roll_deg, pitch_deg);
    const Mat3 l = level_rotation_of(grav);
    for (double psi = start_deg; psi < start_deg + 360.0 * turns; psi += step_deg) {
        const Vec3 h = l.transpose() * level_field(psi);
        t.raw.push_back(a * h + b + sigma * Vec3(g(rng), g(rng), g(rng)));
        t.gravity.push_back(grav);
        t.heading_deg.push_back(std::fmod(psi, 360.0));
    }
}

// Horizontal soft iron and a hard iron, z terms as the level mode assumes (a_xz = a_yz = 0, a_zz = 1).
inline Mat3 level_truth_A() {
    Mat3 a;
    a << 1.08, 0.05, 0.0, 0.05, 0.93, 0.0, 0.0, 0.0, 1.0;
    return a;
}
inline Vec3 level_truth_b() { return {12.0, -7.5, 20.0}; }

}  // namespace magcal::test
