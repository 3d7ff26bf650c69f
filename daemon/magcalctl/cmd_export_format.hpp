#pragma once
// `magcalctl export` and `magcalctl import`: calibrations out of and into the daemon's store format.
//
//   magcalctl export [SENSOR...] [--format json|matlab|ardupilot|px4] [--from FILE] [--out FILE]
//     Calibrations in magcald's JSON or in another tool's convention (each stated in the output; see
//     lib/model/export_formats.hpp). --from FILE reads them from a file (any format import reads, also
//     `magcalctl fit --json` output) instead of the daemon; SENSOR... picks some by name.
//   magcalctl import FILE [--sensor NAME]... [--dry-run] [--force] [--json]
//     Reads FILE (format detected: JSON, MATLAB, ArduPilot, PX4), checks every calibration and shows it;
//     with a daemon connection (set_import_daemon_sink) it is handed to the daemon unless --dry-run.
//     --sensor names the calibrations in order (parameter files know no sensor names). A calibration
//     without sigma (σ̂ unknown) is noted on stderr: the daemon's HeadingAccuracy is NaN with it.
// Files are read as calibration_json.hpp's read_calibration_file says (4 MiB, bounded JSON); names obey
// the daemon's rule (magcal::valid_sensor_name) in both commands, and the numbers magcal::validate_import
// (the dry run applies it here; a real import leaves it to the daemon, which calls the same function).
// Every refusal is "FILE:LINE: ..." with names escaped.
// Exit codes: 0 ok, 1 unreadable/invalid file, unknown sensor, or a format that cannot hold the data.
#include <functional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "model/export_formats.hpp"

namespace magcald {

// The daemon side (app, cmd_online_*.cpp registers these from its register function).
// Calibrations of the named sensors (all when empty), for `export` without --from.
using ExportSource = std::function<magcal::Result<std::vector<magcal::SensorCalibration>>(const std::vector<std::string>& sensors)>;
void set_export_daemon_source(ExportSource source);
// Hands imported calibrations to the daemon; force: also apply a poor one.
// source: the provenance the daemon stores with each calibration ("magcalctl import FILE").
using ImportSink = std::function<magcal::Status(const std::vector<magcal::SensorCalibration>& calibrations,
                                                const std::string& source, bool force)>;
void set_import_daemon_sink(ImportSink sink);

// The text `export` prints, for tests and for the daemon-backed path.
magcal::Result<std::string> format_calibrations(const std::string& format,
                                                const std::vector<magcal::SensorCalibration>& calibrations);

}  // namespace magcald
