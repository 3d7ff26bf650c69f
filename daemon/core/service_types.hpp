#pragma once
// The words the parts of daemon/core share with each other and with the D-Bus layer: command error
// codes, the requests, the views of sensors and of the manager, the sample batches and the sweep's
// report. The façade (service.hpp) and the parts behind it (calibration_controller.hpp, ...) include
// this header, so no part of daemon/core needs the façade.
//
// Command errors are magcal::Status with Error::code the name of an Errc (errc.hpp); they map 1:1 to
// D-Bus error names (org.magcald.Error.UnknownSensor, ...AlreadyRunning, ...NotRunning,
// ...InvalidArgument, ...NotAllowed, ...StorageFailed). Messages are sentences a person can act on.
//
// Sentinels: every double that is unknown is NaN (field, heading, accuracy, age, ...).
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/types.hpp"
#include "errc.hpp"
#include "sweep_state.hpp"
#include "sweep_types.hpp"   // CalibrationMode, FieldNormSource
#include "field_reference.hpp"
#include "sensor_health.hpp"
#include "sensor_counters.hpp"
#include "store.hpp"
#include "fit/calibrator.hpp"
#include "model/calibration.hpp"

namespace magcald {


enum class SensorState { ok, faulted, uncalibrated, calibrating, disabled };
// The manager's Disturbance: no reading flagged, some of them (a local source near those sensors), or
// every one that reads (the field itself is disturbed, or the whole platform is near iron).
enum class Disturbance { none, local, external };
const char* to_string(SensorState state);      // "ok", "faulted", "uncalibrated", "calibrating", "disabled"


struct SensorView {
    std::string name;
    SensorState state = SensorState::uncalibrated;
    std::string device;                         // "/dev/i2c-1"
    std::string location;                       // "/dev/i2c-1 mux 0x70 ch 0 addr 0x1e"
    double rate_hz = 0.0;
    magcal::Vec3 field_platform_uT;             // calibrated, platform frame; NaN when unknown/stale
    magcal::Vec3 raw_sensor_uT;                 // raw, sensor frame; NaN when unknown/stale
    double heading_deg = 0.0;                   // magnetic, this sensor alone, [0, 360); NaN when unknown
    std::int64_t last_sample_ns = 0;            // monotonic stamp of the values above, 0 = none
    bool calibrated = false;
    magcal::Vec3 bias_uT = magcal::Vec3::Zero();         // in force (zero when uncalibrated)
    magcal::Mat3 correction = magcal::Mat3::Identity();  // A⁻¹ in force, row-major when flattened
    double sigma_uT = 0.0;                      // of the calibration in force; NaN when uncalibrated
    double coverage = 0.0;                      // live during a sweep, else of the calibration in force
    std::optional<magcal::Verdict> verdict;     // of the last sweep result / calibration; none: neither
    std::vector<std::string> reasons;
    std::vector<std::string> missing_regions;   // during a sweep
    double calibration_age_s = 0.0;             // NaN when uncalibrated
    double alignment_deg = 0.0;                 // NaN when no alignment stored
    bool disturbed = false;                     // last sample's norm departs from Hm beyond noise
    // Run-time trust (sensor_health.hpp) and the disagreement with the others' consensus behind it
    // (angle °, length difference µT; NaN when unknown: not judged, or no fresh sample).
    HealthState health = HealthState::unknown;
    double disagreement_angle_deg = std::numeric_limits<double>::quiet_NaN();
    double disagreement_length_uT = std::numeric_limits<double>::quiet_NaN();
    // The in-use monitor (lib/fit/inuse_monitor.hpp): the bias change since the calibration in force
    // (µT, sensor frame) and the bias learned in use; NaN×3 when unknown / none (as of its last update).
    magcal::Vec3 drift_uT = magcal::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    magcal::Vec3 learned_bias_uT = magcal::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    // The mounting (sensor -> platform) the last finished sweep of this run found the sensor to have, when
    // its alignment showed a gross error that one mounting explains clearly and the configured one differs
    // from it (Sensor1.MountingSuspect); none when the configured mounting is right or nothing was named.
    std::optional<magcal::Mat3> mounting_suspect;

    // The chip's temperature, °C, smoothed (time constant 2 s); NaN without a thermometer or a fresh sample.
    // The bias temperature coefficients c (µT/°C, sensor frame) fitted from the stored calibrations, in
    // use as b(T) = Bias + c·(T − T_cal); NaN×3 when not determined (fewer than two calibrations at known
    // temperatures at least 10 °C apart).
    double temperature_c = std::numeric_limits<double>::quiet_NaN();
    magcal::Vec3 temperature_coefficients_uT_per_c = magcal::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());

