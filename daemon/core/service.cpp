// magcald::Service: the sensor registry (runtime state of every configured sensor), the commands, storage
// and reload, in front of the calibration controller, the field reference, the heading pipeline and cycle
// assembly. Driven from the loop thread; acquisition threads only push into the SampleQueue.
#include "service.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <span>

#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once

#include <fmt/format.h>
#include <fmt/ranges.h>
#include "log/log.hpp"

#include "acquisition.hpp"
#include "calibration_controller.hpp"
#include "calibration_session.hpp"
#include "sweep_reasons.hpp"
#include "sweep_result.hpp"
#include "cycle_assembly.hpp"
#include "fit/calibrator.hpp"
#include "field_norm_check.hpp"
#include "field_reference.hpp"
#include "heading_pipeline.hpp"
#include "heading/frames.hpp"
#include "heading/heading.hpp"
#include "gnss_learner.hpp"
#include "in_use_bias.hpp"
#include "learned_calibration.hpp"
#include "limits.hpp"
#include "sample_queue.hpp"
#include "sensor_temperature.hpp"
#include "store.hpp"
#include "text_escape.hpp"

namespace magcald {

using magcal::Error;
using magcal::Mat3;
using magcal::Status;
using magcal::Vec3;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::int64_t Clock::monotonic_ns() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::chrono::system_clock::time_point Clock::wall() const { return std::chrono::system_clock::now(); }

const char* to_string(SensorState s) {
    switch (s) {
        case SensorState::ok: return "ok";
        case SensorState::faulted: return "faulted";
        case SensorState::uncalibrated: return "uncalibrated";
        case SensorState::calibrating: return "calibrating";
        case SensorState::disabled: return "disabled";
    }
    return "ok";
}

namespace {

const Vec3 kNaN3 = Vec3::Constant(kNaN);

std::string iso_utc(std::chrono::system_clock::time_point t) {
    std::time_t tt = std::chrono::system_clock::to_time_t(t);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

// The stored calibration belongs to the chip at that bus position, with that gain (or range).
std::string identity_mismatch(const SensorIdentity& stored, const SensorConfig& c) {
    const SensorIdentity now = identity_of(c);
    if (same_identity(stored, now)) return {};
    return fmt::format("the stored calibration was made for {}, the config now says {}; it is not used: recalibrate, or "
                       "restore the old config", describe(stored), describe(now));
}

}  // namespace

class Service::Impl {
public:
    struct Sensor {
        std::uint32_t id = 0;
        SensorConfig config;
        std::optional<CalibrationRecord> record;   // in force (nullopt: uncalibrated)
        std::string storage_problem;               // corrupt/unreadable/mismatching file
        bool faulted = false;
        std::string fault;
        Vec3 raw = kNaN3;
        Vec3 field_platform = kNaN3;
        double heading_deg = kNaN;
        bool disturbed = false;
        FieldNormCheck norm_check;                 // a field norm 2× off from Hm: a units error
        std::int64_t last_ns = 0;
        SensorState reported = SensorState::uncalibrated;
        HealthState reported_health = HealthState::unknown;
        // The in-use monitor's verdict on this sensor's calibration (sensor_health.hpp's hook for
        // `drifting`), set once a second by update_monitor().
        bool drifting = false;
        // The in-use monitor of the calibration in force (none when uncalibrated); `monitored` is the
        // calibration it was armed with (another one in force re-arms it).
        std::optional<magcal::InUseMonitor> monitor;
        magcal::Calibration monitored;
        std::int64_t monitor_ns = 0;     // monotonic time of its last update()
        std::int64_t drifting_since_ns = 0;
        Vec3 drift = kNaN3;              // Sensor1.Drift as last reported
        Vec3 learned_bias = kNaN3;       // Sensor1.LearnedBias as last reported
        double reported_coverage = -1;
        // Its thermometer (smoothed), the mean over the running sweep, and the bias temperature
        // coefficients fitted from its stored calibrations (sensor_temperature.hpp).
        SensorTemperature temperature;

        // The GNSS course learner (gnss_learner.hpp) and, with learn = "suggest", what it would store.
        GnssHeadingLearner gnss;
        int gnss_judged = 0;                         // gnss.taken() at its last judgement
        std::optional<SweepResult> gnss_suggested;
        double gnss_yaw_deg = 0.0;                   // its yaw alignment (GnssLearned::yaw_deg)
        bool gnss_off = false;                       // the calibration in force is off the course (logged)
        SensorCounters counted_before;   // by bus workers that were replaced (an [acquisition] reload)

        Mat3 alignment() const {
            return record && record->alignment && record->alignment->applied ? record->alignment->rotation : Mat3::Identity();
        }
        Mat3 to_platform() const { return alignment() * config.mounting; }
    };

    Impl(Config config, ServiceOptions options) : config_(std::move(config)), options_(std::move(options)) {
        if (!options_.clock) options_.clock = std::make_shared<Clock>();
        if (options_.software_version.empty()) options_.software_version = MAGCALD_VERSION;
        store_ = std::make_unique<Store>(options_.state_dir.value_or(std::filesystem::path(config_.daemon.state_dir)),
                                         config_.calibration.history);
        for (const SensorConfig& c : config_.sensors) add_sensor(c);
        resolve_field();
        rebuild_estimator();
    }

    ~Impl() { stop(); }

    // ---- lifecycle ----
    std::vector<std::string> start() {
        std::vector<std::string> problems;
        if (Status s = store_->prepare(); !s) {
            problems.push_back(s.error().message);
            magcald::log::error("{}", s.error().message);
        }
        for (Sensor& s : sensors_) load_calibration(s, problems);
        if (!field_.warning.empty()) problems.push_back(field_.warning);
        rebuild_estimator();
        if (options_.acquire) {
            acquisition_ = std::make_unique<Acquisition>(config_.acquisition, options_.bus_factory, queue_);
            acquisition_->configure(acquired_list());
            update_active();
        }
        return problems;
    }

    void stop() {
        if (acquisition_) acquisition_->stop();
    }

    // ---- commands ----
    Status start_calibration(const std::vector<std::string>& names, const CalibrationRequest& req = {}) {
        if (Status st = CalibrationController::check_request(req, field_); !st) return st;
        if (Status st = calibration_.allow(CalibrationController::Command::start); !st) return st;
        std::vector<const Sensor*> chosen;
        if (names.empty()) {
            for (const Sensor& s : sensors_)
                if (s.config.enabled) chosen.push_back(&s);
            if (chosen.empty()) return fail(Errc::invalid_argument, "no sensor is enabled in the configuration");
        } else {
            for (const std::string& n : names) {
                const Sensor* s = find(n);
                if (!s) return unknown_sensor(n);
                if (!s->config.enabled)
                    return fail(Errc::not_allowed, fmt::format("sensor {} is disabled in {}; enable it to calibrate it", n, s->config.source));
                if (std::find(chosen.begin(), chosen.end(), s) == chosen.end()) chosen.push_back(s);
            }
        }
        if (req.mode == CalibrationMode::interference)
            for (const Sensor* s : chosen)
                if (!s->record)
                    return fail(Errc::not_allowed, fmt::format("sensor {} has no calibration in force; mode interference measures the "
                                                               "change with the load against it: calibrate it first", s->config.name));
        std::vector<SweepSensor> list;
        std::map<std::string, SensorIdentity> identities;
        for (const Sensor* s : chosen) {
            // The configured mounting only: the sweep re-estimates the alignment on top of it from scratch
            // (the new calibration's symmetric root brings its own small rotation).
            list.push_back(sweep_sensor(*s));
            set_chip_limits(list.back(), s->config);
            identities[s->config.name] = identity_of(s->config);
        }
        SweepOptions sweep_options = CalibrationController::options_for(req, config_.calibration, field_);
        sweep_options.fit_in_background = options_.fit_in_background;
        calibration_.start(std::move(list), std::move(sweep_options), std::move(identities), req.heading_deg, gravity_,
                           options_.clock->monotonic_ns());
        calibration_.set_load(operating_.load_a, options_.clock->monotonic_ns());   // the load in force as it starts
        const std::vector<std::string> n = calibration_.swept_sensors();
        for (const std::string& name : n)
            if (Sensor* s = find(name)) s->temperature.start_sweep();
        magcald::log::info("calibration sweep started for {} sensor(s): {}", n.size(), fmt::join(n, ", "));
        manager_changed_ = true;
        update_active();
        return {};
    }

