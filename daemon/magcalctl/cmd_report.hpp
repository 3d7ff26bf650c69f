#pragma once
// `magcalctl report`: the calibration report as one self-contained HTML file (+ SVG files).
//
//   magcalctl report --from FILE.csv [--calibration FILE] [--out report.html] [--svg-dir DIR]
//                    [--headings FILE.csv] [--declination DEG] [--title TEXT] [fit options...]
//   magcalctl report SENSOR...|--all [--out report.html] ...     (daemon-backed, set_report_daemon_source)
//
// Offline: the samples of FILE.csv are fitted like `magcalctl fit` does (same options), or judged
// against --calibration FILE (any format `import` reads). --headings: a CSV with a heading column
// (heading, heading_deg, yaw, yaw_deg, reference_heading_deg, true_heading_deg; degrees) and optionally a
// time column (t, time, t_s): matched to the samples by time when both have one, else row by row.
// The emulation truth log (emulation/truth_log.hpp: t_s, yaw_deg, ...) is such a file.
// The heading is the level heading of the sensor frame (x forward, y right, z down) plus --declination.
// Exit codes: 0 written; 1 bad input or unwritable output; 3 the data could not be fitted.
#include <functional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "report/report.hpp"

namespace magcald {

// The daemon side (app): the samples and calibrations of the named sensors (all = true: every sensor).
using ReportSource = std::function<magcal::Result<std::vector<magcal::report::SensorReport>>(
    const std::vector<std::string>& sensors, bool all)>;
void set_report_daemon_source(ReportSource source);

// Reference headings matched to sample times (or rows). Error code "bad_headings".
magcal::Result<std::vector<double>> match_reference_headings(const std::vector<double>& sample_t,
                                                             std::size_t sample_count,
                                                             const std::vector<double>& ref_t,
                                                             const std::vector<double>& ref_deg,
                                                             std::vector<std::size_t>& kept_samples);

}  // namespace magcald