    // The interference term of the calibration in force (µT per A of SetLoad, sensor frame); NaN×3 when it
    // has none (no load term is applied), as Drift's unknown.
    magcal::Vec3 interference_uT_per_A = magcal::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    std::string fault;                          // last error text when faulted (or storage problem)
    SensorCounters counters;
    bool realtime = false;                      // its bus worker runs with a real-time priority
    // The calibration in force: its mode (none when uncalibrated), the parameters its data determined
    // and its deviation card (store.hpp). A finished, not yet accepted sweep shows its own.
    std::optional<CalibrationMode> calibration_mode;
    std::vector<std::string> determined;
    DeviationCard deviation;
};

struct ManagerView {
    SweepState calibration_state = SweepState::idle;
    std::string calibration_failure;            // reason when failed
    double calibration_progress = 0.0;          // 0..1
    std::vector<std::string> calibration_sensors;   // selected by the running/last sweep
    double field_norm_uT = 0.0;                 // Hm in use; NaN when unknown (to be estimated)
    FieldNormSource field_norm_source = FieldNormSource::estimated;   // of field_norm_uT
    double declination_deg = 0.0;               // NaN when no location
    double inclination_deg = 0.0;               // NaN when no location
    double heading_deg = 0.0;                   // array magnetic heading; NaN when unknown
    double true_heading_deg = 0.0;              // heading + declination; NaN when either unknown
    double heading_accuracy_deg = 0.0;          // 1-σ; NaN when unknown
    std::optional<magcal::Vec3> gravity_platform;   // last SetAttitude
    std::vector<std::string> sensors;           // names, config order (sorted)
    std::uint64_t dropped_events = 0;           // queue overruns (the loop fell behind)
    std::string field_warning;                  // e.g. outside the model's validity
    std::optional<CalibrationMode> calibration_mode;   // of the running/last sweep (none before the first)
    std::vector<double> calibration_heading_done;   // mode heading: the holds recorded so far
    Disturbance disturbance = Disturbance::none;    // over the fresh readings of the sensors not faulted/disabled
};

// StartCalibrationWithOptions: mode sphere (the full sweep), level (full turns about the vertical),
// heading (holds at known headings; heading_deg: the heading held now, recorded by AcceptCalibration
// unless NextHeading recorded it) or interference (the load varied with SetLoad, against the calibration in
// force). timeout_s: instead of [calibration] timeout_s.
struct CalibrationRequest {
    CalibrationMode mode = CalibrationMode::sphere;
    std::optional<double> heading_deg;
    std::optional<double> timeout_s;
};

// One acquisition cycle, whole: every sensor of every bus read at one deadline stamp (a cycle goes out
// once each bus worker's watermark has passed it, or after kCycleMaxWaitNs when a bus stalls). Everything
// the Samples signal carries is computed here, in core; the D-Bus layer only translates.
struct SampleBatch {
    std::int64_t t_ns = 0;                      // acquisition cycle (deadline grid point), CLOCK_MONOTONIC ns
    struct Entry {
        std::uint32_t sensor = 0;               // the sensor's id (stable for the process): Service::sensor_name()
        magcal::Vec3 field_platform_uT;         // calibrated (identity when uncalibrated), platform frame
        magcal::Vec3 raw_sensor_uT;
        double heading_deg = 0.0;               // NaN when unknown
        bool calibrated = false;
        bool disturbed = false;                 // the disturbance monitor flagged this reading (lib/heading)
    };
    std::vector<Entry> entries;
    double array_heading_deg = 0.0;             // NaN when unknown
    double true_heading_deg = 0.0;              // array heading + declination; NaN when either is unknown
    double heading_accuracy_deg = 0.0;          // 1-σ of the array heading; NaN when it is unknown
};

// A cycle a stalled bus holds back goes out without it after this long.
inline constexpr std::int64_t kCycleMaxWaitNs = 200'000'000;

struct ProcessResult {
    // Whole cycles, oldest first; filled only while streaming(). Service::process(ProcessResult&) reuses
    // the batches' memory: nothing is allocated per sample once the buffers have grown.
    std::vector<SampleBatch> batches;
    std::set<std::string> changed_sensors;      // state/verdict/calibration/coverage changed
    bool manager_changed = false;               // calibration state/progress/field changed
    bool calibration_finished = false;          // the sweep left `collecting` in this call
    // Every cycle stamped before this is whole: each bus worker has queued all its events up to here
    // (its watermark).
    std::int64_t complete_before_ns = 0;
};

// The per-sensor result of the last sweep, for magcalctl's result table.
struct SweepReport {
    std::string name;
    magcal::Verdict verdict = magcal::Verdict::rejected;
    std::vector<std::string> reasons, explanations;
    magcal::Vec3 bias_uT = magcal::Vec3::Zero();
    magcal::Mat3 correction = magcal::Mat3::Identity();
    double sigma_uT = 0, residual_rms_uT = 0, coverage = 0;
    int samples = 0, used_samples = 0;
    double alignment_deg = 0.0;                 // NaN when none
    bool accepted = false;
};

// The raw samples the last sweep fitted for one sensor (sensor frame, µT), for the calibration report.
struct SweepSamples {
    std::vector<double> t_s;                    // seconds since the sweep started
    std::vector<magcal::Vec3> raw_uT;
};

}  // namespace magcald