    SweepSensor sweep_sensor(const Sensor& s) const {
        SweepSensor out{s.config.name, s.config.mounting, s.record ? s.record->calibration.bias_uT : Vec3::Zero()};
        if (s.record) {
            out.current = s.record->calibration;
            // Sphere results stay preferred: a level result that kept a sphere's z terms still carries them.
            const Provenance& p = s.record->provenance;
            if (p.mode == CalibrationMode::sphere ||
                (p.mode == CalibrationMode::level && has_reason(p.reasons, SweepReason::kept_sphere_terms)))
                out.previous_sphere = s.record->calibration;
        }
        return out;
    }

    Status next_heading(double heading_deg) {
        Status st = calibration_.next_heading(heading_deg);
        if (st) manager_changed_ = true;
        return st;
    }

    // The swept sensors' views and the manager's change with every transition of the sweep.
    void sweep_changed() {
        for (const std::string& n : calibration_.swept_sensors()) changed_.insert(n);
        manager_changed_ = true;
        update_active();
    }

    Status cancel_calibration() {
        if (Status st = calibration_.cancel(); !st) return st;
        sweep_changed();
        return {};
    }

    Status accept_calibration(const std::vector<std::string>& names, bool force) {
        // AcceptCalibration ends a collecting sweep of a mode that never ends by itself (heading): fitted first.
        const magcal::Result<bool> ended = calibration_.end_for_accept();
        if (!ended) return ended.error();
        if (*ended) sweep_changed();
        auto acceptable = calibration_.acceptable(names, force, [&](const std::string& n) -> const SensorConfig* {
            const Sensor* s = find(n);
            return s ? &s->config : nullptr;
        });
        if (!acceptable) return acceptable.error();
        const std::vector<const SweepResult*>& results = *acceptable;
        for (const SweepResult* r : results)
            if (r->interference && !find(r->name)->record)
                return fail(Errc::not_allowed, fmt::format("sensor {} has no calibration in force any more; its interference "
                                                           "result belongs to the one it was measured against", r->name));
        // One store transaction: every file or none; apply in memory only what was stored.
        std::vector<std::pair<std::string, CalibrationRecord>> records;
        for (const SweepResult* r : results) {
            const Sensor& s = *find(r->name);
            records.emplace_back(s.config.name, make_record(s, *r, force && r->verdict == magcal::Verdict::poor));
        }
        if (Status st = store_->save_all(records); !st) {
            std::vector<std::string> list;
            for (const auto& rec : records) list.push_back(rec.first);
            magcald::log::error("accepting {} calibration(s) ({}) failed: {}", records.size(), fmt::join(list, ", "), st.error().message);
            return fail(Errc::storage_failed, fmt::format("none of the {} calibration(s) ({}) is stored or in force: {}", records.size(),
                                                          fmt::join(list, ", "), st.error().message));
        }
        for (std::size_t k = 0; k < results.size(); ++k) {
            const SweepResult* r = results[k];
            Sensor& s = *find(r->name);
            s.record = records[k].second;
            s.storage_problem.clear();
            gnss_restart(s);
            changed_.insert(s.config.name);
            magcald::log::info("calibration of {} accepted ({}, σ̂ = {:.3f} µT, bias = [{:.2f}, {:.2f}, {:.2f}] µT)", s.config.name,
                         magcal::to_string(r->verdict),
                         r->sigma_uT, r->calibration.bias_uT.x(), r->calibration.bias_uT.y(), r->calibration.bias_uT.z());
        }
        calibration_.mark_accepted(results);
        rebuild_estimator();
        manager_changed_ = true;
        return {};
    }

    // An imported calibration as the fit would judge its numbers: the same function, the same limits, the
    // daemon's Hm (when known) as the reference and the chip's range at its gain.
    magcal::CalibrationReport judge_import(const magcal::Calibration& cal, const SensorConfig& sensor, bool have_hm) const {
        magcal::CalibrationReport rep;
        rep.fitted = true;
        rep.bias_uT = cal.bias_uT;
        rep.correction = cal.correction;
        rep.distortion = cal.distortion();
        rep.distortion_eigenvalues = Eigen::SelfAdjointEigenSolver<Mat3>(rep.distortion, Eigen::EigenvaluesOnly).eigenvalues();
        rep.field_norm_uT = cal.field_norm_uT;
        rep.sigma_uT = cal.sigma_uT;
        magcal::CalibratorOptions o;
        if (have_hm) o.field_norm_uT = field_.norm_uT;
        SweepSensor limits{sensor.name};
        set_chip_limits(limits, sensor.chip, sensor.gain);
        if (limits.range_uT > 0) o.sensor_range_uT = limits.range_uT;
        magcal::judge_calibration(rep, o, cal.field_norm_uT);
        magcal::set_verdict(rep);
        return rep;
    }

    Status import_calibration(const std::string& name, magcal::Calibration cal, const std::string& source, bool force) {
        Sensor* s = find(name);
        if (!s) return unknown_sensor(name);
        if (Status st = calibration_.allow(CalibrationController::Command::import_calibration, name); !st) return st;
        if (source.size() > limits::kSourceBytes)
            return fail(Errc::invalid_argument, fmt::format("the source of the calibration for {} is {} bytes; at most {} are accepted",
                                                            name, source.size(), limits::kSourceBytes));
        // Finite, physical ranges, a symmetric positive-definite correction: magcal::validate_import, the
        // rule magcalctl's dry run and the store apply too. Refused whatever `force` says (force overrides
        // a verdict, never a range).
        if (Status st = magcal::validate_import(cal); !st)
            return fail(Errc::invalid_argument, fmt::format("the calibration for {}: {}", name, st.error().message));
        const Mat3 c = cal.correction;
        cal.correction = 0.5 * (c + c.transpose());
        const bool have_hm = std::isfinite(field_.norm_uT) && field_.norm_uT > 0;
        if (!(cal.field_norm_uT > 0)) {
            if (!have_hm)
                return fail(Errc::invalid_argument, fmt::format("the calibration for {} has no field norm and magcald has none "
                                                                "configured; give field_norm_uT", name));
            cal.field_norm_uT = field_.norm_uT;
        }
        // Judged by the fit's own rules and limits (lib/fit/calibrator.hpp): fatal -> rejected, warning -> poor.
        const magcal::CalibrationReport judged = judge_import(cal, s->config, have_hm);
        std::vector<std::string> fatal, warning;
        for (const magcal::Reason& r : judged.reasons) {
            if (r.severity == magcal::Severity::fatal) fatal.push_back(r.code + " (" + r.sentence + ")");
            else if (r.severity == magcal::Severity::warning) warning.push_back(r.code + " (" + r.sentence + ")");
        }
        if (judged.verdict == magcal::Verdict::rejected)
            return fail(Errc::not_allowed, fmt::format("the calibration for {} is rejected: {}; it is not applied", name,
                                                       fmt::join(fatal, "; ")));
        if (judged.verdict == magcal::Verdict::poor && !force)
            return fail(Errc::not_allowed, fmt::format("the calibration for {} is poor: {}; import it with force, or recalibrate",
                                                       name, fmt::join(warning, "; ")));
        CalibrationRecord rec;
        rec.calibration = cal;
        rec.provenance = provenance_for(*s);
        Provenance& p = rec.provenance;
        p.field_norm_source = have_hm && std::abs(cal.field_norm_uT - field_.norm_uT) < 1e-9 && field_.source == FieldNormSource::model
                                  ? FieldNormSource::model
                                  : FieldNormSource::given;
        p.field_norm_uT = cal.field_norm_uT;
        p.verdict = judged.verdict;
        for (const magcal::Reason& r : judged.reasons)
            if (r.severity != magcal::Severity::info) p.reasons.emplace_back(r.code);
        p.sigma_uT = cal.sigma_uT;
        p.forced = judged.verdict == magcal::Verdict::poor;
        p.origin = "import";
        p.import_source = escape_untrusted(source);   // stored and logged as one line of plain text
        if (s->record && s->record->alignment) rec.alignment = s->record->alignment;
        if (Status st = store_->save(name, rec); !st)
            return fail(Errc::storage_failed, fmt::format("the imported calibration of {} could not be stored and is not in force: {}",
                                                          name, st.error().message));
        s->record = rec;
        s->storage_problem.clear();
        gnss_restart(*s);
        changed_.insert(name);
        rebuild_estimator();
        magcald::log::info("calibration of {} imported{} ({}, bias = [{:.2f}, {:.2f}, {:.2f}] µT)", name,
                     source.empty() ? "" : " from \"" + p.import_source + "\"",
                     magcal::to_string(p.verdict), cal.bias_uT.x(), cal.bias_uT.y(), cal.bias_uT.z());
        return {};
    }

