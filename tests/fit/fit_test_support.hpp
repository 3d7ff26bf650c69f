#pragma once
// Shared known-answer data for the fit tests: the truth of als.md §8.1, the 26-direction sets of §8.2,
// and the sample generator of als.md §9 (x = Hm·A·d + b + σ·n, d uniform on a region of the sphere).
#include <cmath>
#include <random>
#include <vector>

#include "common/types.hpp"

namespace magcal::test {

// als.md §8.1 (the paper's Table 3).
inline Mat3 table3_A() {
    Mat3 a;
    a << 1.0321, 0.0199, -0.0241, -0.0199, 1.0114, -0.0083, -0.0241, -0.0083, 1.0035;
    return a;
}
inline Vec3 table3_b() { return {4.29, 44.15, -27.86}; }
inline constexpr double kHm = 56.0;

// P⁻¹ of als.md §8.1, 10 digits.
inline Mat3 table3_P_inverse() {
    Mat3 p;
    p << 0.9692672718, 0.0003769274, 0.0233578522, 0.0003769274, 0.9885987844, 0.0079529203,
        0.0233578522, 0.0079529203, 0.9971389170;
    return p;
}
inline Mat3 table3_P() {
    Mat3 p;
    p << 1.0322899466, -0.0001990690, -0.0241796729, -0.0001990690, 1.0115976468, -0.0080635762,
        -0.0241796729, -0.0080635762, 1.0035000110;
    return p;
}

// The 26 directions d/‖d‖, d ∈ {−1,0,1}³ \ {0}, i slowest (als.md §8.2).
inline std::vector<Vec3> directions26() {
    std::vector<Vec3> d;
    for (int i = -1; i <= 1; ++i)
        for (int j = -1; j <= 1; ++j)
            for (int k = -1; k <= 1; ++k)
                if (i || j || k) d.push_back(Vec3(i, j, k).normalized());
    return d;
}

enum class Region { sphere, cap, band };

// Directions uniform on the sphere, on a cap within theta_deg of +z, or in the band |elevation| ≤ theta_deg.
inline Vec3 random_direction(std::mt19937_64& rng, Region region = Region::sphere, double theta_deg = 90.0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double t = theta_deg * M_PI / 180.0;
    double z = 0;
    switch (region) {
        case Region::sphere: z = 2 * u(rng) - 1; break;
        case Region::cap: z = 1 - u(rng) * (1 - std::cos(t)); break;
        case Region::band: z = std::sin(t) * (2 * u(rng) - 1); break;
    }
    const double phi = 2 * M_PI * u(rng);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
}

// x = Hm·A·d + b + σ·n (als.md §9).
inline std::vector<Vec3> synth(std::mt19937_64& rng, int n, double sigma, const Mat3& A = table3_A(),
                               const Vec3& b = table3_b(), double hm = kHm, Region region = Region::sphere,
                               double theta_deg = 90.0) {
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<Vec3> x;
    x.reserve(n);
    for (int i = 0; i < n; ++i) {
        const Vec3 d = random_direction(rng, region, theta_deg);
        x.push_back(hm * A * d + b + sigma * Vec3(g(rng), g(rng), g(rng)));
    }
    return x;
}

// Relative Frobenius distance ‖X − Y‖_F / ‖Y‖_F.
inline double rel_frobenius(const Mat3& x, const Mat3& y) { return (x - y).norm() / y.norm(); }

}  // namespace magcal::test
