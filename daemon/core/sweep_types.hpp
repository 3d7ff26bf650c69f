#pragma once
// The words of one calibration sweep that its parts share: the swept sensors, the sweep's options, the
// live progress of a sensor and the result of its fit. The sweep (calibration_session.hpp), the collectors
// of the modes (collector.hpp) and the controller include this header; none of them includes another.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/types.hpp"
#include "config.hpp"
#include "heading/deviation.hpp"
#include "heading/mounting_suspect.hpp"

#include "fit/calibrator.hpp"   // CalibrationMode
#include "model/calibration.hpp"
#include "store.hpp"
#include "sweep_reasons.hpp"

namespace magcald {

using magcal::CalibrationMode;
using magcal::FieldNormSource;

struct SweepSensor {
    std::string name;
    magcal::Mat3 mounting = magcal::Mat3::Identity();   // sensor -> platform
    // Centre for the sample directions until the first live fit: the bias in force, else zero. Never the
    // data's own mean, which on a still platform would turn noise into "directions".
    magcal::Vec3 prior_bias_uT = magcal::Vec3::Zero();
    // Modes level/heading: the calibration in force (identity when none) and, when it came from a sphere
    // sweep, that one (a level result keeps its z terms).
    magcal::Calibration current = magcal::Calibration::identity();
    std::optional<magcal::Calibration> previous_sphere{};
    // The chip at its gain: per-axis measurement range (full scale) and one count, µT; 0 = unknown.
    double range_uT = 0.0;
    double lsb_uT = 0.0;
};

// Fills range_uT and lsb_uT from the chip (a name of io::chip_table()) at its settings; an unknown
// chip leaves them 0 (unknown).
void set_chip_limits(SweepSensor& sensor, const std::string& chip, const magcal::io::ChipSettings& settings);
void set_chip_limits(SweepSensor& sensor, const std::string& chip, int gain);   // a chip with a gain index
void set_chip_limits(SweepSensor& sensor, const SensorConfig& config);

struct SweepSensorProgress {
    std::string name;
    int samples = 0;            // kept after spacing
    int seen = 0;               // offered
    double coverage = 0.0;      // 0..1 of the sphere cells
    double progress = 0.0;      // 0..1: min of samples/min_samples and coverage/min_coverage
    std::vector<std::string> missing_regions;   // e.g. "up", "down-north-east" (human direction names)
    bool done = false;          // thresholds met
    // Mode level: the heading circle (NaN otherwise).
    double heading_max_gap_deg = std::numeric_limits<double>::quiet_NaN();
    double heading_turned_deg = std::numeric_limits<double>::quiet_NaN();
};

struct SweepResult {
    std::string name;
    bool fitted = false;                 // false: no fit possible (the reasons say why)
    magcal::Calibration calibration;
    magcal::Verdict verdict = magcal::Verdict::rejected;
    std::vector<ReasonCode> reasons;     // machine-readable codes (names at the boundary: sweep_reasons.hpp)
    std::vector<std::string> explanations;   // one human sentence per reason
    int samples = 0, used_samples = 0;
    double sigma_uT = 0, residual_rms_uT = 0, coverage = 0, conditioning = 0;
    FieldNormSource field_norm_source = FieldNormSource::estimated;
    std::optional<Alignment> alignment;  // after a multi-sensor sweep
    std::vector<std::string> alignment_warnings;   // e.g. a mounting that looks wrong
    // When the alignment found a gross error: which mounting explains it (lib/heading/mounting_suspect.hpp,
    // scored on the sweep's simultaneous samples against the aligned consensus of the other sensors).
    // `wrong`: the config should say `mounting` instead; not determined: nothing could be named.
    std::optional<magcal::MountingSuspect> mounting_suspect;
    // The raw samples the fit used (sensor frame, µT, after the spacing filter; at most max_samples) and
    // their times in seconds since the sweep started: kept until the next sweep for the report.
    std::vector<magcal::Vec3> samples_uT;
    std::vector<double> sample_t_s;
    // Cramér–Rao covariance of the fit (lib/fit/uncertainty.hpp), the calibrator's own: over the samples the
    // fit used (samples_uT without the outliers it removed); none when undetermined.
    std::optional<FitCovariance> covariance;
    // The calibration mode (sphere | level | heading), the parameters the data determined (the others
    // are the calibration's in force, or with kept_sphere_terms the previous sphere's) and the deviation
    // card (modes level and heading).
    CalibrationMode mode = CalibrationMode::sphere;
    std::vector<std::string> determined;
    std::optional<magcal::DeviationTable> deviation;
    // The noise the sweep measured (robust, from second differences of successive raw samples; motion
    // can only raise it), µT per axis; NaN when too few samples. The fit's expected noise.
    double measured_noise_uT = 0.0;
    // Seconds since the sweep started at which the distortion changed (state_change); empty when none.
    std::vector<double> state_changes_s;
    // Mode interference: the load coefficient (the time and version are stamped on accept); `calibration`
    // is then the one in force, unchanged.
    std::optional<Interference> interference;
};

// The fit report's verdict, reasons and figures copied into a sweep result (every mode).
void copy_report(const magcal::CalibrationReport& rep, SweepResult& out);

struct SweepOptions {
    CalibrationConfig thresholds;
    double field_norm_uT = 0.0;          // Hm; 0 = estimate from the fit
    FieldNormSource field_norm_source = FieldNormSource::given;   // given | model (reported in the results)
    CalibrationMode mode = CalibrationMode::sphere;   // the collector (collector.hpp)
    double inclination_deg = std::numeric_limits<double>::quiet_NaN();   // of the model field (level, heading)
    double declination_deg = std::numeric_limits<double>::quiet_NaN();   // NaN: headings are magnetic
    std::optional<double> held_heading_deg;   // mode heading: the start option's heading, recorded at the end when no hold was
    // The fit on a thread of its own while the loop goes on (the daemon): fitting a dozen sensors' samples
    // takes seconds on a small board or under emulation, longer than the unit's WatchdogSec, and the loop
    // must go on answering D-Bus and pinging the watchdog. false: tick() fits at once (unit tests).
    bool fit_in_background = false;
};

}  // namespace magcald
