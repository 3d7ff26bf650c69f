#pragma once
// One calibration sweep over some sensors: idle -> collecting -> fitted | failed | cancelled, and
// fitted -> accepted (the Service applies and stores accepted results). While collecting, every sample
// (raw, sensor frame, lockstep timestamp) passes a minimum-spacing filter, then goes into the sensor's
// moment accumulator (O(1) per sample) and its coverage grid; a bounded set of kept samples allows the
// outlier refit (als.md §7 row 2). Live refits give the progress. The sweep ends by itself once every
// sensor meets min_samples and min_coverage, or fails with a reason at timeout_s. After a sweep of
// several sensors, the inter-sensor alignment (Wahba, lib/heading) runs on simultaneous samples.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/types.hpp"
#include "common/result.hpp"
#include "config.hpp"
#include "heading/deviation.hpp"

#include "fit/calibrator.hpp"   // CalibrationMode
#include "model/calibration.hpp"
#include "store.hpp"

namespace magcald {

using magcal::CalibrationMode;
using magcal::FieldNormSource;

enum class SweepState { idle, collecting, fitted, accepted, failed, cancelled };
const char* to_string(SweepState state);   // "idle", "collecting", ...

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
    std::string method;                  // "als" | "sphere"
    magcal::Verdict verdict = magcal::Verdict::rejected;
    std::vector<std::string> reasons;    // machine-readable codes
    std::vector<std::string> explanations;   // one human sentence per reason
    int samples = 0, used_samples = 0;
    double sigma_uT = 0, residual_rms_uT = 0, coverage = 0, conditioning = 0;
    FieldNormSource field_norm_source = FieldNormSource::estimated;
    std::optional<Alignment> alignment;  // after a multi-sensor sweep
    std::vector<std::string> alignment_warnings;   // e.g. a mounting that looks wrong
    // The raw samples the fit used (sensor frame, µT, after the spacing filter; at most max_samples) and
    // their times in seconds since the sweep started: kept until the next sweep for the report.
    std::vector<magcal::Vec3> samples_uT;
    std::vector<double> sample_t_s;
    // Cramér–Rao covariance of the fit (lib/fit/uncertainty.hpp), the calibrator's own: over the samples the
    // fit used (samples_uT without the outliers it removed); none when undetermined.
    std::optional<FitCovariance> covariance;
    // The calibration mode (sphere | level | heading), the parameters the data determined, those kept
    // from the previous sphere calibration, and the deviation card (modes level and heading).
    CalibrationMode mode = CalibrationMode::sphere;
    std::vector<std::string> determined, kept;
    std::optional<magcal::DeviationTable> deviation;
    // The noise the sweep measured (robust, from second differences of successive raw samples; motion
    // can only raise it), µT per axis; NaN when too few samples. The fit's expected noise.
    double measured_noise_uT = 0.0;
    // Seconds since the sweep started at which the distortion changed (state_change); empty when none.
    std::vector<double> state_changes_s;
};

// The fit report's verdict, reasons and figures copied into a sweep result (every mode).
void copy_report(const magcal::CalibrationReport& rep, SweepResult& out);

struct SweepOptions {
    CalibrationConfig thresholds;
    double field_norm_uT = 0.0;          // Hm; 0 = estimate from the fit
    FieldNormSource field_norm_source = FieldNormSource::given;   // given | model (reported in the results)
    CalibrationMode mode = CalibrationMode::sphere;   // level, heading: calibration_modes.hpp
    double inclination_deg = std::numeric_limits<double>::quiet_NaN();   // of the model field (level, heading)
    double declination_deg = std::numeric_limits<double>::quiet_NaN();   // NaN: headings are magnetic
};

class CalibrationSession {
public:
    CalibrationSession(std::vector<SweepSensor> sensors, SweepOptions options, std::int64_t start_ns);
    ~CalibrationSession();
    CalibrationSession(CalibrationSession&&) noexcept;
    CalibrationSession& operator=(CalibrationSession&&) noexcept;

    // A raw sample of sensor `index` (position in the constructor's list). Ignored unless collecting.
    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw_uT);
    // Advances time: ends the sweep when thresholds are met (-> fitted) or at the timeout (-> failed).
    // Returns true when the state changed.
    bool tick(std::int64_t now_ns);
    // Ends collecting now and fits what there is (-> fitted, or failed when nothing can be fitted).
    void finish();
    void cancel();                       // -> cancelled (from collecting or fitted)
    void mark_accepted();                // fitted -> accepted (the Service has applied the results)

    SweepState state() const;
    const std::string& failure_reason() const;   // set when failed
    // What a person must know about the last sweep: the failure, or (fitted) a state change during it
    // naming the sensor and the time; empty otherwise.
    const std::string& message() const;
    double progress() const;             // 0..1 over all sensors (the slowest one counts)
    std::vector<SweepSensorProgress> sensor_progress() const;
    const std::vector<SweepResult>& results() const;   // after fitted/failed, one per sensor
    const std::vector<SweepSensor>& sensors() const;
    std::optional<std::size_t> index_of(const std::string& name) const;
    double elapsed_s(std::int64_t now_ns) const;

    // Modes level/heading (calibration_modes.hpp).
    CalibrationMode mode() const;
    void set_gravity(const std::optional<magcal::Vec3>& gravity_platform);   // SetAttitude while collecting
    magcal::Status next_heading(double heading_deg);   // mode heading; not_allowed in other modes
    std::vector<double> headings_done() const;

    class Impl;
private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace magcald
