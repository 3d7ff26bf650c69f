#include "fit/coverage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

namespace magcal {

namespace {

using Triangle = std::array<Vec3, 3>;

std::vector<Triangle> icosahedron() {
    const double phi = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec3> v;
    for (double a : {-1.0, 1.0})
        for (double b : {-phi, phi}) {
            v.emplace_back(0, a, b);
            v.emplace_back(a, b, 0);
            v.emplace_back(b, 0, a);
        }
    // Faces: vertex triples with all three edges of the icosahedron's edge length (2).
    std::vector<Triangle> faces;
    auto edge = [](const Vec3& p, const Vec3& q) { return std::abs((p - q).norm() - 2.0) < 1e-9; };
    for (size_t i = 0; i < v.size(); ++i)
        for (size_t j = i + 1; j < v.size(); ++j)
            for (size_t k = j + 1; k < v.size(); ++k)
                if (edge(v[i], v[j]) && edge(v[j], v[k]) && edge(v[i], v[k]))
                    faces.push_back({v[i].normalized(), v[j].normalized(), v[k].normalized()});
    return faces;
}

std::vector<Vec3> build_centres(int subdivisions) {
    std::vector<Triangle> tris = icosahedron();
    for (int s = 0; s < subdivisions; ++s) {
        std::vector<Triangle> next;
        next.reserve(tris.size() * 4);
        for (const auto& t : tris) {
            const Vec3 a = (t[0] + t[1]).normalized(), b = (t[1] + t[2]).normalized(), c = (t[2] + t[0]).normalized();
            next.push_back({t[0], a, c});
            next.push_back({a, t[1], b});
            next.push_back({c, b, t[2]});
            next.push_back({a, b, c});
        }
        tris = std::move(next);
    }
    std::vector<Vec3> centres;
    centres.reserve(tris.size());
    for (const auto& t : tris) centres.push_back((t[0] + t[1] + t[2]).normalized());
    return centres;
}

// Dominant axis of a direction: 0..5 = +x, −x, +y, −y, +z, −z.
int region_of(const Vec3& d) {
    int axis;
    d.cwiseAbs().maxCoeff(&axis);
    return 2 * axis + (d[axis] < 0 ? 1 : 0);
}

std::string region_phrase(int region, bool field_points_down) {
    static const char* axis[] = {"x", "y", "z"};
    const bool along = region % 2 == 0;  // field along +axis: that axis points along the field
    const bool down = along == field_points_down;
    std::string p = std::string(axis[region / 2]) + " axis pointing " + (down ? "down" : "up");
    if (region / 2 == 2 && !down) p += " (upside down)";
    return p;
}

}  // namespace

const std::vector<Vec3>& geodesic_cell_centres(int subdivisions) {
    if (subdivisions < 0 || subdivisions > 3) throw std::invalid_argument("CoverageGrid: subdivisions must be 0..3");
    static std::mutex mutex;
    static std::map<int, std::vector<Vec3>> cache;  // four levels at most: bounded
    std::lock_guard lock(mutex);
    auto it = cache.find(subdivisions);
    if (it == cache.end()) it = cache.emplace(subdivisions, build_centres(subdivisions)).first;
    return it->second;
}

CoverageGrid::CoverageGrid() : CoverageGrid(Options{}) {}

CoverageGrid::CoverageGrid(Options options)
    : options_(options), centres_(&geodesic_cell_centres(options.subdivisions)), counts_(centres_->size(), 0) {
    if (options_.min_samples_per_cell < 1) options_.min_samples_per_cell = 1;
    if (options_.cap_per_cell > 0 && options_.cap_per_cell < options_.min_samples_per_cell)
        options_.cap_per_cell = options_.min_samples_per_cell;
}

std::span<const Vec3> CoverageGrid::centres() const { return *centres_; }

int CoverageGrid::cell_of(const Vec3& direction) const {
    if (!direction.allFinite() || direction.squaredNorm() == 0.0) return -1;
    int best = 0;
    double best_dot = -2;
    const auto& c = *centres_;
    for (int i = 0; i < int(c.size()); ++i) {
        const double d = c[i].dot(direction);  // argmax of the dot product: no need to normalise
        if (d > best_dot) {
            best_dot = d;
            best = i;
        }
    }
    return best;
}

bool CoverageGrid::accepts(const Vec3& direction) const {
    const int cell = cell_of(direction);
    if (cell < 0) return false;
    return options_.cap_per_cell <= 0 || counts_[cell] < std::uint32_t(options_.cap_per_cell);
}

bool CoverageGrid::add(const Vec3& direction) {
    const int cell = cell_of(direction);
    if (cell < 0) return false;
    if (options_.cap_per_cell > 0 && counts_[cell] >= std::uint32_t(options_.cap_per_cell)) return false;
    if (counts_[cell] == UINT32_MAX) return false;
    ++counts_[cell];
    if (counts_[cell] == std::uint32_t(options_.min_samples_per_cell)) {
        ++covered_;
        return true;
    }
    return false;
}

void CoverageGrid::clear() {
    std::fill(counts_.begin(), counts_.end(), 0);
    covered_ = 0;
}

std::vector<Vec3> CoverageGrid::missing_centres() const {
    std::vector<Vec3> out;
    for (size_t i = 0; i < counts_.size(); ++i)
        if (counts_[i] < std::uint32_t(options_.min_samples_per_cell)) out.push_back((*centres_)[i]);
    return out;
}

std::vector<MissingRegion> CoverageGrid::missing_regions() const {
    std::array<MissingRegion, 6> r;
    std::array<Vec3, 6> sum;
    sum.fill(Vec3::Zero());
    for (size_t i = 0; i < counts_.size(); ++i) {
        const int g = region_of((*centres_)[i]);
        ++r[g].region_cells;
        if (counts_[i] < std::uint32_t(options_.min_samples_per_cell)) {
            ++r[g].missing_cells;
            sum[g] += (*centres_)[i];
        }
    }
    std::vector<MissingRegion> out;
    for (int g = 0; g < 6; ++g) {
        if (r[g].missing_cells == 0) continue;
        r[g].phrase = region_phrase(g, options_.field_points_down);
        r[g].direction = sum[g].norm() > 0 ? sum[g].normalized() : Vec3::Unit(g / 2) * (g % 2 ? -1.0 : 1.0);
        out.push_back(r[g]);
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const MissingRegion& a, const MissingRegion& b) { return a.missing_cells > b.missing_cells; });
    return out;
}

}  // namespace magcal
