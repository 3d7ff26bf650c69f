#pragma once
// Coverage of the sphere of field directions, for calibration sweeps: a geodesic grid whose cells are
// the Voronoi regions of the centroids of a subdivided icosahedron (20·4^k triangles: k = 1 → 80 cells,
// k = 2 → 320). Feed it unit (or any nonzero) directions of the field in the sensor frame, ideally the
// *calibrated* directions (als.md §7 row 6); raw − bias works during a sweep.
// Memory is bounded: one counter per cell; the cell centres are shared between grids of the same level.
// A per-cell cap supports minimum spacing: accepts() says whether a cell is still taking samples, so a
// still platform does not flood one cell (and the moment accumulator) with identical directions.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/types.hpp"

namespace magcal {

struct MissingRegion {
    std::string phrase;      // e.g. "x axis pointing down", "z axis pointing up (upside down)"
    Vec3 direction;          // unit, sensor frame: the mean centre of the missing cells in this region
    int missing_cells = 0;   // uncovered cells in this region
    int region_cells = 0;    // all cells in this region (one of six, by dominant axis of the cell centre)
};

class CoverageGrid {
public:
    struct Options {
        int subdivisions = 1;          // 0 → 20 cells, 1 → 80, 2 → 320, 3 → 1280
        int min_samples_per_cell = 1;  // a cell counts as covered with this many samples
        int cap_per_cell = 0;          // > 0: a cell stops accepting samples at this count
        // Phrases assume the Earth field points downward (northern hemisphere, steep inclination), so a
        // field along +x means "x axis pointing down". false flips up and down (southern hemisphere).
        bool field_points_down = true;
    };

    CoverageGrid();
    explicit CoverageGrid(Options options);

    int cell_count() const { return int(counts_.size()); }
    // The cell a direction falls into; −1 for a zero or non-finite vector.
    int cell_of(const Vec3& direction) const;
    // Counts the direction. Returns true exactly when this sample made its cell covered.
    // A capped (full) cell does not count the sample and returns false.
    bool add(const Vec3& direction);
    // False when the direction's cell is full (cap reached) or the direction is invalid.
    bool accepts(const Vec3& direction) const;
    void clear();

    int covered_cells() const { return covered_; }
    double fraction() const { return double(covered_) / double(counts_.size()); }
    std::span<const std::uint32_t> counts() const { return counts_; }
    std::span<const Vec3> centres() const;

    // Machine form: centres of the uncovered cells. Human form: grouped into six regions by dominant axis,
    // most-missing first; regions with no missing cell are left out.
    std::vector<Vec3> missing_centres() const;
    std::vector<MissingRegion> missing_regions() const;

    const Options& options() const { return options_; }

private:
    Options options_;
    const std::vector<Vec3>* centres_;
    std::vector<std::uint32_t> counts_;
    int covered_ = 0;
};

// The cell centres of a geodesic grid level (unit vectors), for tests and plotting.
const std::vector<Vec3>& geodesic_cell_centres(int subdivisions);

}  // namespace magcal
