#pragma once
// A real-looking hand sweep (what BROAD trial 36 is like), seeded and deterministic: the sensor is
// tumbled by hand (angular velocity an Ornstein–Uhlenbeck process of ~60–90 °/s, roll and pitch pulled
// back towards level so that coverage stays partial: seldom upside down), sampled at rate_hz with
// Gaussian noise, quantised to lsb_uT and held by the chip for `hold` output samples (sample-and-hold
// duplicates). From step_begin_s to step_end_s a magnet adds step_b_uT of hard iron and (I + step_soft)
// of soft iron: x = (I + S)·(A·h + b) + Δb during the step.
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "common/types.hpp"

namespace magcal::test {

struct HandSweep {
    double duration_s = 150.0;
    double rate_hz = 100.0;
    int hold = 1;                       // each chip reading repeated this many times (sample-and-hold)
    double noise_uT = 0.7;
    double lsb_uT = 0.0;                // 0: no quantisation
    double rate_dps = 70.0;             // RMS angular rate of the hand
    double tilt_pull = 0.35;            // 0: free tumbling (full sphere); larger: stays nearer level
    Mat3 A = Mat3::Identity();
    Vec3 b_uT{12.0, -7.0, 20.0};
    Vec3 field_uT{16.5, 4.0, 52.9};     // earth field in the world frame (Calgary, as the paper)
    double step_begin_s = 1e9, step_end_s = 1e9;
    Vec3 step_b_uT = Vec3::Zero();
    Mat3 step_soft = Mat3::Zero();
    std::uint64_t seed = 1;
};

struct Recording {
    std::vector<Vec3> x;
    std::vector<double> t;
};

inline Recording hand_sweep(const HandSweep& s) {
    std::mt19937_64 rng(s.seed);
    std::normal_distribution<double> g(0.0, 1.0);
    Recording r;
    const double dt = 1.0 / s.rate_hz;
    const int n = int(s.duration_s * s.rate_hz);
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Vec3 w = Vec3::Zero();                                    // body angular rate, rad/s
    const double w_rms = s.rate_dps * M_PI / 180.0, tau = 0.8;  // OU: correlation time of the hand
    Vec3 held = Vec3::Zero();
    for (int k = 0; k < n; ++k) {
        const double t = k * dt;
        // Pull the body's z axis back up (a hand rarely holds the sensor upside down for long).
        const Vec3 up_body = q.conjugate() * Vec3(0, 0, 1);
        const Vec3 pull = s.tilt_pull * Vec3(0, 0, 1).cross(up_body);  // rotates body z towards world z
        for (int i = 0; i < 3; ++i) w[i] += -w[i] * dt / tau + w_rms * std::sqrt(2 * dt / tau) * g(rng);
        const Vec3 wt = w + pull;
        const double a = wt.norm() * dt;
        if (a > 0) q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(a, wt.normalized()))).normalized();
        if (k % s.hold == 0) {
            const Vec3 h = q.conjugate() * s.field_uT;  // field in the sensor frame
            Vec3 x = s.A * h + s.b_uT;
            if (t >= s.step_begin_s && t < s.step_end_s) x = (Mat3::Identity() + s.step_soft) * x + s.step_b_uT;
            for (int i = 0; i < 3; ++i) {
                x[i] += s.noise_uT * g(rng);
                if (s.lsb_uT > 0) x[i] = s.lsb_uT * std::round(x[i] / s.lsb_uT);
            }
            held = x;
        }
        r.x.push_back(held);
        r.t.push_back(t);
    }
    return r;
}

// BROAD trial 36 as described: 150 s at 100 Hz (the chip updating every second sample), noise 0.7 µT,
// 0.1 µT LSB, partial coverage, a magnet at 5 cm from 38 s to 100 s: ~5 µT hard iron, ~2 % soft iron.
inline HandSweep broad36_like(std::uint64_t seed) {
    HandSweep s;
    s.seed = seed;
    s.hold = 2;
    s.lsb_uT = 0.1;
    s.tilt_pull = 2.2;
    s.A << 1.02, 0.01, -0.02, 0.01, 0.98, 0.015, -0.02, 0.015, 1.01;
    s.step_begin_s = 38.0;
    s.step_end_s = 100.0;
    s.step_b_uT = Vec3(3.2, -2.9, 2.5);   // |Δb| ≈ 5 µT
    s.step_soft << 0.02, 0.005, 0.0, 0.005, -0.01, 0.004, 0.0, 0.004, 0.012;
    return s;
}

}  // namespace magcal::test
