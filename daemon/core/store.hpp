#pragma once
// Calibration storage: one JSON file per sensor, STATE_DIR/<name>.json, holding the calibration in
// force plus the last few earlier ones (history, for rollback), each with its provenance. Writes are
// atomic (temp file in the same directory, write, fsync, rename, fsync of the directory), so a crash at
// any moment leaves the old or the new file, never a mix. A file that cannot be parsed is never used
// and never deleted: it is renamed to <name>.json.corrupt-<UTC timestamp> and reported.
#include <filesystem>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common/result.hpp"
#include "common/types.hpp"
#include "fit/calibrator.hpp"
#include "errc.hpp"
#include "model/calibration.hpp"
#include "sweep_reasons.hpp"

namespace magcald {

// Who the calibration belongs to (from the sensor's config file at the time of the sweep).
struct SensorIdentity {
    std::string name, device, chip;
    int mux_address = -1;   // -1 = no mux
    int mux_channel = -1;
    int address = 0x1e;
    int gain = 1;
    int range_gauss = 0;    // chips with a range key (QMC5883L: 2 | 8); 0 for the others
};

// A compass deviation card: (heading, deviation) in degrees every 15° (bins with data only) and Smith's
// A–E, after and before the calibration; empty when unknown (heading/deviation.hpp).
struct DeviationCard {
    std::vector<std::pair<double, double>> after, before;
    std::vector<double> after_coefficients, before_coefficients;
};

struct Provenance {
    std::string time_utc;            // ISO 8601, "2026-12-12T14:03:11Z"
    std::int64_t time_unix_s = 0;
    std::optional<double> lat_deg, lon_deg, alt_m;   // empty when the field norm was given
    std::string model;               // "wmm2025", or "" when the field norm was given
    magcal::FieldNormSource field_norm_source = magcal::FieldNormSource::estimated;
    double field_norm_uT = 0.0;      // Hm
    double declination_deg = 0.0;
    int samples = 0;                 // kept by the sweep
    int used_samples = 0;            // after outlier removal
    magcal::Verdict verdict = magcal::Verdict::good;   // "good" | "poor" | "rejected" in the file
    std::vector<ReasonCode> reasons;   // their names in the file; a name this daemon does not know is kept
    double sigma_uT = 0.0;
    double residual_rms_uT = 0.0;
    double coverage = 0.0;           // 0..1
    double conditioning = 0.0;       // λ2/λmax of Ψ(ŝ)
    bool forced = false;             // a poor result accepted with force
    std::string software_version;
    SensorIdentity sensor;
    // Where the calibration came from: "sweep" (fitted by this daemon), "import" (handed over with
    // ImportCalibration; samples/coverage/conditioning are then 0) or "learned" (in use: the calibration
    // in force with its hard iron moved by what the in-use monitor learned) or "gnss" (what a heading
    // sweep learns, from the GNSS course on straight legs: gnss_learner.hpp). Files without the key: "sweep".
    std::string origin = "sweep";
    std::string import_source;       // for origin "import": what the client named (a file name), may be empty
    // The calibration mode (sphere | level | heading; files without the key: sphere), the parameters the
    // data determined (empty: all of them, for sphere) and the deviation card (optional keys).
    magcal::CalibrationMode mode = magcal::CalibrationMode::sphere;
    std::vector<std::string> determined;
    DeviationCard deviation;
    // The chip's temperature when the calibration was made, °C: the mean over the sweep's samples, or
    // for a learned one the smoothed temperature when it was learned; NaN when unknown (no thermometer,
    // an import, or a file without the optional key "temperature_c").
    double temperature_c = std::numeric_limits<double>::quiet_NaN();
};

// Inter-sensor alignment (Wahba) estimated after a multi-sensor sweep, on top of the configured mounting.
struct Alignment {
    magcal::Mat3 rotation = magcal::Mat3::Identity();  // applied after mounting: platform = R·mounting·h
    double angle_deg = 0.0;
    bool applied = false;
};

// Cramér–Rao covariance of the fit (lib/fit/uncertainty.hpp), θ = (p11, p12, p22, p13, p23, p33, b1, b2, b3):
// stored with a swept calibration so the heading accuracy can use it after a restart (optional key).
using FitCovariance = Eigen::Matrix<double, 9, 9>;

// Interference from current (mode interference, model/interference.hpp): the hard-iron change per
// ampere of Manager1.SetLoad, sensor frame, measured against the calibration it is stored with; in use
// b = b0 + k·load (in_use_bias.hpp). Its own provenance: when, by which version, over which load range,
// how well. Optional key "interference" of a record; files without it (older ones) have none.
struct Interference {
    magcal::Vec3 k_uT_per_A = magcal::Vec3::Zero();
    magcal::Vec3 k_sigma = magcal::Vec3::Zero();   // 1-σ per axis, µT/A
    double load_min_a = 0.0, load_max_a = 0.0;     // the load range it was measured over
    int samples = 0;
    double residual_rms_uT = 0.0;
    magcal::Verdict verdict = magcal::Verdict::good;
    bool forced = false;
    std::string time_utc;
    std::int64_t time_unix_s = 0;
    std::string software_version;
};

struct CalibrationRecord {
    magcal::Calibration calibration;
    Provenance provenance;
    std::optional<Alignment> alignment;
    std::optional<FitCovariance> covariance;   // none: imported, or stored by an older version
    std::optional<Interference> interference;  // none: no interference calibration (no load term in use)
};

// The whole content of one sensor's file.
struct SensorFile {
    std::string sensor;                      // must match the file name
    std::optional<CalibrationRecord> current;  // empty after a reset
    std::vector<CalibrationRecord> history;  // newest first, at most the configured history length
};

// Text <-> structure. parse_calibration_file() accepts any bytes and never crashes: every problem
// (not JSON, wrong types, NaN, non-positive-definite correction, ...) is an Error with code "corrupt".
std::string serialize_calibration_file(const SensorFile& file);
magcal::Result<SensorFile> parse_calibration_file(std::string_view text);

class Store {
public:
    // history_length: how many earlier calibrations to keep per sensor (>= 0).
    explicit Store(std::filesystem::path state_dir, int history_length = 5);

