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
// The types it shares with those parts and with the D-Bus layer (errc, views, requests, batches) are
// in service_types.hpp.
//
// Live values
// (Field, RawField, Heading, the manager's headings) are NaN once stale: no sample for max(1 s, 3
// periods), which is normal while the chips idle because nobody streams and no sweep runs.
// One SampleBatch holds the samples of one deadline stamp, whole: it goes out once every bus worker's
// watermark has passed it (or after kCycleMaxWaitNs without a stalled bus's part, which may then follow
// as a second batch with the same t_ns).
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
#include "config.hpp"
#include "course_reference.hpp"
#include "service_types.hpp"
#include "store.hpp"
#include "fit/calibrator.hpp"
#include "model/calibration.hpp"

namespace magcald {

class BusFactory;      // acquisition.hpp
class Acquisition;
class SampleQueue;
class Store;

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
    bool fit_in_background = false;             // a sweep's fit off the loop thread (SweepOptions): the daemon
    std::string software_version;               // empty: the project version magcald_core was built with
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
    // Stores the hard iron learned in use (Sensor1.LearnedBias) of each named sensor as a calibration with
    // provenance origin "learned" (the same A⁻¹ and Hm). unknown_sensor; not_running when nothing was
    // learned (not drifting); not_allowed when what was learned is not good. All are checked first.
    magcal::Status accept_learned(const std::vector<std::string>& names);
    // Gravity (any scale, platform frame) for tilt compensation; all zero clears it. NaN/inf, or a norm
    // outside limits::kGravityNorm{Min,Max} (overflow, underflow, not gravity) -> invalid_argument.
    magcal::Status set_attitude(const magcal::Vec3& gravity_platform);
    // The present load current, A (Manager1.SetLoad): in use b = b0 + k·load for every sensor whose calibration
    // has an interference term (in_use_bias.hpp), and the load timeline of a collecting mode-interference
    // sweep. invalid_argument: not finite, below 0, above limits::kLoadMaxA. 0 until set.
    magcal::Status set_load(double load_a);
    double load_a() const;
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
    bool holds_stream(const std::string& client_id) const;   // it holds at least one claim
    unsigned stream_clients() const;                          // clients holding a claim
    // Reload: the caller validates (load_config) and passes a valid Config; Service diffs and applies.
    // Unchanged sensors keep streaming. Refused (invalid_argument) while a sweep collects and the
    // sweep's sensors change. A dbus.bus change is not applied (needs a restart; logged).
    magcal::Status reload(Config new_config);

    // ---- the loop ----
    int wake_fd() const;
    ProcessResult process();
    // The same into `result`, reusing its memory: the loop's form (no allocation per sample).
    void process(ProcessResult& result);

    // ---- read-only views ----
    const Config& config() const;
    std::vector<std::string> sensor_names() const;   // config order
    // The name of the sensor with SampleBatch::Entry::sensor `id` ("" for none); kept after a reload
    // removed it.
    const std::string& sensor_name(std::uint32_t id) const;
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
    CourseReferenceSlot course_;   // course_reference.hpp
};

}  // namespace magcald
