#pragma once
// Index bookkeeping for the 35 raw moments S(a,b,c) = Σ y1^a y2^b y3^c, a+b+c ≤ 4 (als.md §3.3).
// Order: by total degree, then lexicographically descending in a, then b (S000, S100, S010, S001, S200, …).
#include <array>

namespace magcal {

inline constexpr int kMomentCount = 35;
inline constexpr int kMaxMomentDegree = 4;

struct MomentExponent {
    int a, b, c;
};

// The exponent of moment i, i = 0..34.
inline constexpr std::array<MomentExponent, kMomentCount> kMomentExponents = [] {
    std::array<MomentExponent, kMomentCount> e{};
    int i = 0;
    for (int deg = 0; deg <= kMaxMomentDegree; ++deg)
        for (int a = deg; a >= 0; --a)
            for (int b = deg - a; b >= 0; --b) e[i++] = {a, b, deg - a - b};
    return e;
}();

// moment_index(a,b,c): position of S(a,b,c) in kMomentExponents (a+b+c ≤ 4, all ≥ 0).
inline constexpr std::array<std::array<std::array<int, 5>, 5>, 5> kMomentIndex = [] {
    std::array<std::array<std::array<int, 5>, 5>, 5> t{};
    for (auto& x : t)
        for (auto& y : x)
            for (auto& z : y) z = -1;
    for (int i = 0; i < kMomentCount; ++i) {
        const auto& e = kMomentExponents[i];
        t[e.a][e.b][e.c] = i;
    }
    return t;
}();

constexpr int moment_index(int a, int b, int c) { return kMomentIndex[a][b][c]; }

// The 35 sums, S(0,0,0) = N (a weight count; stored as double so merge and removal are uniform).
using MomentSums = std::array<double, kMomentCount>;

}  // namespace magcal
