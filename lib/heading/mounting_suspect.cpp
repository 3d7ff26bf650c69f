#include "heading/mounting_suspect.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "heading/frames.hpp"

namespace magcal {
namespace {

// At most 24 + 2·24 candidates (deduplicated).
struct Candidates {
    std::array<Mat3, 72> r;
    std::size_t n = 0;
    void add(const Mat3& m, double same_deg) {
        for (std::size_t i = 0; i < n; ++i)
            if (rotation_angle_deg(r[i].transpose() * m) < same_deg) return;
        r[n++] = m;
    }
};

Candidates candidates_for(const Mat3& configured, double same_deg) {
    Candidates c;
    const auto& e = right_angle_rotations();
    for (const Mat3& r : e) c.add(r, same_deg);
    for (const Mat3& r : e) c.add(configured * r, same_deg);
    for (const Mat3& r : e) c.add(r * configured, same_deg);
    return c;
}

// Scores V[i] given; picks best/second and applies the rule.
// unit: of √V in the message ("uT" for samples, "" for the chordal distance of the alignment's rotation).
// floor: the scale of a rounding error in V; exact ties (noise-free samples) stay ties.
MountingSuspect decide(const Candidates& c, const std::array<double, 72>& v, double floor, const Mat3& configured,
                       const MountingSuspectOptions& o, const char* unit) {
    MountingSuspect out;
    std::size_t best = 0;
    for (std::size_t i = 1; i < c.n; ++i)
        if (v[i] < v[best]) best = i;
    double second = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < c.n; ++i)
        if (i != best) second = std::min(second, v[i]);
    out.best_rms_uT = std::sqrt(std::max(0.0, v[best]));
    out.second_rms_uT = std::sqrt(std::max(0.0, second));
    out.ratio = (std::max(0.0, second) + floor) / (std::max(0.0, v[best]) + floor);
    const bool configured_best = rotation_angle_deg(configured.transpose() * c.r[best]) < o.same_deg;
    char buf[400];
    if (out.ratio < o.ratio) {
        std::snprintf(buf, sizeof buf,
                      "no right-angle mounting explains the error clearly (best rms %.2f%s, only %.1fx better than "
                      "the next, %.0fx needed): turn the platform more, or check the mounting by hand",
                      out.best_rms_uT, unit, out.ratio, o.ratio);
    } else if (configured_best) {
        out.determined = true;
        out.mounting = configured;
        std::snprintf(buf, sizeof buf, "the configured mounting fits best (rms %.2f%s; next %.2f%s)",
                      out.best_rms_uT, unit, out.second_rms_uT, unit);
    } else {
        out.determined = out.wrong = true;
        out.mounting = c.r[best];
        out.change_deg = rotation_angle_deg(configured.transpose() * c.r[best]);
        std::snprintf(buf, sizeof buf,
                      "the configured mounting is wrong by %.0f deg; this one fits %.1fx better than any other "
                      "(rms %.2f%s; next %.2f%s): %s",
                      out.change_deg, out.ratio, out.best_rms_uT, unit, out.second_rms_uT, unit,
                      mounting_config_line(out.mounting).c_str());
    }
    out.message = buf;
    return out;
}

}  // namespace

const std::array<Mat3, 24>& right_angle_rotations() {
    static const std::array<Mat3, 24> all = [] {
        std::array<Mat3, 24> out;
        std::size_t n = 0;
        std::array<int, 3> perm{0, 1, 2};   // sorted: the identity permutation comes first
        do {
            for (int signs = 0; signs < 8; ++signs) {
                Mat3 m = Mat3::Zero();
                for (int row = 0; row < 3; ++row) m(row, perm[row]) = (signs >> row) & 1 ? -1.0 : 1.0;
                if (m.determinant() > 0) out[n++] = m;   // 48 signed permutations, half proper
            }
        } while (std::next_permutation(perm.begin(), perm.end()));
        return out;
    }();
    return all;
}

MountingSuspect suspect_mounting(std::span<const Vec3> h, std::span<const Vec3> r, const Mat3& configured,
                                 const MountingSuspectOptions& o) {
    // V(R) = mean(|r|² + |h|²) − 2 tr(Rᵀ B)/N with B = Σ r hᵀ: one pass over the samples.
    Mat3 b = Mat3::Zero();
    double s = 0.0;
    int n = 0;
    for (std::size_t t = 0; t < std::min(h.size(), r.size()); ++t) {
        if (!h[t].allFinite() || !r[t].allFinite()) continue;
        b += r[t] * h[t].transpose();
        s += r[t].squaredNorm() + h[t].squaredNorm();
        ++n;
    }
    if (n == 0) {
        MountingSuspect out;
        out.message = "no samples to judge the mounting by";
        return out;
    }
    const Candidates c = candidates_for(configured, o.same_deg);
    std::array<double, 72> v{};
    for (std::size_t i = 0; i < c.n; ++i) v[i] = std::max(0.0, (s - 2.0 * (c.r[i].transpose() * b).trace()) / n);
    MountingSuspect out = decide(c, v, 1e-12 * s / n, configured, o, " uT");
    out.samples = n;
    return out;
}

MountingSuspect suspect_mounting_from_alignment(const Mat3& q, const Mat3& configured, const MountingSuspectOptions& o) {
    const Mat3 t = q * configured;
    const Candidates c = candidates_for(configured, o.same_deg);
    std::array<double, 72> v{};
    for (std::size_t i = 0; i < c.n; ++i) v[i] = (c.r[i] - t).squaredNorm();
    MountingSuspect out = decide(c, v, 1e-12, configured, o, "");
    out.best_rms_uT = out.second_rms_uT = kNaN;   // no field units here: ratio and mounting only
    return out;
}

std::string mounting_config_line(const Mat3& m) {
    std::string out = "mounting = [";
    char buf[32];
    for (int i = 0; i < 3; ++i) {
        out += i ? ", [" : "[";
        for (int j = 0; j < 3; ++j) {
            double x = m(i, j);
            const double rounded = std::round(x);
            if (std::abs(x - rounded) < 1e-9) x = rounded + 0.0;   // + 0.0: no "-0"
            if (x == 0.0) x = 0.0;
            if (x == std::round(x)) std::snprintf(buf, sizeof buf, "%s%.0f", j ? ", " : "", x);
            else std::snprintf(buf, sizeof buf, "%s%.9g", j ? ", " : "", x);
            out += buf;
        }
        out += "]";
    }
    out += "]";
    return out;
}

}  // namespace magcal
