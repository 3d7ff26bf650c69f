#pragma once
// magcald::Service — everything the daemon does except D-Bus and the main loop. It is the façade the
// D-Bus layer calls; the concerns behind it have their own files: the sweep and its acceptance
// (calibration_controller.hpp), the field reference (field_reference.hpp), the heading pipeline
// (heading_pipeline.hpp) and cycle assembly (cycle_assembly.hpp). The sensor registry, storage, reload
// and stream claims stay in service.cpp.
//
// Threading: every method is called from the loop thread only. Acquisition runs in worker threads
// (one per root bus) and hands samples over through a bounded queue whose eventfd is wake_fd().
// The loop: poll(wake_fd(), POLLIN) -> process(); also call process() at least once a second (timeouts
// of a sweep are checked there even when no sample arrives), then emit result.batches as the samples
// signal (only while streaming()), and PropertiesChanged for result.changed_sensors / manager_changed.
//
// Command errors are magcal::Status with Error::code one of the errc:: names below; they map 1:1 to
// D-Bus error names (org.magcald.Error.UnknownSensor, ...AlreadyRunning, ...NotRunning,
// ...InvalidArgument, ...NotAllowed, ...StorageFailed). Messages are sentences a person can act on.
//
// Sentinels: every double that is unknown is NaN (field, heading, accuracy, age, ...). Live values
// (Field, RawField, Heading, the manager's headings) are NaN once stale: no sample for max(1 s, 3
// periods), which is normal while the chips idle because nobody streams and no sweep runs.
// One SampleBatch holds the samples of one deadline stamp that one process() call found; a cycle that
// straddles two process() calls comes as two batches with the same t_ns.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "common/types.hpp"
#include "calibration_session.hpp"   // SweepState
#include "config.hpp"
#include "course_reference.hpp"
#include "field_reference.hpp"
#include "sensor_counters.hpp"
#include "store.hpp"
#include "fit/calibrator.hpp"
#include "model/calibration.hpp"

namespace magcald {

namespace errc {
inline constexpr const char* unknown_sensor = "unknown_sensor";
inline constexpr const char* already_running = "already_running";
inline constexpr const char* not_running = "not_running";
inline constexpr const char* invalid_argument = "invalid_argument";
inline constexpr const char* not_allowed = "not_allowed";      // poor result without force, rejected result, disabled sensor
inline constexpr const char* storage_failed = "storage_failed";
}  // namespace errc

class BusFactory;      // acquisition.hpp
class Acquisition;
class SampleQueue;
class Store;
class CalibrationSession;

// Time sources, injectable for tests. monotonic: CLOCK_MONOTONIC ns (same clock as sample stamps);
// wall: for provenance and calibration age.
struct Clock {
    virtual ~Clock() = default;
    virtual std::int64_t monotonic_ns() const;
    virtual std::chrono::system_clock::time_point wall() const;
};

struct ServiceOptions {
    std::shared_ptr<BusFactory> bus_factory;    // null: /dev/i2c-N through lib/io's LinuxI2cBus
    std::shared_ptr<const Clock> clock;         // null: the real clocks
    std::optional<std::filesystem::path> state_dir;       // overrides config.daemon.state_dir
    std::optional<std::filesystem::path> magnetic_model_dir;  // overrides model search (tests)
    bool acquire = true;                        // false: no worker threads (command tests)
    std::string software_version;               // empty: the project version magcald_core was built with
};

enum class SensorState { ok, faulted, uncalibrated, calibrating, disabled };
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
};

// StartCalibrationWithOptions: mode sphere (the full sweep), level (full turns about the vertical) or
// heading (holds at known headings; heading_deg: the heading held now, recorded by AcceptCalibration
// unless NextHeading recorded it). timeout_s: instead of [calibration] timeout_s.
struct CalibrationRequest {
    CalibrationMode mode = CalibrationMode::sphere;
    std::optional<double> heading_deg;
    std::optional<double> timeout_s;
};

// One acquisition cycle of one root bus: every sensor read at the same deadline.
struct SampleBatch {
    std::int64_t t_ns = 0;                      // acquisition cycle (deadline grid point), CLOCK_MONOTONIC ns
    struct Entry {
        std::string sensor;
        magcal::Vec3 field_platform_uT;         // calibrated (identity when uncalibrated), platform frame
        magcal::Vec3 raw_sensor_uT;
        double heading_deg = 0.0;               // NaN when unknown
        bool calibrated = false;
    };
    std::vector<Entry> entries;
    double array_heading_deg = 0.0;             // NaN when unknown
};

struct ProcessResult {
    std::vector<SampleBatch> batches;           // filled only while streaming() (or when asked)
    std::set<std::string> changed_sensors;      // state/verdict/calibration/coverage changed
    bool manager_changed = false;               // calibration state/progress/field changed
    bool calibration_finished = false;          // the sweep left `collecting` in this call
    // Every cycle stamped before this is whole: each bus worker has queued all its events up to here
    // (its watermark), so a batch with t_ns < complete_before_ns will not grow any more.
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

class Service {
public:
    Service(Config config, ServiceOptions options = {});
    ~Service();
    Service(const Service&) = delete;
    Service& operator=(const Service&) = delete;

    // Loads stored calibrations (corrupt files are moved aside and reported) and starts acquisition.
    // Returns the problems found (never fatal: the daemon runs with what it has).
    std::vector<std::string> start();
    void stop();                               // stops acquisition; idempotent (SIGTERM path)

