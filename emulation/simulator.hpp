#pragma once
// Offline sample simulator for fit and heading tests: raw = A·h + b + drift + ε, with h the Earth field
// seen in the sensor frame along an orientation set, optional HMC5843 quantisation and overflow code.
// Seeded and deterministic. The same error model the real-time platform (platform.hpp) uses.
#include <cstdint>
#include <vector>

#include "common/types.hpp"

namespace magcal::emu {

// Ground truth of one sensor.
struct SensorTruth {
    Mat3 A = Mat3::Identity();         // distortion (paper eq. 8/9)
    Vec3 b_uT = Vec3::Zero();          // combined bias
    double noise_uT = 0.0;             // white noise σ per axis
    Mat3 mounting = Mat3::Identity();  // sensor -> platform rotation
};

enum class Orientations {
    uniform,     // independent uniformly random attitudes (directions uniform on the sphere)
    smooth,      // a smooth random rotation path (make_sweep)
    yaw_only,    // level yaw turns: directions on one cone (a flat circle for the sensor)
    cap,         // field directions (sensor frame) within cap_deg of +z of the sensor
    band,        // field directions (sensor frame) with |elevation| <= band_deg
};

struct SimOptions {
    int samples = 1000;
    double rate_hz = 50.0;               // sample times t_k = k / rate_hz
    std::uint64_t seed = 1;
    Orientations orientations = Orientations::uniform;
    double rate_dps = 60.0;              // for smooth and yaw_only
    double cap_deg = 90.0;
    double band_deg = 30.0;
    Vec3 field_ned_uT{16.5, 4.0, 52.9};  // Earth field, world frame
    // Slow bias drift: first-order Gauss–Markov per axis (paper Table 1: 70 s correlation time).
    double drift_sigma_uT = 0.0;
    double drift_tau_s = 70.0;
    // HMC5843 quantisation at a gain: counts per gauss (1300 at gain 1); 0 = no quantisation.
    // Beyond ±2048 counts the axis reads the overflow code −4096 (reported as overflow).
    double counts_per_gauss = 0.0;
};

struct SimSample {
    double t_s = 0.0;
    Vec3 raw_uT = Vec3::Zero();        // what the sensor reports, µT (quantised if asked)
    Vec3 true_sensor_uT = Vec3::Zero();// h, the true field in the sensor frame
    Quat attitude = Quat::Identity();  // platform -> NED
    bool overflow = false;             // some axis hit the −4096 code (raw is then not meaningful)
};

std::vector<SimSample> simulate(const SimOptions& options, const SensorTruth& truth);

// The paper's three configurations (Tables 2–4) as ground truth, σ as printed.
SensorTruth paper_void();   // configuration 1, Table 2
SensorTruth paper_screw();  // configuration 2, Table 3
SensorTruth paper_nut();    // configuration 3, Table 4

// HMC5843 conversion used by simulate() (1 G = 100 µT): counts = round(µT·cpg/100); valid counts are
// −2048..2047, anything else reads as the overflow code.
inline constexpr int kOverflowCode = -4096;
inline constexpr int kMinCount = -2048;
inline constexpr int kMaxCount = 2047;
int to_counts(double uT, double counts_per_gauss);   // the unclamped rounded count

// Deterministic random numbers shared by the simulator, the trajectories and the platform. They are
// counter-based (a hash of the key), so every process computes the same value from the same key.
std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b);
double uniform_from_key(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);  // [0, 1)
double normal_from_key(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);   // N(0, 1)

}  // namespace magcal::emu
