#pragma once
// Calibrated-sample streams for the in-use monitor's tests and benchmark: a platform tumbling freely
// (hand_sweep.hpp with A = I, b = 0, so x is already calibrated) or a level vehicle turning (yaw only),
// with a hard-iron step c from step_s on (calibrated frame = sensor frame here, A = I).
#include <cmath>
#include <random>
#include <vector>

#include "fit/inuse_monitor.hpp"
#include "hand_sweep.hpp"

namespace magcal::test {

inline const Vec3 kMonitorField(16.5, 4.0, 52.9);

inline std::vector<Vec3> tumbling_run(double duration_s, double noise_uT, std::uint64_t seed, double step_s = 1e9,
                                      const Vec3& step = Vec3::Zero()) {
    HandSweep s;
    s.duration_s = duration_s;
    s.rate_hz = 50;
    s.noise_uT = noise_uT;
    s.tilt_pull = 0.0;
    s.rate_dps = 40.0;
    s.b_uT = Vec3::Zero();
    s.field_uT = kMonitorField;
    s.seed = seed;
    s.step_begin_s = step_s;
    s.step_b_uT = step;
    return hand_sweep(s).x;
}

// A level vehicle: yaw a random walk of turns (±turn_dps legs), no pitch or roll.
inline std::vector<Vec3> level_run(double duration_s, double noise_uT, std::uint64_t seed, double step_s,
                                   const Vec3& step) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g;
    std::vector<Vec3> x;
    double yaw = 0, rate = 0;
    const double dt = 1.0 / 50;
    for (int k = 0; k < int(duration_s * 50); ++k) {
        if (k % 500 == 0) rate = (k / 500 % 2 ? 0.0 : 1.0) * (g(rng) > 0 ? 1 : -1) * 15 * M_PI / 180;  // turn, then straight
        yaw += rate * dt;
        const Vec3 h(std::cos(yaw) * kMonitorField[0] + std::sin(yaw) * kMonitorField[1],
                     -std::sin(yaw) * kMonitorField[0] + std::cos(yaw) * kMonitorField[1], kMonitorField[2]);
        Vec3 v = h + noise_uT * Vec3(g(rng), g(rng), g(rng));
        if (k * dt >= step_s) v += step;
        x.push_back(v);
    }
    return x;
}

inline MonitorCalibration truth_calibration(double noise_uT) {
    MonitorCalibration c;
    c.field_norm_uT = kMonitorField.norm();
    c.sigma_uT = noise_uT;
    return c;
}

}  // namespace magcal::test
