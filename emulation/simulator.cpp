// Offline sample simulator (see simulator.hpp): raw = A·h + b + drift + ε (paper eq. 8), optionally
// quantised like an HMC5843 (hardware.md §1.3, §1.7).
#include "emulation/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "emulation/trajectory.hpp"

namespace magcal::emu {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;

// splitmix64 finaliser: a good 64-bit mixer, the basis of the counter-based numbers.
std::uint64_t splitmix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

double to_unit(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }  // [0, 1)

// Sequential generator: std::mt19937_64 plus our own Box–Muller, so the numbers do not depend on the
// standard library's normal_distribution algorithm.
class Rng {
public:
    explicit Rng(std::uint64_t seed) : engine_(seed) {}
    double uniform() { return to_unit(engine_()); }
    double normal() {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        const double radius = std::sqrt(-2.0 * std::log(1.0 - uniform()));   // 1 − u ∈ (0, 1]
        const double angle = kTwoPi * uniform();
        spare_ = radius * std::sin(angle);
        has_spare_ = true;
        return radius * std::cos(angle);
    }
    Vec3 normal3() {
        const double x = normal(), y = normal(), z = normal();
        return {x, y, z};
    }
    // Uniform random rotation: a normalised 4-D Gaussian is uniform on S³ (Haar measure on SO(3)).
    Quat rotation() {
        const double w = normal(), x = normal(), y = normal(), z = normal();
        return Quat(w, x, y, z).normalized();
    }

private:
    std::mt19937_64 engine_;
    double spare_ = 0.0;
    bool has_spare_ = false;
};

// A direction at polar angle acos(cos_polar) from +z and azimuth φ.
Vec3 direction(double cos_polar, double azimuth) {
    const double s = std::sqrt(std::max(0.0, 1.0 - cos_polar * cos_polar));
    return {s * std::cos(azimuth), s * std::sin(azimuth), cos_polar};
}

// A platform attitude that makes the sensor see the field along `dir_sensor`: R maps the field's
// platform-frame direction onto the world field direction, then a random turn about the field.
Quat attitude_for_direction(const Vec3& dir_sensor, const Mat3& mounting, const Vec3& field_ned, Rng& rng) {
    const Vec3 f = field_ned.normalized();
    const Vec3 p = mounting * dir_sensor;
    const Quat align = Quat::FromTwoVectors(p, f);
    return Quat(Eigen::AngleAxisd(kTwoPi * rng.uniform(), f)) * align;
}

enum Stream : std::uint64_t { kAttitudeStream = 1, kNoiseStream = 2, kDriftStream = 3, kSweepStream = 4 };

}  // namespace

std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) { return splitmix(splitmix(a) ^ (b * 0xd6e8feb86659fd93ULL)); }

double uniform_from_key(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
    return to_unit(splitmix(mix_seed(mix_seed(seed, stream), index)));
}

double normal_from_key(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
    const double u1 = uniform_from_key(seed, stream, 2 * index);
    const double u2 = uniform_from_key(seed, stream, 2 * index + 1);
    return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(kTwoPi * u2);
}

int to_counts(double uT, double counts_per_gauss) {
    const double c = std::clamp(uT * counts_per_gauss / 100.0, -1.0e6, 1.0e6);   // 1 G = 100 µT
    return static_cast<int>(std::lround(c));
}