    Status reset_calibration(const std::string& name) {
        Sensor* s = find(name);
        if (!s) return unknown_sensor(name);
        if (Status st = store_->reset(name); !st) return fail(Errc::storage_failed, st.error().message);
        s->record.reset();
        s->storage_problem.clear();
        gnss_restart(*s);
        changed_.insert(name);
        rebuild_estimator();
        magcald::log::info("calibration of {} reset (kept in its history)", name);
        return {};
    }

    Status rollback_calibration(const std::string& name, std::int64_t n) {
        Sensor* s = find(name);
        if (!s) return unknown_sensor(name);
        auto r = store_->rollback(name, n);
        if (!r) return fail(load_errc(r.error()), r.error().message);
        if (std::string why = identity_mismatch(r->provenance.sensor, s->config); !why.empty()) {
            s->record.reset();
            s->storage_problem = why;
        } else {
            s->record = *r;
            s->storage_problem.clear();
        }
        gnss_restart(*s);
        changed_.insert(name);
        rebuild_estimator();
        return {};
    }

    Status set_attitude(const Vec3& g) {
        if (!g.allFinite()) return fail(Errc::invalid_argument, "the gravity vector must be three finite numbers");
        const bool clear = (g.array() == 0.0).all();   // exactly zero: Eigen's isZero() would take 5e-324 for it
        if (!clear) {
            // The norm in the caller's units; overflow (inf) and underflow (0 or denormal) are not readings.
            const double norm = g.norm();
            if (!std::isfinite(norm) || !(norm >= limits::kGravityNormMin && norm <= limits::kGravityNormMax))
                return fail(Errc::invalid_argument,
                            fmt::format("the gravity vector's norm is {:g}; an accelerometer reading of gravity has a norm from {:g} "
                                        "to {:g} (g, m/s², mg or counts); (0,0,0) clears it",
                                        norm, limits::kGravityNormMin, limits::kGravityNormMax));
        }
        if (clear) gravity_.reset();
        else gravity_ = g;
        calibration_.set_gravity(gravity_);
        manager_changed_ = true;
        return {};
    }

    // Manager1.SetLoad: the current in use now (b = b0 + k·load for every sensor with an interference
    // calibration) and, while mode interference collects, the sweep's load timeline.
    Status set_load(double load_a) {
        if (!std::isfinite(load_a))
            return fail(Errc::invalid_argument, fmt::format("the load must be a finite number of amperes (got {})", load_a));
        if (load_a < 0)
            return fail(Errc::invalid_argument, fmt::format("the load must be 0 A or more (got {:g})", load_a));
        if (load_a > limits::kLoadMaxA)
            return fail(Errc::invalid_argument, fmt::format("the load is {:g} A; at most {:g} A are accepted (the current in "
                                                            "amperes, not milliamperes)", load_a, limits::kLoadMaxA));
        operating_.load_a = load_a;
        calibration_.set_load(load_a, options_.clock->monotonic_ns());
        return {};
    }
    double load_a() const { return operating_.load_a; }

    Status claim_stream(const std::string& client) {
        if (client.empty()) return fail(Errc::invalid_argument, "a client id is required");
        ++claims_[client];
        update_active();
        return {};
    }
    Status release_stream(const std::string& client) {
        auto it = claims_.find(client);
        if (it == claims_.end()) return fail(Errc::not_running, fmt::format("{} holds no stream claim", client));
        if (--it->second <= 0) claims_.erase(it);
        update_active();
        return {};
    }
    void release_client(const std::string& client) {
        claims_.erase(client);
        update_active();
    }
    bool holds_stream(const std::string& client) const { return claims_.count(client) > 0; }
    unsigned stream_clients() const { return static_cast<unsigned>(claims_.size()); }

    Status reload(Config next) {
        ConfigDiff d = diff(config_, next);
        if (d.bus_changed) magcald::log::warn("dbus.bus changed from {} to {}: this needs a restart of magcald, not applied", config_.dbus.bus, next.dbus.bus);
        next.dbus.bus = config_.dbus.bus;
        for (const std::string& n : calibration_.swept_sensors()) {
            const bool touched = std::find(d.changed.begin(), d.changed.end(), n) != d.changed.end() ||
                                 std::find(d.removed.begin(), d.removed.end(), n) != d.removed.end();
            if (touched)
                if (Status st = calibration_.allow(CalibrationController::Command::reconfigure, n); !st) return st;
        }
        const bool store_changed = next.daemon.state_dir != config_.daemon.state_dir || next.calibration.history != config_.calibration.history;
        const bool acquisition_changed = next.acquisition != config_.acquisition;
        config_ = std::move(next);
        if (store_changed && !options_.state_dir)
            store_ = std::make_unique<Store>(config_.daemon.state_dir, config_.calibration.history);
        else if (store_changed)
            store_ = std::make_unique<Store>(*options_.state_dir, config_.calibration.history);
        std::vector<std::string> problems;
        for (const std::string& n : d.removed) {
            std::erase_if(sensors_, [&](const Sensor& s) { return s.config.name == n; });
        }
        for (const SensorConfig& c : config_.sensors) {
            Sensor* s = find(c.name);
            if (!s) {
                add_sensor(c);
                load_calibration(sensors_.back(), problems);
            } else {
                const bool changed = std::find(d.changed.begin(), d.changed.end(), c.name) != d.changed.end();
                s->config = c;
                if (changed || store_changed) load_calibration(*s, problems);
            }
            changed_.insert(c.name);
        }
        std::sort(sensors_.begin(), sensors_.end(), [](const Sensor& a, const Sensor& b) { return a.config.name < b.config.name; });
        reindex();
        resolve_field();
        rebuild_estimator();
        if (acquisition_ && acquisition_changed) {   // fault handling or priority changed: new bus workers
            for (Sensor& s : sensors_)
                if (auto h = acquisition_->health(s.id)) s.counted_before += h->counters;
            acquisition_.reset();
            acquisition_ = std::make_unique<Acquisition>(config_.acquisition, options_.bus_factory, queue_);
        }
        if (acquisition_) acquisition_->configure(acquired_list());
        update_active();
        manager_changed_ = true;
        magcald::log::info("configuration reloaded: {} added, {} removed, {} changed{}", d.added.size(), d.removed.size(), d.changed.size(),
                     d.globals_changed ? ", global settings changed" : "");
        for (const std::string& p : problems) magcald::log::warn("{}", p);
        return {};
    }

    // ---- loop ----
    // One pass over what the bus workers queued: every sample handled once (its sensor found by id),
    // one heading estimate per cycle, and, while someone streams, the cycle's entries written once into
    // the batch that goes out whole.
    void process(ProcessResult& out) {
        stream_.recycle(out.batches);
        out.changed_sensors.clear();
        out.manager_changed = false;
        out.calibration_finished = false;
        const bool stream = !claims_.empty();
        if (!stream) stream_.clear();
        cycles_.drain(
            queue_, [&](const AcqEvent& e) { return handle(e); },
            [&](std::int64_t t, std::span<const AcqEvent> cycle) {
                estimate_heading(t);
                if (stream) add_to_batch(t, cycle);
            });
        const std::int64_t now = options_.clock->monotonic_ns();
        if (calibration_.tick(now)) on_sweep_end(out);
        if (calibration_.collecting())
            for (const SweepSensorProgress& p : calibration_.sensor_progress()) {
                Sensor* s = find(p.name);
                if (s && std::abs(p.coverage - s->reported_coverage) >= 0.01) {
                    s->reported_coverage = p.coverage;
                    changed_.insert(p.name);
                    manager_changed_ = true;
                }
            }
        for (std::size_t k = 0; k < sensors_.size(); ++k) update_monitor(sensors_[k], now);
        update_gnss(now);
        for (std::size_t k = 0; k < sensors_.size(); ++k) {
            Sensor& s = sensors_[k];
            SensorState st = state_of(s);
            if (st != s.reported) {
                s.reported = st;
                changed_.insert(s.config.name);
            }
            if (const HealthState h = health_of(s, k); h != s.reported_health) {
                log_health_change(s, k, h);
                s.reported_health = h;
                changed_.insert(s.config.name);
            }
        }
        out.complete_before_ns = cycles_.complete_before(acquisition_.get());
        if (stream) stream_.release(out.complete_before_ns, now - kCycleMaxWaitNs, out.batches);
        if (!changed_.empty()) out.changed_sensors.insert(changed_.begin(), changed_.end());
        changed_.clear();
        out.manager_changed = manager_changed_ || out.manager_changed;
        manager_changed_ = false;
    }

    bool streaming() const { return !claims_.empty(); }
    const CalibrationController& calibration() const { return calibration_; }