    // ---- commands (errors: see errc) ----
    magcal::Status start_calibration(const std::vector<std::string>& names);   // empty = all enabled
    // invalid_argument: unknown mode, heading_deg outside mode heading or not finite, timeout_s 0, mode
    // heading without a model field (no [location] or no inclination).
    magcal::Status start_calibration(const std::vector<std::string>& names, const CalibrationRequest& request);
    // Mode heading: records the current still period of every sensor at heading_deg. not_running without a
    // collecting sweep; not_allowed in another mode or when the platform is not still.
    magcal::Status next_heading(double heading_deg);
    magcal::Status cancel_calibration();
    // Applies and stores the fitted results of `names` (empty = all of the sweep). good: accepted;
    // poor: only with force; rejected: never (not_allowed). Every named result is checked first: if one
    // is not acceptable, nothing changes. A result is accepted once (a second accept: not_running), and only
    // while the sensor's chip, bus position and gain are as when the sweep started (else not_allowed).
    // Storage is one transaction (Store::save_all): every file is stored, or none is and the Status is
    // storage_failed naming the one that failed; nothing changes in force then.
    // A sensor whose new result has no alignment (a one-sensor sweep) keeps its previous alignment.
    magcal::Status accept_calibration(const std::vector<std::string>& names, bool force = false);
    // Applies and stores a calibration made elsewhere (magcalctl import), judged like a sweep result:
    // invalid_argument, whatever force says: `source` longer than limits::kSourceBytes, or what
    //   magcal::validate_import refuses (lib/model/validate.hpp): a field norm outside
    //   limits::kFieldNorm{Min,Max}UT (0 = unknown), a bias component beyond limits::kBiasMaxUT, σ̂ > Hm;
    // invalid_argument: a non-finite number, a correction that is not symmetric positive definite, σ̂ < 0,
    //   no field norm (calibration.field_norm_uT ≤ 0 and the daemon's Hm unknown: then the daemon's is used);
    // then its numbers are judged by the fit's rules and limits (magcal::judge_calibration, the chip's range
    // at its gain, the daemon's Hm as the reference): rejected (not_allowed, never applied) on a fatal
    // reason (implausible_scale, implausible_bias, noise_too_high); poor (not_allowed unless force) on a
    // warning (field_norm_mismatch: Hm departs from the daemon's; noise_too_high).
    // already_running while a collecting sweep includes the sensor. Stored atomically, the previous
    // calibration going to the history, with provenance origin "import" and `source` (e.g. the file name,
    // stored with control and bidi characters escaped: text_escape.hpp);
    // the sensor keeps its stored alignment (a property of the mounting, not of the calibration).
    magcal::Status import_calibration(const std::string& name, const magcal::Calibration& calibration,
                                      const std::string& source, bool force = false);
    magcal::Status reset_calibration(const std::string& name);   // back to uncalibrated (kept in history)
    magcal::Status rollback_calibration(const std::string& name, std::int64_t n = 1);
    // Gravity (any scale, platform frame) for tilt compensation; all zero clears it. NaN/inf, or a norm
    // outside limits::kGravityNorm{Min,Max} (overflow, underflow, not gravity) -> invalid_argument.
    magcal::Status set_attitude(const magcal::Vec3& gravity_platform);
    // GNSS course reference (course_reference.hpp): the latest is kept with its CLOCK_MONOTONIC arrival time.
    // invalid_argument: a non-finite number, speed_mps < 0, sigma_deg outside (0, 180]. Loop thread only.
    magcal::Status set_course_reference(double track_deg, double speed_mps, double sigma_deg);
    std::optional<CourseReference> course_reference() const;
    // Stream claims: bookkeeping per client id (the D-Bus unique name). Claims count; release of an
    // unknown claim is not_running. release_client() drops all claims of a vanished client.
    magcal::Status claim_stream(const std::string& client_id);
    magcal::Status release_stream(const std::string& client_id);
    void release_client(const std::string& client_id);
    bool streaming() const;
    // Reload: the caller validates (load_config) and passes a valid Config; Service diffs and applies.
    // Unchanged sensors keep streaming. Refused (invalid_argument) while a sweep collects and the
    // sweep's sensors change. A dbus.bus change is not applied (needs a restart; logged).
    magcal::Status reload(Config new_config);

    // ---- the loop ----
    int wake_fd() const;
    ProcessResult process();

    // ---- read-only views ----
    const Config& config() const;
    std::vector<std::string> sensor_names() const;   // config order
    bool has_sensor(const std::string& name) const;
    std::optional<SensorView> sensor(const std::string& name) const;
    std::vector<SensorView> sensors() const;
    ManagerView manager() const;
    std::vector<SweepReport> sweep_report() const;   // empty before the first sweep ends
    // The samples the last finished sweep kept for `name` (until the next sweep starts; not stored).
    // Errors: unknown_sensor; not_running when no finished sweep of this run included the sensor.
    magcal::Result<SweepSamples> sweep_samples(const std::string& name) const;
    // History of stored calibrations (newest first) as JSON text of the sensor's file, for magcalctl.
    magcal::Result<std::string> calibration_file_json(const std::string& name) const;
    // True once every enabled sensor has been probed since start(): initialised, or faulted at least once
    // (its fault already queued: the next process() shows it). False before start(); true when
    // ServiceOptions::acquire is false or no sensor is enabled.
    // READY=1 waits for this (with a maximum wait).
    bool sensors_probed() const;
    std::string status_summary() const;             // for sd_notify STATUS=: "12 sensors: 11 ok, 1 faulted"

    class Impl;
private:
    std::unique_ptr<Impl> impl_;
    CourseReferenceSlot course_;   // course_reference.cpp
};

}  // namespace magcald