std::vector<SimSample> simulate(const SimOptions& options, const SensorTruth& truth) {
    const int n = std::max(0, options.samples);
    std::vector<SimSample> out;
    out.reserve(static_cast<std::size_t>(n));

    Rng attitude_rng(mix_seed(options.seed, kAttitudeStream));
    Rng noise_rng(mix_seed(options.seed, kNoiseStream));
    Rng drift_rng(mix_seed(options.seed, kDriftStream));
    std::unique_ptr<Trajectory> path;
    if (options.orientations == Orientations::smooth)
        path = make_sweep(options.rate_dps, mix_seed(options.seed, kSweepStream), options.field_ned_uT);
    else if (options.orientations == Orientations::yaw_only)
        path = make_yaw(options.rate_dps, 0.0);

    const double dt = options.rate_hz > 0 ? 1.0 / options.rate_hz : 0.0;
    const double field_norm = options.field_ned_uT.norm();

    // First-order Gauss–Markov drift, exact discretisation: x' = φx + σ√(1−φ²)·w, started stationary.
    const bool drift_on = options.drift_sigma_uT > 0 && options.drift_tau_s > 0;
    const double phi = drift_on ? std::exp(-dt / options.drift_tau_s) : 0.0;
    const double drive = drift_on ? options.drift_sigma_uT * std::sqrt(1.0 - phi * phi) : 0.0;
    Vec3 drift = drift_on ? Vec3(options.drift_sigma_uT * drift_rng.normal3()) : Vec3::Zero();

    const double cap_cos = std::cos(std::clamp(options.cap_deg, 0.0, 180.0) * kDeg);
    const double band_sin = std::sin(std::clamp(options.band_deg, 0.0, 90.0) * kDeg);

    for (int k = 0; k < n; ++k) {
        SimSample s;
        s.t_s = k * dt;
        switch (options.orientations) {
            case Orientations::uniform: s.attitude = attitude_rng.rotation(); break;
            case Orientations::smooth:
            case Orientations::yaw_only: s.attitude = path->attitude(s.t_s); break;
            case Orientations::cap: {   // area-uniform in the cap: cos(polar) uniform in [cos cap, 1]
                const double c = 1.0 - (1.0 - cap_cos) * attitude_rng.uniform();
                const Vec3 d = direction(c, kTwoPi * attitude_rng.uniform());
                s.attitude = attitude_for_direction(d, truth.mounting, options.field_ned_uT, attitude_rng);
                break;
            }
            case Orientations::band: {  // area-uniform in the band: sin(elevation) uniform
                const double z = band_sin * (2.0 * attitude_rng.uniform() - 1.0);
                const Vec3 d = direction(z, kTwoPi * attitude_rng.uniform());
                s.attitude = attitude_for_direction(d, truth.mounting, options.field_ned_uT, attitude_rng);
                break;
            }
        }
        s.true_sensor_uT = truth.mounting.transpose() * (s.attitude.toRotationMatrix().transpose() * options.field_ned_uT);
        if (options.orientations == Orientations::cap || options.orientations == Orientations::band)
            s.true_sensor_uT = s.true_sensor_uT.normalized() * field_norm;   // remove rounding of the alignment

        if (drift_on && k > 0) drift = phi * drift + drive * drift_rng.normal3();
        const Vec3 noise = truth.noise_uT > 0 ? Vec3(truth.noise_uT * noise_rng.normal3()) : Vec3::Zero();
        s.raw_uT = truth.A * s.true_sensor_uT + truth.b_uT + drift + noise;

        if (options.counts_per_gauss > 0) {
            const double uT_per_count = 100.0 / options.counts_per_gauss;
            for (int axis = 0; axis < 3; ++axis) {
                const int c = to_counts(s.raw_uT[axis], options.counts_per_gauss);
                if (c < kMinCount || c > kMaxCount) {
                    s.overflow = true;
                    s.raw_uT[axis] = kOverflowCode * uT_per_count;
                } else {
                    s.raw_uT[axis] = c * uT_per_count;
                }
            }
        }
        out.push_back(s);
    }
    return out;
}

// Paper Tables 2–4: A and b as printed, σ as printed, mounting identity.
SensorTruth paper_void() {
    SensorTruth t;
    t.A << 1.0192, -0.0059, -0.0089,
          -0.0059, 1.0169, -0.0032,
          -0.0089, -0.0032, 1.0008;
    t.b_uT = Vec3(-4.64, -0.24, 2.95);
    t.noise_uT = 0.37;
    return t;
}

// Table 3's A is printed non-symmetric (A12 = 0.0199, A21 = −0.0199); kept as printed (als.md §4.3:
// the fit recovers only the symmetric factor, the rest is a 1.116° rotation).
SensorTruth paper_screw() {
    SensorTruth t;
    t.A << 1.0321, 0.0199, -0.0241,
          -0.0199, 1.0114, -0.0083,
          -0.0241, -0.0083, 1.0035;
    t.b_uT = Vec3(4.29, 44.15, -27.86);
    t.noise_uT = 0.39;
    return t;
}

SensorTruth paper_nut() {
    SensorTruth t;
    t.A << 1.0270, -0.0097, -0.0050,
          -0.0097, 1.0213, 0.0037,
          -0.0050, 0.0037, 0.9990;
    t.b_uT = Vec3(-5.45, -0.14, 4.10);
    t.noise_uT = 0.39;
    return t;
}

}  // namespace magcal::emu