    bool sensors_probed() const {
        if (!options_.acquire) return true;
        if (!acquisition_) return false;   // before start()
        for (const Sensor& s : sensors_) {
            if (!s.config.enabled) continue;
            auto h = acquisition_->health(s.id);
            if (!h || !h->probed) return false;
        }
        return true;
    }

    // ---- views ----
    SensorView view(const Sensor& s) const {
        SensorView v;
        v.name = s.config.name;
        v.state = state_of(s);
        v.device = s.config.device;
        v.location = s.config.location();
        v.rate_hz = s.config.rate_hz;
        const bool fresh = s.last_ns > 0 && options_.clock->monotonic_ns() - s.last_ns < stale_after_ns(s);
        v.raw_sensor_uT = fresh ? s.raw : kNaN3;
        v.field_platform_uT = fresh ? s.field_platform : kNaN3;
        v.heading_deg = fresh ? s.heading_deg : kNaN;
        v.disturbed = fresh && s.disturbed;
        const std::size_t k = index_of(s.id);   // its place in sensors_ and the heading pipeline
        v.health = health_of(s, k);
        v.drift_uT = s.drift;
        v.learned_bias_uT = s.learned_bias;
        v.temperature_c = fresh ? s.temperature.now_c() : kNaN;
        v.temperature_coefficients_uT_per_c = s.temperature.coefficients();
        if (s.record && s.record->interference) v.interference_uT_per_A = s.record->interference->k_uT_per_A;
        if (const magcal::SensorConsistency* c = headings_.consistency(k); c && fresh && v.health != HealthState::unknown) {
            v.disagreement_angle_deg = c->angle_deg;
            v.disagreement_length_uT = c->length_uT;
        }
        v.last_sample_ns = s.last_ns;
        v.calibrated = s.record.has_value();
        if (s.record) {
            v.bias_uT = s.record->calibration.bias_uT;
            v.correction = s.record->calibration.correction;
            v.sigma_uT = s.record->calibration.sigma_uT;
            show_provenance(s.record->provenance, v);
            const auto now_s = std::chrono::duration_cast<std::chrono::seconds>(options_.clock->wall().time_since_epoch()).count();
            v.calibration_age_s = static_cast<double>(now_s - s.record->provenance.time_unix_s);
            v.alignment_deg = s.record->alignment ? s.record->alignment->angle_deg : kNaN;
        } else {
            v.sigma_uT = kNaN;
            v.calibration_age_s = kNaN;
            v.alignment_deg = kNaN;
        }
        // A sweep that includes this sensor shows its live or final numbers until the next one.
        if (auto p = calibration_.progress_of(s.config.name)) {
            v.coverage = p->coverage;
            v.missing_regions = p->missing_regions;
        } else if (const SweepResult* r = calibration_.pending_result(s.config.name)) {
            // Shown as it would be stored: the provenance of the result, with the fit's own coverage.
            Provenance p;
            fill_provenance(*r, p);
            show_provenance(p, v);
            v.coverage = r->coverage;
        }
        v.mounting_suspect = mounting_suspect(s);
        if (s.faulted) v.fault = s.fault;
        else if (!s.storage_problem.empty()) v.fault = s.storage_problem;
        else if (fresh) v.fault = s.norm_check.warning();
        if (acquisition_)
            if (auto h = acquisition_->health(s.id)) {
                v.counters = s.counted_before;
                v.counters += h->counters;
                v.realtime = h->realtime;
                if (s.faulted && !h->last_error.empty()) v.fault = h->last_error;
            }
        return v;
    }

    // The last finished sweep's named mounting, unless the configuration says it already (within 1°: a
    // reload that put the suggested line in makes it go).
    std::optional<Mat3> mounting_suspect(const Sensor& s) const {
        const SweepResult* r = calibration_.finished_result(s.config.name);
        if (!r || !r->mounting_suspect || !r->mounting_suspect->wrong) return std::nullopt;
        const Mat3& m = r->mounting_suspect->mounting;
        if (magcal::rotation_angle_deg(s.config.mounting.transpose() * m) < 1.0) return std::nullopt;
        return m;
    }

    ManagerView manager() const {
        ManagerView m;
        calibration_.fill(m);
        m.field_norm_uT = field_.norm_uT;
        m.field_norm_source = field_.source;
        m.declination_deg = field_.declination_deg;
        m.inclination_deg = field_.inclination_deg;
        m.field_warning = field_.warning;
        const HeadingNow h = headings_.now(field_.declination_deg, options_.clock->monotonic_ns());
        m.heading_deg = h.magnetic_deg;
        m.true_heading_deg = h.true_deg;
        m.heading_accuracy_deg = h.accuracy_deg;
        m.gravity_platform = gravity_;
        for (const Sensor& s : sensors_) m.sensors.push_back(s.config.name);
        m.dropped_events = queue_.dropped();
        m.disturbance = disturbance();
        return m;
    }

    // Sensor1.Health of sensors_[k] (sensor_health.hpp): the consistency check's state, unless the sensor
    // does not read calibrated (a fault takes precedence).
    HealthState health_of(const Sensor& s, std::size_t k) const {
        HealthInputs in;
        const SensorState st = state_of(s);
        in.reads_calibrated = s.record.has_value() && st != SensorState::disabled && st != SensorState::faulted;
        if (const magcal::SensorConsistency* c = headings_.consistency(k)) in.consistency = c->state;
        in.drifting = s.drifting;
        return health_state(in);
    }

    void log_health_change(const Sensor& s, std::size_t k, HealthState h) const {
        const magcal::SensorConsistency* c = headings_.consistency(k);
        if (h == HealthState::inconsistent && c)
            magcald::log::warn("sensor {} ({}) disagrees with the others: {:.1f}° and {:+.1f} µT from their consensus (limits {:.1f}°, "
                         "{:.1f} µT); left out of the array heading until it agrees again",
                         s.config.name, s.config.location(), c->angle_deg, c->length_uT, c->angle_limit_deg, c->length_limit_uT);
        else if (h == HealthState::drifting && s.reported_health != HealthState::drifting)
            magcald::log::warn("sensor {} ({}): its calibration no longer fits its own samples: the hard iron has moved (first estimate "
                         "[{:+.2f}, {:+.2f}, {:+.2f}] µT, from a window that still holds the old state; Sensor1.Drift follows it; "
                         "[calibration] learn = \"{}\")",
                         s.config.name, s.config.location(), s.drift.x(), s.drift.y(), s.drift.z(), config_.calibration.learn);
        else if (s.reported_health == HealthState::inconsistent && h == HealthState::ok)
            magcald::log::info("sensor {} ({}) agrees with the others again; back in the array heading", s.config.name, s.config.location());
    }

    // Over the sensors that read (not disabled, not faulted): none flagged, some (local), or all (external).
    Disturbance disturbance() const {
        int reading = 0, disturbed = 0;
        const std::int64_t now = options_.clock->monotonic_ns();
        for (const Sensor& s : sensors_) {
            const SensorState st = state_of(s);
            if (st == SensorState::disabled || st == SensorState::faulted) continue;
            ++reading;
            if (s.disturbed && s.last_ns > 0 && now - s.last_ns < stale_after_ns(s)) ++disturbed;
        }
        if (disturbed == 0) return Disturbance::none;
        return disturbed == reading ? Disturbance::external : Disturbance::local;
    }

    const std::string& sensor_name(std::uint32_t id) const {
        static const std::string none;
        return id < names_by_id_.size() ? names_by_id_[id] : none;
    }

    std::vector<SweepReport> sweep_report() const { return calibration_.report(); }

    std::string summary() const {
        std::map<std::string, int> by;
        for (const Sensor& s : sensors_) ++by[to_string(state_of(s))];
        std::string out = fmt::format("{} sensors:", sensors_.size());
        bool first = true;
        for (auto& [k, n] : by) {
            out += fmt::format("{} {} {}", first ? "" : ",", n, k);
            first = false;
        }
        if (calibration_.collecting()) out += fmt::format("; calibrating {:.0f}%", 100 * calibration_.progress());
        return out;
    }

    Sensor* find(const std::string& n) {
        for (Sensor& s : sensors_)
            if (s.config.name == n) return &s;
        return nullptr;
    }
    const Sensor* find(const std::string& n) const { return const_cast<Impl*>(this)->find(n); }

