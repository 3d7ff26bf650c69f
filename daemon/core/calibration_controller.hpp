#pragma once
// The calibration controller: the commands on the sweep and the acceptance rules of its results. It owns
// the Sweep (which owns its state, its collector and which results are accepted) and the identity (chip,
// bus position, gain) of each swept sensor as the sweep started. allow() is the one place that refuses a
// command the sweep's state does not permit (it asks the sweep's transition table, sweep_state.hpp);
// every command below asks it first. Loop thread only.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calibration_session.hpp"
#include "field_reference.hpp"
#include "service_types.hpp"

namespace magcald {

// The identity a calibration belongs to (stored in its provenance, checked on load and on accept).
SensorIdentity identity_of(const SensorConfig& config);
bool same_identity(const SensorIdentity& a, const SensorIdentity& b);
std::string describe(const SensorIdentity& identity);   // "hmc5843 /dev/i2c-1 mux 0x70 ch 0 addr 0x1e gain 1"

// unknown_sensor with the name shown safely (cut at limits::kSensorNameBytes, escaped).
magcal::Status unknown_sensor(const std::string& name);

class CalibrationController {
public:
    enum class Command {
        start,                // a new sweep: refused while one collects
        next_heading,         // a hold of mode heading: only while collecting
        cancel,               // while collecting or waiting for acceptance
        accept,               // a finished sweep (fitted, or partly accepted)
        import_calibration,   // a calibration made elsewhere for `sensor`: not while a collecting sweep includes it
        reconfigure,          // a reload changes `sensor`: not while a collecting sweep includes it
    };
    magcal::Status allow(Command command, const std::string& sensor = {}) const;

    // invalid_argument for a request the modes do not take (unknown mode, heading_deg outside mode
    // heading, timeout_s not positive, mode heading without the model field's direction).
    static magcal::Status check_request(const CalibrationRequest& request, const EarthField& field);
    // The sweep's options for a valid request.
    static SweepOptions options_for(const CalibrationRequest& request, const CalibrationConfig& thresholds, const EarthField& field);

    // ---- transitions ----
    // Starts a sweep of `sensors` (after allow(start)); identities: each as configured now.
    void start(std::vector<SweepSensor> sensors, SweepOptions options, std::map<std::string, SensorIdentity> identities,
               std::optional<double> held_heading_deg, const std::optional<magcal::Vec3>& gravity_platform, std::int64_t now_ns);
    magcal::Status next_heading(double heading_deg);
    // AcceptCalibration ends a collecting sweep of a mode that never ends by itself (heading: the start
    // option's heading is recorded first when NextHeading has recorded no hold yet; not_allowed without any
    // hold). True when the sweep ended in this call; false when nothing was to end.
    magcal::Result<bool> end_for_accept();
    magcal::Status cancel();
    // The results of `names` (empty: every one not accepted yet) that may be accepted with `force`, each
    // once; nothing changes. configured: the sensor's configuration now (nullptr: no such sensor).
    magcal::Result<std::vector<const SweepResult*>> acceptable(
        const std::vector<std::string>& names, bool force,
        const std::function<const SensorConfig*(const std::string&)>& configured) const;
    void mark_accepted(const std::vector<const SweepResult*>& results);   // stored and in force
    // A raw sample (sensor frame) of `sensor` at its cycle stamp: kept while a sweep including it collects.
    void add(const std::string& sensor, std::int64_t t_ns, const magcal::Vec3& raw_uT);
    // Advances time; true when the sweep left collecting in this call (fitted or failed).
    bool tick(std::int64_t now_ns);
    void set_gravity(const std::optional<magcal::Vec3>& gravity_platform);
    // SetLoad's current (A) since t_ns, for a collecting sweep (mode interference uses it, the others ignore it).
    void set_load(double load_a, std::int64_t t_ns);

    // ---- queries ----
    const CalibrationSession* session() const { return session_.get(); }   // nullptr before the first sweep
    bool collecting() const;
    bool collecting(const std::string& sensor) const;   // a collecting sweep includes it
    double progress() const;                             // of the collecting sweep, 0..1
    std::vector<std::string> swept_sensors() const;      // of the running/last sweep, in its order
    std::vector<SweepSensorProgress> sensor_progress() const;   // while collecting, else empty
    std::optional<SweepSensorProgress> progress_of(const std::string& sensor) const;   // while collecting
    // The finished result of `sensor` that is neither accepted nor cancelled (its view shows it), or nullptr.
    const SweepResult* pending_result(const std::string& sensor) const;
    // The result of `sensor` in the last finished sweep of this run, accepted or not (its mounting finding
    // outlives the accept), or nullptr (none, or a sweep is collecting).
    const SweepResult* finished_result(const std::string& sensor) const;
    void fill(ManagerView& view) const;                  // the calibration_* fields
    std::vector<SweepReport> report() const;             // empty before the first sweep ends
    // not_running when no finished sweep of this run included the sensor.
    magcal::Result<SweepSamples> samples(const std::string& sensor) const;

private:
    SweepState state() const { return session_ ? session_->state() : SweepState::idle; }

    std::unique_ptr<Sweep> session_;
    std::map<std::string, SensorIdentity> swept_identity_;   // each swept sensor as configured when it started
};

}  // namespace magcald
