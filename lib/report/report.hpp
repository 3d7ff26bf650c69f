#pragma once
// The calibration report: what the seed paper's Figures 12–15 show, as one self-contained
// HTML file with inline SVG (no scripts, no network), and the same figures as standalone SVG files.
//   projections  raw samples against the reference sphere, calibrated ones on it (x–y, x–z, y–z)
//   norm_error   histogram of ‖h‖ − Hm before and after calibration
//   coverage     calibrated directions on an equal-area (Lambert cylindrical) map of the sphere
//   heading      heading error before and after over time (only when a reference heading is given)
//   deviation    the compass deviation card against heading, before and after, with its table every 15°
//                and Smith's A–E (only when the calibration has one: modes level and heading)
// The caller hands over samples, the calibration and Hm; lib/report reads no files.
#include <optional>
#include <string_view>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/types.hpp"
#include "heading/deviation.hpp"
#include "model/calibration.hpp"

namespace magcal::report {

// Heading error series, degrees in (−180, 180], one value per time.
struct HeadingTrace {
    std::vector<double> t_s;
    std::vector<double> error_before_deg;  // heading from raw samples − reference
    std::vector<double> error_after_deg;   // heading from calibrated samples − reference
    std::string note;                      // how the headings were formed (shown under the figure)
};

struct SensorReport {
    std::string name;                       // sensor name or file name
    std::vector<Vec3> raw_uT;               // the samples the calibration was fitted to (or judged on)
    Calibration calibration;
    double field_norm_uT = 0.0;             // Hm; 0 → calibration.field_norm_uT
    std::string verdict;                    // good | poor | rejected, or empty
    std::vector<std::string> reasons;       // human sentences
    std::vector<std::pair<std::string, std::string>> facts;  // extra rows for the summary table
    std::optional<HeadingTrace> heading;
    std::optional<DeviationTable> deviation;  // the deviation card (modes level and heading)
    std::string deviation_note;               // what the reference heading was (shown under the figure)
};

struct Figure {
    std::string name;     // file stem: "projections", "norm_error", "coverage", "heading", "deviation"
    std::string title;
    std::string caption;
    std::string svg;      // a complete <svg> document
};

// Figures of one sensor; at most `max_points` samples are drawn per panel (evenly thinned).
std::vector<Figure> make_figures(const SensorReport& sensor, std::size_t max_points = 2500);

// The whole HTML document for one or more sensors (figures made here).
std::string make_html(std::string_view title, std::span<const SensorReport> sensors);

// Statistics shown in the report and tested: ‖h‖ − Hm over the samples.
struct NormStats {
    double mean = 0.0, rms = 0.0, min = 0.0, max = 0.0;
    std::size_t n = 0;
};
NormStats norm_error_stats(std::span<const Vec3> vectors, double field_norm_uT);

// Fraction of equal-area cells (lon_cells × lat_cells on the Lambert cylindrical map) holding at least
// one direction: 1 for a full sphere, about 0.5 for a hemisphere.
double equal_area_coverage(std::span<const Vec3> vectors, int lon_cells = 24, int lat_cells = 12);

// Level heading of a platform-frame vector, x forward, y right, z down: atan2(−y, x), degrees [0, 360).
double level_heading_deg(const Vec3& h);
// a − b wrapped to (−180, 180].
double angle_diff_deg(double a, double b);

// Heading error before/after from raw samples, the calibration and reference headings at the same
// times (degrees, true or magnetic); declination_deg is added to the magnetic headings first.
// The sensor frame is taken as the platform frame (x forward, y right, z down), level.
HeadingTrace heading_trace(std::span<const double> t_s, std::span<const Vec3> raw_uT, const Calibration& calibration,
                           std::span<const double> reference_deg, double declination_deg = 0.0);

}  // namespace magcal::report