    Config config_;
    ServiceOptions options_;
    std::vector<Sensor> sensors_;
    std::unique_ptr<Store> store_;
    SampleQueue queue_;

private:
    std::int64_t stale_after_ns(const Sensor& s) const {
        return std::max<std::int64_t>(1'000'000'000, static_cast<std::int64_t>(3e9 / s.config.rate_hz));
    }

    void add_sensor(const SensorConfig& c) {
        Sensor s;
        s.id = next_id_++;
        s.config = c;
        if (names_by_id_.size() <= s.id) names_by_id_.resize(s.id + 1);
        names_by_id_[s.id] = c.name;
        sensors_.push_back(std::move(s));
        reindex();
    }

    // index_of_id_[id]: the sensor's place in sensors_ (kNoSensor once removed by a reload).
    static constexpr std::uint32_t kNoSensor = 0xffffffff;
    void reindex() {
        index_of_id_.assign(next_id_, kNoSensor);
        for (std::size_t k = 0; k < sensors_.size(); ++k) index_of_id_[sensors_[k].id] = static_cast<std::uint32_t>(k);
    }
    std::uint32_t index_of(std::uint32_t id) const { return id < index_of_id_.size() ? index_of_id_[id] : kNoSensor; }

    void load_calibration(Sensor& s, std::vector<std::string>& problems) {
        s.record.reset();
        s.storage_problem.clear();
        auto f = store_->load(s.config.name);
        if (!f) {
            s.storage_problem = f.error().message;
            problems.push_back(fmt::format("{}: {}", s.config.name, f.error().message));
            return;
        }
        if (!f->current) return;
        if (std::string why = identity_mismatch(f->current->provenance.sensor, s.config); !why.empty()) {
            s.storage_problem = why;
            problems.push_back(fmt::format("{}: {}", s.config.name, why));
            magcald::log::warn("{}: {}", s.config.name, why);
            return;
        }
        s.record = f->current;
    }

    std::vector<AcquiredSensor> acquired_list() const {
        std::vector<AcquiredSensor> out;
        for (const Sensor& s : sensors_) out.push_back({s.id, s.config});
        return out;
    }

    void update_active() {
        const bool active = !claims_.empty() || calibration_.collecting();
        if (acquisition_) acquisition_->set_active(active);
        queue_.set_prompt(active);   // else (always_on sensors only) samples may wait kLazyWakeNs
    }

    SensorState state_of(const Sensor& s) const {
        if (!s.config.enabled) return SensorState::disabled;
        if (s.faulted) return SensorState::faulted;
        if (calibration_.collecting(s.config.name)) return SensorState::calibrating;
        if (!s.record) return SensorState::uncalibrated;
        return SensorState::ok;
    }

    void resolve_field() { field_ = magcald::resolve_field(config_, options_.magnetic_model_dir, options_.clock->wall()); }

    void rebuild_estimator() {
        std::vector<magcal::ArraySensor> list;
        for (const Sensor& s : sensors_) {
            magcal::ArraySensor a;
            if (s.record) {
                a.calibration = s.record->calibration;
                a.quality.samples = s.record->provenance.used_samples;
                // The fit's own Cramér–Rao covariance when the sweep (this run's, or the stored one) gave it;
                // else lib/heading falls back to the full-sphere approximation at `samples`.
                a.quality.covariance = s.record->covariance;
            }
            a.mounting = s.config.mounting;
            a.alignment = s.alignment();
            list.push_back(a);
        }
        // By id: a sensor keeps its consistency judgement unless its calibration, mounting or alignment
        // changed (or a reload changed the set of sensors).
        std::vector<std::uint32_t> ids;
        for (const Sensor& s : sensors_) ids.push_back(s.id);
        headings_.rebuild(std::move(list), field_.for_heading(), std::move(ids));
        for (Sensor& s : sensors_) arm_monitor(s);
        for (Sensor& s : sensors_) refit_temperature(s);
    }

    // The bias temperature coefficients of `s` from its stored calibrations (the file as stored now: the
    // calibration in force and its history). Only with a calibration in force: then its file was read
    // (or written) already, so a corrupt one was reported by load_calibration, not moved aside here.
    void refit_temperature(Sensor& s) {
        const magcal::Vec3 before = s.temperature.coefficients();
        if (!s.record) {
            s.temperature.refit(SensorFile{}, identity_of(s.config));
        } else if (auto f = store_->load(s.config.name)) {
            s.temperature.refit(*f, identity_of(s.config));
        } else {
            magcald::log::warn("{}: the temperature coefficients are not fitted: {}", s.config.name, f.error().message);
            s.temperature.refit(SensorFile{}, identity_of(s.config));
        }
        const magcal::Vec3 after = s.temperature.coefficients();
        if (before.allFinite() == after.allFinite() && (!after.allFinite() || before == after)) return;
        changed_.insert(s.config.name);
        if (after.allFinite()) magcald::log::info("sensor {}: bias temperature coefficients {}", s.config.name, s.temperature.fit().message);
        else magcald::log::info("sensor {}: no bias temperature coefficients ({})", s.config.name, s.temperature.fit().message);
    }

    // The hard-iron bias of the calibration in force at the sensor's temperature now: b(T) = b_cal +
    // c·(T − T_cal) (unchanged while c or a temperature is unknown). What the in-use monitor learns is
    // relative to it.
    Vec3 temperature_bias_now(const Sensor& s) const {
        return temperature_bias(*s.record, s.temperature.coefficients(), s.temperature.now_c());
    }
    // The bias the calibrated output uses: every term the calibration's bias moves by in use is added here
    // (the temperature's, then the load's: in_use_bias.hpp).
    Vec3 bias_in_use(const Sensor& s) const { return in_use_bias(*s.record, operating_, temperature_bias_now(s)); }

    // A calibration came into force (start, accept, import, rollback, reset, learned, reload): the monitor
    // starts over with it. Unchanged calibrations keep their monitor.
    void arm_monitor(Sensor& s) {
        // A calibration learned from the GNSS course is checked against the course (gnss_learner.hpp), not
        // by the sphere monitor: it determines the horizontal terms only, and on a driving vehicle (level,
        // a few headings per window) the monitor's sphere re-estimate moved a correct bias by 1.75 µT.
        if (!s.record || !(s.record->calibration.field_norm_uT > 0) || s.record->provenance.origin == "gnss") {
            s.monitor.reset();
            s.drifting = false;
            return;
        }
        const magcal::Calibration& c = s.record->calibration;
        if (s.monitor && c.bias_uT == s.monitored.bias_uT && c.correction == s.monitored.correction &&
            c.field_norm_uT == s.monitored.field_norm_uT && c.sigma_uT == s.monitored.sigma_uT)
            return;
        magcal::MonitorOptions o;
        o.rate_hz = s.config.rate_hz;
        s.monitor.emplace(monitor_calibration(*s.record), o);
        s.monitored = c;
        // The first judgement 5 s after arming (250 samples at 50 Hz; the monitor itself needs n_eff ≥ 100):
        // until then Drift stays unknown, so a calibration just put in force announces nothing at once.
        s.monitor_ns = options_.clock->monotonic_ns() + 4'000'000'000;
        s.drifting = false;
    }

    // Once a second per monitored sensor: the drift test, Sensor1.Drift/LearnedBias, and with learn =
    // "apply" the learned calibration stored (never while disturbed or inconsistent).
    void update_monitor(Sensor& s, std::int64_t now) {
        if (!s.monitor || now - s.monitor_ns < 1'000'000'000) return;
        const double dt = static_cast<double>(now - s.monitor_ns) * 1e-9;
        s.monitor_ns = now;
        const magcal::MonitorHealth h = s.monitor->update(dt);
        if (h == magcal::MonitorHealth::drifting && !s.drifting) s.drifting_since_ns = now;
        s.drifting = h == magcal::MonitorHealth::drifting;
        const magcal::LearnedHardIron& l = s.monitor->learned();
        const Vec3 drift = s.monitor->drift_uT();
        const Vec3 learned = learned_ready(s, now) && config_.calibration.learn != "off" ? Vec3(temperature_bias_now(s) + l.drift_uT)
                                                                                          : kNaN3;
        // Announced when they move by more than the window's wander (PropertiesChanged, and the loop's
        // change set is the one thing here that allocates).
        if (moved(drift, s.drift) || moved(learned, s.learned_bias)) {
            s.drift = drift;
            s.learned_bias = learned;
            changed_.insert(s.config.name);
        }
        if (config_.calibration.learn == "apply" && learned.allFinite() && !field_disturbed_)
            if (Status st = store_learned(s); !st) magcald::log::error("{}", st.error().message);
    }

    // A learned bias worth offering: drifting, a good window, and the window restarted when drifting began
    // has gathered half a time constant (15 s) of the new state: the first windows after the restart
    // cover part of the sphere (measured: 0.61 µT off after a 10 µT step, against 0.6 µT wanted).
    bool learned_ready(const Sensor& s, std::int64_t now) const {
        return s.monitor && s.drifting && s.monitor->learned().good() && now - s.drifting_since_ns >= kLearnAfterDriftingNs;
    }
    static constexpr std::int64_t kLearnAfterDriftingNs = 15'000'000'000;

    // Known ↔ unknown, or a component moved by 0.25 µT or more.
    static bool moved(const Vec3& a, const Vec3& b) {
        if (a.allFinite() != b.allFinite()) return true;
        return a.allFinite() && (a - b).cwiseAbs().maxCoeff() >= 0.25;
    }

    // The learned calibration of `s` stored through the store's transaction and put in force.
    Status store_learned(Sensor& s) {
        if (!s.monitor || !s.record) return fail(Errc::not_running, fmt::format("{} has no calibration in force", s.config.name));
        const magcal::LearnedHardIron& l = s.monitor->learned();
        if (!s.learned_bias.allFinite())
            return fail(Errc::not_running, fmt::format("nothing has been learned for {}", s.config.name));
        // Relative to the bias at the temperature now, and made at it (sensor_temperature.hpp).
        CalibrationRecord rec = learned_record_at(*s.record, s.temperature.coefficients(), s.temperature.now_c(), l);
        stamp_time_and_place(rec.provenance);
        rec.provenance.software_version = options_.software_version;
        rec.provenance.sensor = identity_of(s.config);
        if (Status st = store_->save_all({{s.config.name, rec}}); !st)
            return fail(Errc::storage_failed, fmt::format("the learned calibration of {} could not be stored and is not in force: {}",
                                                          s.config.name, st.error().message));
        magcald::log::info("calibration of {} learned in use: bias [{:.2f}, {:.2f}, {:.2f}] µT, moved by [{:+.2f}, {:+.2f}, {:+.2f}] µT",
                     s.config.name, rec.calibration.bias_uT.x(), rec.calibration.bias_uT.y(), rec.calibration.bias_uT.z(),
                     l.drift_uT.x(), l.drift_uT.y(), l.drift_uT.z());
        s.record = rec;
        s.storage_problem.clear();
        s.drift = kNaN3;
        s.learned_bias = kNaN3;
        changed_.insert(s.config.name);
        rebuild_estimator();   // re-arms the monitor with the learned calibration
        return {};
    }

public:
    // Manager1.AcceptLearned: every named sensor must have a good learned bias, then each is stored.
    Status accept_learned(std::vector<std::string> names) {
        if (std::optional<Status> st = accept_gnss(names)) return *st;   // the GNSS part, below
        if (names.empty()) {
            for (const Sensor& s : sensors_)
                if (s.learned_bias.allFinite()) names.push_back(s.config.name);
            if (names.empty()) return fail(Errc::not_running, "nothing has been learned for any sensor");
        }
        std::vector<Sensor*> list;
        for (const std::string& n : names) {
            Sensor* s = find(n);
            if (!s) return unknown_sensor(n);
            if (config_.calibration.learn == "off" || !s->monitor || !s->drifting || !s->monitor->learned().determined)
                return fail(Errc::not_running, fmt::format("nothing has been learned for {}", n));
            if (!s->learned_bias.allFinite())
                return fail(Errc::not_allowed, fmt::format("what was learned for {} is not good enough to store (the window does "
                                                           "not fit one sphere, or the change is not significant)", n));
            list.push_back(s);
        }
        for (Sensor* s : list)
            if (Status st = store_learned(*s); !st) return st;
        return {};
    }

private:
    // The GNSS course learner's part (defined below, after the class).
    void update_gnss(std::int64_t now);
    void judge_gnss(Sensor& s);
    std::optional<GnssGeometry> gnss_geometry(const Sensor& s) const;
    Status store_gnss(const std::vector<Sensor*>& list);
    std::optional<Status> accept_gnss(const std::vector<std::string>& names);
    static void gnss_restart(Sensor& s) {
        s.gnss.clear();
        s.gnss_judged = 0;
        s.gnss_suggested.reset();
    }
    CourseLegs legs_;
    std::int64_t gnss_second_ = -1;   // the last second judged by legs_
    bool gnss_no_field_logged_ = false;

public:
    void add_course_reference(const CourseReference& r) { legs_.add(r); }

private:

    // Returns true for a usable sample.
    bool handle(const AcqEvent& e) {
        const std::uint32_t index = index_of(e.sensor_id);
        if (index == kNoSensor) return false;   // a sensor removed by a reload
        Sensor* s = &sensors_[index];
        switch (e.kind) {
            case AcqEventKind::faulted:
                s->faulted = true;
                s->fault = e.error;
                changed_.insert(s->config.name);
                return false;
            case AcqEventKind::recovered:
                s->faulted = false;
                s->fault.clear();
                changed_.insert(s->config.name);
                return false;
            case AcqEventKind::overflow:
            case AcqEventKind::watermark:
                return false;
            case AcqEventKind::sample:
                break;
        }
        if (s->faulted) {   // a sample after a fault means it is back (the recovered event precedes it)
            s->faulted = false;
            changed_.insert(s->config.name);
        }
        s->raw = e.raw_uT;
        s->last_ns = e.read_ns;
        s->temperature.add(e.temperature_c, e.read_ns);
        const Vec3 calibrated = s->record ? Vec3(s->record->calibration.correction * (e.raw_uT - bias_in_use(*s))) : e.raw_uT;
        s->field_platform = s->to_platform() * calibrated;
        // Calibrated norm when calibrated (iron removed), else raw: field_norm_check.hpp says why 2×.
        if (s->norm_check.add(calibrated.norm(), e.read_ns, field_.norm_uT)) {
            if (s->norm_check.warning().empty())
                magcald::log::info("sensor {} ({}): field norm back within 2× of the reference field", s->config.name, s->config.location());
            else
                magcald::log::warn("sensor {} ({}): {}", s->config.name, s->config.location(), s->norm_check.warning());
            changed_.insert(s->config.name);
        }
        headings_.set_reading(index, calibrated, s->record.has_value());
        // In use: the calibrated sample (sensor frame) to its monitor, unless the field itself is disturbed
        // (every calibrated sensor's norm off at once). A sensor's own disturbance or disagreement with the
        // others is not a reason: a moved hard iron is exactly that, and dropping those samples would
        // leave the monitor blind to it and its sphere fit biased towards the samples near Hm. A transient
        // is told from a moved iron by the monitor itself (persistence, one consistent sphere).
        if (s->monitor && !field_disturbed_) s->monitor->add(calibrated);
        if (calibration_.collecting(s->config.name)) s->temperature.add_sweep(e.temperature_c);

        if (!field_disturbed_) s->gnss.add(e.t_ns, e.raw_uT);
        calibration_.add(s->config.name, e.t_ns, e.raw_uT);
        return true;
    }

    // cycle_ns: the acquisition cycle's stamp.
    void estimate_heading(std::int64_t cycle_ns) {
        const std::int64_t now = options_.clock->monotonic_ns();
        // Readings older than their staleness limit do not vote.
        for (std::size_t k = 0; k < sensors_.size() && k < headings_.size(); ++k) {
            const Sensor& s = sensors_[k];
            if (s.faulted || !s.record || now - s.last_ns > stale_after_ns(s)) headings_.exclude(k);
        }
        headings_.estimate(gravity_, now, cycle_ns);
        const magcal::ArrayHeading& heading = headings_.result();
        for (std::size_t k = 0; k < sensors_.size() && k < heading.sensors.size(); ++k) {
            Sensor& s = sensors_[k];
            const magcal::SensorHeadingResult& r = heading.sensors[k];
            if (!s.record) {
                s.heading_deg = kNaN;
                s.disturbed = false;
                continue;
            }
            s.heading_deg = r.heading_deg;
            s.disturbed = r.disturbance.flags != magcal::kDisturbNone;
        }
        // The field disturbed for everyone (two or more calibrated sensors read, all disturbed): no sample
        // of this cycle's successors goes to the in-use monitors and nothing is learned.
        int reading = 0, disturbed = 0;
        for (const Sensor& s : sensors_)
            if (s.record && !s.faulted && now - s.last_ns <= stale_after_ns(s)) {
                ++reading;
                disturbed += s.disturbed ? 1 : 0;
            }
        field_disturbed_ = reading >= 2 && disturbed == reading;
    }

    // The cycle's samples, as handled just now, into the stream's batch of stamp t (merged with the
    // pieces of other buses); the array heading of this cycle's estimate, and the true heading from it.
    void add_to_batch(std::int64_t t, std::span<const AcqEvent> cycle) {
        SampleBatch& b = stream_.piece(t);
        for (const AcqEvent& e : cycle) {
            if (e.kind != AcqEventKind::sample) continue;
            const std::uint32_t k = index_of(e.sensor_id);
            if (k == kNoSensor) continue;
            const Sensor& s = sensors_[k];
            b.entries.push_back({s.id, s.field_platform, s.raw, s.heading_deg, s.record.has_value(), s.disturbed});
        }
        const double heading = headings_.array_heading_deg();
        if (!std::isnan(heading)) {
            b.array_heading_deg = heading;
            b.true_heading_deg = std::isnan(field_.declination_deg) ? kNaN : magcal::true_heading(heading, field_.declination_deg);
            b.heading_accuracy_deg = headings_.result().sigma_deg;
        }
    }

    // What the provenance of a sweep's and of an import's calibration share: when and where it was made,
    // by which version, for which chip at which bus position and gain.
    Provenance provenance_for(const Sensor& s) const {
        Provenance p;
        stamp_time_and_place(p);
        p.declination_deg = std::isfinite(field_.declination_deg) ? field_.declination_deg : 0.0;
        p.software_version = options_.software_version;
        p.sensor = identity_of(s.config);
        return p;
    }

    void stamp_time_and_place(Provenance& p) const {
        const auto wall = options_.clock->wall();
        p.time_utc = iso_utc(wall);
        p.time_unix_s = std::chrono::duration_cast<std::chrono::seconds>(wall.time_since_epoch()).count();
        if (config_.location) {
            p.lat_deg = config_.location->lat_deg;
            p.lon_deg = config_.location->lon_deg;
            p.alt_m = config_.location->alt_m;
            p.model = config_.magnetic_model.name;
        }
    }

    CalibrationRecord make_record(const Sensor& s, const SweepResult& r, bool forced) const {
        // Mode interference: the calibration in force, its provenance unchanged, with the load term and its own.
        if (r.interference && s.record) {
            CalibrationRecord rec = *s.record;
            rec.interference = r.interference;
            Provenance when;
            stamp_time_and_place(when);
            rec.interference->time_utc = when.time_utc;
            rec.interference->time_unix_s = when.time_unix_s;
            rec.interference->software_version = options_.software_version;
            rec.interference->forced = forced;
            return rec;
        }
        CalibrationRecord rec;
        rec.calibration = r.calibration;
        rec.provenance = provenance_for(s);
        fill_provenance(r, rec.provenance);
        rec.provenance.forced = forced;
        rec.provenance.temperature_c = s.temperature.sweep_mean_c();   // NaN without a thermometer
        rec.alignment = r.alignment;
        rec.covariance = r.covariance;
        // A sweep of this sensor alone cannot align it to the array: the last alignment stays valid
        // (it is a property of the mounting and the chip, which did not change).
        if (!rec.alignment && s.record && s.record->alignment) rec.alignment = s.record->alignment;
        return rec;
    }

    void on_sweep_end(ProcessResult& out) {
        const CalibrationSession& session = *calibration_.session();
        out.calibration_finished = true;
        manager_changed_ = true;
        for (const SweepSensor& s : session.sensors()) changed_.insert(s.name);
        if (session.state() == SweepState::failed) {
            magcald::log::warn("calibration sweep failed: {}", session.failure_reason());
        } else {
            for (const SweepResult& r : session.results())
                magcald::log::info("sweep result {}: {} ({}) σ̂ = {:.3f} µT, {} samples, coverage {:.0f}%", r.name,
                             magcal::to_string(r.verdict),
                             fmt::join(reason_names(r.reasons), ", "), r.sigma_uT, r.used_samples, 100 * r.coverage);
            if (config_.calibration.auto_accept) {
                std::vector<std::string> good;
                for (const SweepResult& r : session.results())
                    if (r.fitted && r.verdict == magcal::Verdict::good) good.push_back(r.name);
                if (!good.empty())
                    if (Status st = accept_calibration(good, false); !st) magcald::log::error("auto-accept: {}", st.error().message);
            }
        }
        update_active();
    }

    std::unique_ptr<Acquisition> acquisition_;
    CycleAssembly cycles_;
    CycleBuffer stream_;                        // cycles being assembled for the stream
    std::vector<std::uint32_t> index_of_id_;    // sensor id -> its index in sensors_
    std::vector<std::string> names_by_id_;      // sensor id -> name; kept after a removal (pending batches)
    CalibrationController calibration_;
    std::map<std::string, int> claims_;
    std::optional<Vec3> gravity_;
    EarthField field_;
    HeadingPipeline headings_;
    std::set<std::string> changed_;
    bool manager_changed_ = false;
    bool field_disturbed_ = false;   // every calibrated sensor disturbed in the last cycle (estimate_heading)
    OperatingPoint operating_;       // SetLoad's current: the in-use terms of the calibrations (in_use_bias.hpp)
    std::uint32_t next_id_ = 1;
};

// ---- GNSS course learning (gnss_learner.hpp): the learner's seconds judged, its fits judged and put in
// force as [calibration] learn says ----

namespace {
constexpr int kGnssJudgeEvery = 10;           // new holds (seconds) between two fits
constexpr double kGnssWorthRmsDeg = 0.7;      // the calibration in force this far off the course (rms): learn
constexpr double kGnssGoodRmsDeg = 2.0;       // the learned one must fit the course this well (rms)
}  // namespace

std::optional<GnssGeometry> Service::Impl::gnss_geometry(const Sensor& s) const {
    // Course is true, the magnetometer magnetic: without the declination (the WMM at [location], or
    // [field] declination) a course is no heading reference.
    if (!std::isfinite(field_.declination_deg) || !std::isfinite(field_.inclination_deg) || !field_.has_norm()) return std::nullopt;
    constexpr double kDeg = std::numbers::pi / 180.0;
    const double inc = field_.inclination_deg * kDeg, dec = field_.declination_deg * kDeg, hm = field_.norm_uT;
    GnssGeometry g;
    g.field_ned_uT = Vec3(hm * std::cos(inc) * std::cos(dec), hm * std::cos(inc) * std::sin(dec), hm * std::sin(inc));
    g.declination_deg = field_.declination_deg;
    g.to_platform = s.to_platform();
    g.gravity_platform = gravity_.value_or(Vec3::UnitZ());
    return g;
}

void Service::Impl::update_gnss(std::int64_t now) {
    // Second m is judged once m + 3 and a grace second for the queue's late samples are over.
    const std::int64_t last = now / 1'000'000'000 - 2 - kGnssHalfWindowS;
    if (last <= gnss_second_) return;
    const std::int64_t first = gnss_second_ < 0 ? last : std::max(gnss_second_ + 1, last - 4);   // the rings hold 16 s
    gnss_second_ = last;
    for (std::int64_t m = first; m <= last; ++m) {
        const std::optional<double> course = legs_.steady(m);
        if (!course) continue;
        for (Sensor& s : sensors_) {
            if (s.faulted || !s.config.enabled || calibration_.collecting(s.config.name)) continue;
            const std::optional<GnssGeometry> g = gnss_geometry(s);
            if (!g) {
                if (!gnss_no_field_logged_)
                    magcald::log::warn("GNSS course references are not used: magcald has no declination and inclination (give [location] "
                                 "for the magnetic model, or [field] with them)");
                gnss_no_field_logged_ = true;
                break;
            }
            s.gnss.take(m, *course, *g);
        }
    }
    for (Sensor& s : sensors_)
        if (s.gnss.taken() - s.gnss_judged >= kGnssJudgeEvery) judge_gnss(s);
}

void Service::Impl::judge_gnss(Sensor& s) {
    s.gnss_judged = s.gnss.taken();
    const std::optional<GnssGeometry> g = gnss_geometry(s);
    if (!g) return;
    const std::optional<magcal::Calibration> current = s.record ? std::optional(s.record->calibration) : std::nullopt;
    const std::optional<GnssLearned> l = s.gnss.learn(s.config.name, current, *g);
    if (!l) return;
    const GnssHeadingCheck& was = l->in_force;
    const GnssHeadingCheck& would = l->learned;
    magcald::log::debug("GNSS check of {}: in force {:.2f}° rms (mean {:+.2f}°, worst {:.2f}°) over {} headings spread {:.0f}°; learned {:.2f}° rms",
                  s.config.name, was.rms_deg, was.mean_deg, was.max_deg, was.bins, was.spread_deg, would.rms_deg);
    const bool good = l->result.fitted && l->result.verdict != magcal::Verdict::rejected && would.rms_deg <= kGnssGoodRmsDeg;
    const bool worth = !s.record || (was.rms_deg >= kGnssWorthRmsDeg && would.rms_deg <= 0.5 * was.rms_deg);
    // The check of the calibration in force, said when it changes.
    const bool off = s.record && was.rms_deg >= kGnssWorthRmsDeg;
    if (off != s.gnss_off) {
        if (off)
            magcald::log::warn("heading of {} is {:.1f}° rms off the GNSS course (mean {:+.1f}°, worst {:.1f}°) on straight legs at {} headings",
                         s.config.name, was.rms_deg, was.mean_deg, was.max_deg, was.bins);
        else
            magcald::log::info("heading of {} agrees with the GNSS course again ({:.2f}° rms at {} headings)", s.config.name, was.rms_deg, was.bins);
        s.gnss_off = off;
    }
    if (!good || !worth) {
        s.gnss_suggested.reset();
        return;
    }
    if (config_.calibration.learn == "suggest") {
        if (!s.gnss_suggested)
            magcald::log::info("a calibration of {} learned from the GNSS course ({:.2f}° rms instead of {:.2f}° at {} headings) waits for "
                         "AcceptLearned", s.config.name, would.rms_deg, was.rms_deg, would.bins);
        s.gnss_suggested = l->result;
        s.gnss_yaw_deg = l->yaw_deg;
    } else if (config_.calibration.learn == "apply") {
        if (field_disturbed_) return;
        s.gnss_suggested = l->result;
        s.gnss_yaw_deg = l->yaw_deg;
        if (Status st = store_gnss({&s}); !st) magcald::log::error("{}", st.error().message);
    }
}

// The GNSS-learned calibrations of `list` stored in one transaction (origin "gnss", mode heading) and put
// in force; their learners keep their holds (raw samples: still true under the new calibration).
Status Service::Impl::store_gnss(const std::vector<Sensor*>& list) {
    std::vector<std::pair<std::string, CalibrationRecord>> records;
    for (Sensor* s : list) {
        CalibrationRecord rec = make_record(*s, *s->gnss_suggested, false);
        rec.provenance.origin = "gnss";
        // The heading's constant offset as a yaw alignment on top of the one in force.
        if (std::abs(s->gnss_yaw_deg) >= 0.05) {
            Alignment a;
            a.rotation = Eigen::AngleAxisd(s->gnss_yaw_deg * std::numbers::pi / 180.0, Vec3::UnitZ()).toRotationMatrix() * s->alignment();
            a.angle_deg = Eigen::AngleAxisd(a.rotation).angle() * 180.0 / std::numbers::pi;
            a.applied = true;
            rec.alignment = a;
        }
        records.emplace_back(s->config.name, std::move(rec));
    }
    if (Status st = store_->save_all(records); !st)
        return fail(Errc::storage_failed, fmt::format("the calibration(s) learned from the GNSS course could not be stored and are not "
                                                      "in force: {}", st.error().message));
    for (std::size_t k = 0; k < list.size(); ++k) {
        Sensor& s = *list[k];
        const magcal::Calibration& c = records[k].second.calibration;
        magcald::log::info("calibration of {} learned from the GNSS course: bias [{:.2f}, {:.2f}, {:.2f}] µT ({}), yaw alignment {:+.2f}°",
                     s.config.name, c.bias_uT.x(), c.bias_uT.y(), c.bias_uT.z(), fmt::join(s.gnss_suggested->determined, ", "), s.gnss_yaw_deg);
        s.record = records[k].second;
        s.storage_problem.clear();
        s.gnss_suggested.reset();
        s.gnss_off = false;
        changed_.insert(s.config.name);
    }
    rebuild_estimator();
    return {};
}

// AcceptLearned for what the GNSS course taught (learn = "suggest"): when every named sensor (none named:
// any sensor) has a GNSS suggestion and no bias learned in use, those are stored; else nullopt (the in-use
// path decides).
std::optional<Status> Service::Impl::accept_gnss(const std::vector<std::string>& names) {
    if (config_.calibration.learn == "off") return std::nullopt;
    std::vector<Sensor*> list;
    if (names.empty()) {
        for (Sensor& s : sensors_)
            if (s.gnss_suggested && !s.learned_bias.allFinite()) list.push_back(&s);
    } else {
        for (const std::string& n : names) {
            Sensor* s = find(n);
            if (!s || !s->gnss_suggested || s->learned_bias.allFinite()) return std::nullopt;
            list.push_back(s);
        }
    }
    if (list.empty()) return std::nullopt;
    return store_gnss(list);
}

// ---- Service: thin forwarding ----
Service::Service(Config config, ServiceOptions options) : impl_(std::make_unique<Impl>(std::move(config), std::move(options))) {}
Service::~Service() = default;
std::vector<std::string> Service::start() { return impl_->start(); }
void Service::stop() { impl_->stop(); }
Status Service::start_calibration(const std::vector<std::string>& names) { return impl_->start_calibration(names); }
Status Service::start_calibration(const std::vector<std::string>& names, const CalibrationRequest& request) {
    return impl_->start_calibration(names, request);
}
Status Service::next_heading(double heading_deg) { return impl_->next_heading(heading_deg); }
Status Service::cancel_calibration() { return impl_->cancel_calibration(); }
Status Service::accept_calibration(const std::vector<std::string>& names, bool force) { return impl_->accept_calibration(names, force); }
Status Service::import_calibration(const std::string& name, const magcal::Calibration& c, const std::string& source, bool force) {
    return impl_->import_calibration(name, c, source, force);
}
Status Service::reset_calibration(const std::string& name) { return impl_->reset_calibration(name); }
Status Service::rollback_calibration(const std::string& name, std::int64_t n) { return impl_->rollback_calibration(name, n); }
Status Service::accept_learned(const std::vector<std::string>& names) { return impl_->accept_learned(names); }
Status Service::set_attitude(const Vec3& g) { return impl_->set_attitude(g); }
// The reference's time is the injected clock's (CLOCK_MONOTONIC, the clock of the samples' stamps).
Status Service::set_course_reference(double track_deg, double speed_mps, double sigma_deg) {
    if (Status st = course_.set(track_deg, speed_mps, sigma_deg, impl_->options_.clock->monotonic_ns()); !st) return st;
    impl_->add_course_reference(*course_.latest());
    return {};
}
std::optional<CourseReference> Service::course_reference() const { return course_.latest(); }
Status Service::set_load(double load_a) { return impl_->set_load(load_a); }
double Service::load_a() const { return impl_->load_a(); }
Status Service::claim_stream(const std::string& c) { return impl_->claim_stream(c); }
Status Service::release_stream(const std::string& c) { return impl_->release_stream(c); }
void Service::release_client(const std::string& c) { impl_->release_client(c); }
bool Service::streaming() const { return impl_->streaming(); }
Status Service::reload(Config c) { return impl_->reload(std::move(c)); }
int Service::wake_fd() const { return impl_->queue_.fd(); }
ProcessResult Service::process() {
    ProcessResult r;
    impl_->process(r);
    return r;
}
void Service::process(ProcessResult& result) { impl_->process(result); }
const std::string& Service::sensor_name(std::uint32_t id) const { return impl_->sensor_name(id); }
bool Service::holds_stream(const std::string& c) const { return impl_->holds_stream(c); }
unsigned Service::stream_clients() const { return impl_->stream_clients(); }
const Config& Service::config() const { return impl_->config_; }
std::vector<std::string> Service::sensor_names() const {
    std::vector<std::string> out;
    for (const auto& s : impl_->sensors_) out.push_back(s.config.name);
    return out;
}
bool Service::has_sensor(const std::string& n) const { return impl_->find(n) != nullptr; }
std::optional<SensorView> Service::sensor(const std::string& n) const {
    const auto* s = impl_->find(n);
    if (!s) return std::nullopt;
    return impl_->view(*s);
}
std::vector<SensorView> Service::sensors() const {
    std::vector<SensorView> out;
    for (const auto& s : impl_->sensors_) out.push_back(impl_->view(s));
    return out;
}
ManagerView Service::manager() const { return impl_->manager(); }
std::vector<SweepReport> Service::sweep_report() const { return impl_->sweep_report(); }
magcal::Result<SweepSamples> Service::sweep_samples(const std::string& name) const {
    if (!impl_->find(name)) return command_error(Errc::unknown_sensor, fmt::format("there is no sensor named \"{}\"", name));
    return impl_->calibration().samples(name);
}
magcal::Result<std::string> Service::calibration_file_json(const std::string& name) const {
    if (!impl_->find(name)) return command_error(Errc::unknown_sensor, fmt::format("there is no sensor named \"{}\"", name));
    auto f = impl_->store_->load(name);
    if (!f) return command_error(Errc::storage_failed, f.error().message);
    return serialize_calibration_file(*f);
}
std::string Service::status_summary() const { return impl_->summary(); }
bool Service::sensors_probed() const { return impl_->sensors_probed(); }

}  // namespace magcald