    const std::filesystem::path& dir() const { return dir_; }
    std::filesystem::path file_of(const std::string& sensor) const;

    // Creates the directory if missing. Error code "storage_failed" when it cannot be used.
    magcal::Status prepare() const;

    // The sensor's file; an empty SensorFile (no current) when none exists. A corrupt file is moved
    // aside and reported as Error{"corrupt", "...moved to <path>"}; an unreadable one as "storage_failed".
    // A file that cannot be trusted is never read and left in place: Error{"untrusted", why}: a symbolic
    // link (opened with O_NOFOLLOW), not a regular file (FIFO, device), owned by another user than the
    // one magcald runs as, or writable by its group or everyone.
    magcal::Result<SensorFile> load(const std::string& sensor) const;

    // Makes `record` current; the previous current goes to the front of the history (trimmed).
    magcal::Status save(const std::string& sensor, const CalibrationRecord& record) const;
    // No calibration in force any more; the previous one goes to history (nothing is deleted here).
    magcal::Status reset(const std::string& sensor) const;
    // save() of several sensors as one transaction: every new file is written and synced beside the old
    // one first (staged); only when all are staged are they renamed into place, the old versions kept
    // as hard links until the last rename. Any failure leaves every file as it was ("storage_failed",
    // "nothing was stored: ..."). A journal (.transaction) makes it hold across a crash: prepare() rolls an
    // interrupted commit back, so after a restart all files are old or all new.
    magcal::Status save_all(const std::vector<std::pair<std::string, CalibrationRecord>>& records) const;
    // Makes history[n-1] current (n >= 1); the current one takes its place at the front of the history.
    magcal::Result<CalibrationRecord> rollback(const std::string& sensor, std::int64_t n = 1) const;
    // Writes the whole file atomically. Errors: "storage_failed" (the old file is intact), also when the
    // text would be refused on reading (larger than the reader's limit, or not parsing back).
    magcal::Status write(const SensorFile& file) const;

private:
    magcal::Result<std::string> text_for(const SensorFile& file) const;
    magcal::Result<SensorFile> with_new_current(const std::string& sensor, const CalibrationRecord& record) const;

    std::filesystem::path dir_;
    int history_length_;
};

// A load's error as a command's (errc.hpp): invalid_argument stays, any other (a corrupt, untrusted or
// unreadable file) is storage_failed.
inline Errc load_errc(const magcal::Error& load_error) {
    return parse_errc(load_error.code) == Errc::invalid_argument ? Errc::invalid_argument : Errc::storage_failed;
}

// Writes `text` to `path` atomically (tmp in the same dir, fsync, rename, fsync dir).
magcal::Status write_file_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace magcald
