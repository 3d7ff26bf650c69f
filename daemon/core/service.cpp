// magcald::Service: sensor runtime state, commands, the sweep, storage and headings, driven from the
// loop thread; acquisition threads only push into the SampleQueue.
#include "service.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "acquisition.hpp"
#include "calibration_session.hpp"
#include "geo/decimal_year.hpp"
#include "geo/magnetic_field.hpp"
#include "heading/array_heading.hpp"
#include "heading/heading.hpp"
#include "limits.hpp"
#include "sample_queue.hpp"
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

// The deviation card as the D-Bus properties and the store carry it: (heading, deviation) for every 15°
// bin with data and Smith's A–E, after calibration (known only against reference headings: mode heading)
// and before (for mode level predicted by the fitted model). Empty when unknown.
void fill_deviation(const magcal::DeviationTable& t, DeviationCard& c) {
    c = DeviationCard{};
    for (int i = 0; i < magcal::kDeviationBins; ++i) {
        const double h = t.heading_deg[std::size_t(i)];
        if (std::isfinite(t.after_deg[std::size_t(i)])) c.after.emplace_back(h, t.after_deg[std::size_t(i)]);
        if (std::isfinite(t.before_deg[std::size_t(i)])) c.before.emplace_back(h, t.before_deg[std::size_t(i)]);
    }
    if (t.after_coefficients.valid()) c.after_coefficients.assign(t.after_coefficients.abcde.begin(), t.after_coefficients.abcde.end());
    if (t.before_coefficients.valid())
        c.before_coefficients.assign(t.before_coefficients.abcde.begin(), t.before_coefficients.abcde.end());
}

std::string iso_utc(std::chrono::system_clock::time_point t) {
    std::time_t tt = std::chrono::system_clock::to_time_t(t);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

double decimal_year_of(std::chrono::system_clock::time_point t) {
    std::time_t tt = std::chrono::system_clock::to_time_t(t);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    return magcal::geo::decimal_year(tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday);
}

SensorIdentity identity_of(const SensorConfig& c) {
    SensorIdentity id;
    id.name = c.name;
    id.device = c.device;
    id.chip = c.chip;
    id.mux_address = c.mux ? c.mux->address : -1;
    id.mux_channel = c.mux ? c.mux->channel : -1;
    id.address = c.address;
    id.gain = c.gain;
    return id;
}

bool same_identity(const SensorIdentity& a, const SensorIdentity& b) {
    return a.device == b.device && a.mux_address == b.mux_address && a.mux_channel == b.mux_channel && a.address == b.address &&
           a.chip == b.chip && a.gain == b.gain;
}

std::string describe(const SensorIdentity& id) {
    std::string out = fmt::format("{} {}", id.chip, id.device);
    if (id.mux_address >= 0) out += fmt::format(" mux {:#04x} ch {}", id.mux_address, id.mux_channel);
    return out + fmt::format(" addr {:#04x} gain {}", id.address, id.gain);
}

// The stored calibration belongs to the chip at that bus position, with that gain.
std::string identity_mismatch(const SensorIdentity& stored, const SensorConfig& c) {
    const SensorIdentity now = identity_of(c);
    if (stored.device != now.device || stored.mux_address != now.mux_address || stored.mux_channel != now.mux_channel ||
        stored.address != now.address || stored.chip != now.chip || stored.gain != now.gain)
        return fmt::format("the stored calibration was made for {} {} mux {} ch {} addr {:#04x} gain {}, the config now says {}; "
                           "it is not used: recalibrate, or restore the old config",
                           stored.chip, stored.device, stored.mux_address, stored.mux_channel, stored.address, stored.gain,
                           c.location() + " gain " + std::to_string(c.gain));
    return {};
}

struct Field {
    double norm_uT = kNaN;
    double declination_deg = kNaN;
    double inclination_deg = kNaN;
    double horizontal_uT = kNaN;
    std::string source;   // given | model | "" (estimate)
    std::string warning;
    bool valid = false;
};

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
        std::int64_t last_ns = 0;
        SensorState reported = SensorState::uncalibrated;
        double reported_coverage = -1;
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
            spdlog::error("{}", s.error().message);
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
        if (Status st = check_request(req); !st) return st;
        if (session_ && session_->state() == SweepState::collecting)
            return Status::fail(errc::already_running, fmt::format("a calibration sweep is already running ({:.0f}% done); cancel it first",
                                                                   100 * session_->progress()));
        std::vector<const Sensor*> chosen;
        if (names.empty()) {
            for (const Sensor& s : sensors_)
                if (s.config.enabled) chosen.push_back(&s);
            if (chosen.empty()) return Status::fail(errc::invalid_argument, "no sensor is enabled in the configuration");
        } else {
            for (const std::string& n : names) {
                const Sensor* s = find(n);
                if (!s) return unknown(n);
                if (!s->config.enabled)
                    return Status::fail(errc::not_allowed, fmt::format("sensor {} is disabled in {}; enable it to calibrate it", n, s->config.source));
                if (std::find(chosen.begin(), chosen.end(), s) == chosen.end()) chosen.push_back(s);
            }
        }
        std::vector<SweepSensor> list;
        for (const Sensor* s : chosen) {
            // The configured mounting only: the sweep re-estimates the alignment on top of it from scratch
            // (the new calibration's symmetric root brings its own small rotation).
            list.push_back(sweep_sensor(*s));
            set_chip_limits(list.back(), s->config);
        }
        SweepOptions opt;
        opt.thresholds = config_.calibration;
        apply_request(req, opt);
        opt.field_norm_uT = std::isfinite(field_.norm_uT) ? field_.norm_uT : 0.0;
        opt.field_norm_source = field_.source.empty() ? "given" : field_.source;
        session_ = std::make_unique<CalibrationSession>(std::move(list), opt, options_.clock->monotonic_ns());
        session_->set_gravity(gravity_);
        accepted_.clear();
        swept_identity_.clear();
        for (const Sensor* s : chosen) swept_identity_[s->config.name] = identity_of(s->config);
        std::vector<std::string> n;
        for (const Sensor* s : chosen) n.push_back(s->config.name);
        spdlog::info("calibration sweep started for {} sensor(s): {}", n.size(), fmt::join(n, ", "));
        manager_changed_ = true;
        update_active();
        return {};
    }

    // ---- modes level and heading ----
    Status check_request(const CalibrationRequest& req) const {
        if (req.mode != "sphere" && req.mode != "level" && req.mode != "heading")
            return Status::fail(errc::invalid_argument, fmt::format("unknown calibration mode '{}' (sphere, level or heading)", req.mode));
        if (req.heading_deg && (req.mode != "heading" || !std::isfinite(*req.heading_deg)))
            return Status::fail(errc::invalid_argument, "heading_deg is a finite number of degrees and belongs to mode heading");
        if (req.timeout_s && !(*req.timeout_s > 0))
            return Status::fail(errc::invalid_argument, "timeout_s must be at least 1 second");
        if (req.mode == "heading" && !(std::isfinite(field_.norm_uT) && std::isfinite(field_.inclination_deg)))
            return Status::fail(errc::invalid_argument, "mode heading needs the model field: configure [location] so magcald knows "
                                                        "the field's direction");
        return {};
    }

    SweepSensor sweep_sensor(const Sensor& s) const {
        SweepSensor out{s.config.name, s.config.mounting, s.record ? s.record->calibration.bias_uT : Vec3::Zero()};
        if (s.record) {
            out.current = s.record->calibration;
            if (s.record->provenance.mode == "sphere") out.previous_sphere = s.record->calibration;
        }
        return out;
    }

    void apply_request(const CalibrationRequest& req, SweepOptions& opt) {
        opt.mode = req.mode;
        if (req.timeout_s) opt.thresholds.timeout_s = *req.timeout_s;
        opt.inclination_deg = field_.inclination_deg;
        opt.declination_deg = field_.declination_deg;
        pending_heading_ = req.heading_deg;
    }

    Status next_heading(double heading_deg) {
        if (!session_ || session_->state() != SweepState::collecting)
            return Status::fail(errc::not_running, "no calibration is collecting; start one in mode heading first");
        Status st = session_->next_heading(heading_deg);
        if (st) manager_changed_ = true;
        return st;
    }

    // AcceptCalibration ends a collecting heading calibration: the start option's heading (when NextHeading
    // has not recorded a hold yet) is recorded first, then the holds are fitted.
    Status finish_heading_mode() {
        if (pending_heading_ && session_->headings_done().empty())
            if (Status st = session_->next_heading(*pending_heading_); !st) return st;
        if (session_->headings_done().empty())
            return Status::fail(errc::not_allowed, "no heading hold was recorded; call NextHeading at each heading first");
        session_->finish();
        for (const SweepSensor& s : session_->sensors()) changed_.insert(s.name);
        manager_changed_ = true;
        update_active();
        return {};
    }

    std::optional<double> pending_heading_;

    Status cancel_calibration() {
        if (!session_ || (session_->state() != SweepState::collecting && session_->state() != SweepState::fitted))
            return Status::fail(errc::not_running, "no calibration sweep is running or waiting for acceptance");
        session_->cancel();
        spdlog::info("calibration sweep cancelled; the calibrations in force are unchanged");
        manager_changed_ = true;
        for (const SweepSensor& s : session_->sensors()) changed_.insert(s.name);
        update_active();
        return {};
    }

    Status accept_calibration(const std::vector<std::string>& names, bool force) {
        if (session_ && session_->state() == SweepState::collecting && session_->mode() == "heading")
            if (Status st = finish_heading_mode(); !st) return st;
        if (!session_ || (session_->state() != SweepState::fitted && session_->state() != SweepState::accepted)) {
            if (session_ && session_->state() == SweepState::collecting)
                return Status::fail(errc::not_running, "the sweep is still collecting; wait until it has finished (or cancel it)");
            return Status::fail(errc::not_running, "there is no finished calibration sweep to accept; start one first");
        }
        std::vector<std::string> wanted = names;
        if (wanted.empty()) {
            for (const SweepSensor& s : session_->sensors())
                if (!accepted_.count(s.name)) wanted.push_back(s.name);
            if (wanted.empty())
                return Status::fail(errc::not_running, "every result of the last sweep is already accepted and in force; "
                                                       "a result is accepted once (start a new sweep to recalibrate)");
        }
        std::vector<const SweepResult*> results;
        for (const std::string& n : wanted) {
            const Sensor* sensor = find(n);
            if (!sensor) return unknown(n);
            auto idx = session_->index_of(n);
            if (!idx) return Status::fail(errc::invalid_argument, fmt::format("sensor {} was not part of the last sweep", n));
            if (accepted_.count(n))
                return Status::fail(errc::not_running, fmt::format("the result of {} from the last sweep is already accepted and in force; "
                                                                   "a result is accepted once (nothing was changed)", n));
            const SweepResult& r = session_->results()[*idx];
            if (!r.fitted || r.verdict == "rejected")
                return Status::fail(errc::not_allowed, fmt::format("the result of {} is rejected ({}); it cannot be accepted: recalibrate",
                                                                   n, fmt::join(r.reasons, ", ")));
            if (r.verdict == "poor" && !force)
                return Status::fail(errc::not_allowed, fmt::format("the result of {} is poor ({}); accept it with force, or recalibrate",
                                                                   n, fmt::join(r.reasons, ", ")));
            // The result belongs to the chip, bus position and gain it was measured with.
            if (auto it = swept_identity_.find(n); it != swept_identity_.end() && !same_identity(it->second, identity_of(sensor->config)))
                return Status::fail(errc::not_allowed, fmt::format("the result of {} was measured as {}, but the configuration now says {}; "
                                                                   "it cannot be accepted: recalibrate, or restore the old configuration",
                                                                   n, describe(it->second), describe(identity_of(sensor->config))));
            if (std::find(results.begin(), results.end(), &r) == results.end()) results.push_back(&r);
        }
        // One store transaction: every file or none; apply in memory only what was stored.
        std::vector<std::pair<std::string, CalibrationRecord>> records;
        for (const SweepResult* r : results) {
            const Sensor& s = *find(r->name);
            records.emplace_back(s.config.name, make_record(s, *r, force && r->verdict == "poor"));
        }
        if (Status st = store_->save_all(records); !st) {
            std::vector<std::string> list;
            for (const auto& rec : records) list.push_back(rec.first);
            spdlog::error("accepting {} calibration(s) ({}) failed: {}", records.size(), fmt::join(list, ", "), st.error().message);
            return Status::fail(errc::storage_failed, fmt::format("none of the {} calibration(s) ({}) is stored or in force: {}", records.size(),
                                                                  fmt::join(list, ", "), st.error().message));
        }
        for (std::size_t k = 0; k < results.size(); ++k) {
            const SweepResult* r = results[k];
            Sensor& s = *find(r->name);
            s.record = records[k].second;
            s.storage_problem.clear();
            accepted_.insert(s.config.name);
            changed_.insert(s.config.name);
            spdlog::info("calibration of {} accepted ({}, σ̂ = {:.3f} µT, bias = [{:.2f}, {:.2f}, {:.2f}] µT)", s.config.name, r->verdict,
                         r->sigma_uT, r->calibration.bias_uT.x(), r->calibration.bias_uT.y(), r->calibration.bias_uT.z());
        }
        session_->mark_accepted();
        rebuild_estimator();
        manager_changed_ = true;
        return {};
    }

    Status import_calibration(const std::string& name, magcal::Calibration cal, const std::string& source, bool force) {
        Sensor* s = find(name);
        if (!s) return unknown(name);
        if (session_ && session_->state() == SweepState::collecting && session_->index_of(name))
            return Status::fail(errc::already_running, fmt::format("sensor {} is being calibrated by the running sweep; "
                                                                   "cancel it or wait for it to finish before importing", name));
        if (source.size() > limits::kSourceBytes)
            return Status::fail(errc::invalid_argument, fmt::format("the source of the calibration for {} is {} bytes; at most {} are accepted",
                                                                    name, source.size(), limits::kSourceBytes));
        const Mat3& c = cal.correction;
        if (!c.allFinite() || !cal.bias_uT.allFinite() || !std::isfinite(cal.field_norm_uT) || !std::isfinite(cal.sigma_uT))
            return Status::fail(errc::invalid_argument, fmt::format("the calibration for {} has a NaN or infinite number", name));
        // Physical ranges: refused whatever `force` says (force overrides a verdict, never a range).
        if (cal.field_norm_uT != 0 && !(cal.field_norm_uT >= limits::kFieldNormMinUT && cal.field_norm_uT <= limits::kFieldNormMaxUT))
            return Status::fail(errc::invalid_argument, fmt::format("the field norm {:g} µT of the calibration for {} is outside {:g}..{:g} µT "
                                                                    "(0 = magcald's); no magnetic field on Earth is that",
                                                                    cal.field_norm_uT, name, limits::kFieldNormMinUT, limits::kFieldNormMaxUT));
        if (cal.bias_uT.cwiseAbs().maxCoeff() > limits::kBiasMaxUT)
            return Status::fail(errc::invalid_argument, fmt::format("a bias component of the calibration for {} exceeds {:g} µT, far beyond "
                                                                    "any magnetometer's range", name, limits::kBiasMaxUT));
        if (c.cwiseAbs().maxCoeff() > 1e3)
            return Status::fail(errc::invalid_argument, fmt::format("the correction for {} has an element beyond ±1000; a correction "
                                                                    "scales by about 1", name));
        if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-6 * std::max(1.0, c.cwiseAbs().maxCoeff()) ||
            Eigen::LLT<Mat3>(c).info() != Eigen::Success)
            return Status::fail(errc::invalid_argument, fmt::format("the correction for {} is not a symmetric positive definite matrix "
                                                                    "(h = correction·(raw − bias), A⁻¹ row-major)", name));
        if (cal.sigma_uT < 0) return Status::fail(errc::invalid_argument, fmt::format("the σ̂ for {} is negative", name));
        if (cal.field_norm_uT > 0 && cal.sigma_uT > cal.field_norm_uT)
            return Status::fail(errc::invalid_argument, fmt::format("the σ̂ {:g} µT for {} is larger than the field it measures ({:g} µT)",
                                                                    cal.sigma_uT, name, cal.field_norm_uT));
        cal.correction = 0.5 * (c + c.transpose());
        const bool have_hm = std::isfinite(field_.norm_uT) && field_.norm_uT > 0;
        if (!(cal.field_norm_uT > 0)) {
            if (!have_hm)
                return Status::fail(errc::invalid_argument, fmt::format("the calibration for {} has no field norm and magcald has none "
                                                                        "configured; give field_norm_uT", name));
            cal.field_norm_uT = field_.norm_uT;
        }
        // Plausibility as for a fit (lib/fit/calibrator.hpp): fatal -> rejected, warning -> poor.
        std::vector<std::string> fatal, warning;
        Eigen::SelfAdjointEigenSolver<Mat3> es(cal.distortion());
        if (es.eigenvalues().minCoeff() < 0.5 || es.eigenvalues().maxCoeff() > 2.0)
            fatal.push_back(fmt::format("implausible_scale (eigenvalues of A {:.3f}..{:.3f}, outside [0.5, 2]: wrong units?)",
                                        es.eigenvalues().minCoeff(), es.eigenvalues().maxCoeff()));
        if (cal.bias_uT.norm() > 10.0 * cal.field_norm_uT)
            fatal.push_back(fmt::format("implausible_bias (‖b‖ = {:.1f} µT > 10·Hm)", cal.bias_uT.norm()));
        if (have_hm && std::abs(cal.field_norm_uT - field_.norm_uT) > 0.05 * field_.norm_uT)
            warning.push_back(fmt::format("field_norm_mismatch (the calibration's Hm {:.2f} µT, magcald's {:.2f} µT)", cal.field_norm_uT,
                                          field_.norm_uT));
        if (cal.sigma_uT > 0.05 * cal.field_norm_uT)
            warning.push_back(fmt::format("noise_too_high (σ̂ = {:.2f} µT > 5% of Hm)", cal.sigma_uT));
        if (!fatal.empty())
            return Status::fail(errc::not_allowed, fmt::format("the calibration for {} is rejected: {}; it is not applied", name,
                                                               fmt::join(fatal, "; ")));
        if (!warning.empty() && !force)
            return Status::fail(errc::not_allowed, fmt::format("the calibration for {} is poor: {}; import it with force, or recalibrate",
                                                               name, fmt::join(warning, "; ")));
        CalibrationRecord rec;
        rec.calibration = cal;
        Provenance& p = rec.provenance;
        stamp_time_and_place(p);
        p.field_norm_source = have_hm && std::abs(cal.field_norm_uT - field_.norm_uT) < 1e-9 ? (field_.source.empty() ? "given" : field_.source)
                                                                                              : "given";
        p.field_norm_uT = cal.field_norm_uT;
        p.declination_deg = std::isfinite(field_.declination_deg) ? field_.declination_deg : 0.0;
        p.verdict = warning.empty() ? "good" : "poor";
        for (const std::string& w : warning) p.reasons.push_back(w.substr(0, w.find(' ')));
        p.sigma_uT = cal.sigma_uT;
        p.forced = !warning.empty();
        p.software_version = options_.software_version;
        p.sensor = identity_of(s->config);
        p.origin = "import";
        p.import_source = escape_untrusted(source);   // stored and logged as one line of plain text
        if (s->record && s->record->alignment) rec.alignment = s->record->alignment;
        if (Status st = store_->save(name, rec); !st)
            return Status::fail(errc::storage_failed, fmt::format("the imported calibration of {} could not be stored and is not in force: {}",
                                                                  name, st.error().message));
        s->record = rec;
        s->storage_problem.clear();
        changed_.insert(name);
        rebuild_estimator();
        spdlog::info("calibration of {} imported{} ({}, bias = [{:.2f}, {:.2f}, {:.2f}] µT)", name,
                     source.empty() ? "" : " from \"" + p.import_source + "\"",
                     p.verdict, cal.bias_uT.x(), cal.bias_uT.y(), cal.bias_uT.z());
        return {};
    }

    Status reset_calibration(const std::string& name) {
        Sensor* s = find(name);
        if (!s) return unknown(name);
        if (Status st = store_->reset(name); !st) return Status::fail(errc::storage_failed, st.error().message);
        s->record.reset();
        s->storage_problem.clear();
        changed_.insert(name);
        rebuild_estimator();
        spdlog::info("calibration of {} reset (kept in its history)", name);
        return {};
    }

    Status rollback_calibration(const std::string& name, std::int64_t n) {
        Sensor* s = find(name);
        if (!s) return unknown(name);
        auto r = store_->rollback(name, n);
        if (!r) return Status::fail(r.error().code == "invalid_argument" ? errc::invalid_argument : errc::storage_failed, r.error().message);
        if (std::string why = identity_mismatch(r->provenance.sensor, s->config); !why.empty()) {
            s->record.reset();
            s->storage_problem = why;
        } else {
            s->record = *r;
            s->storage_problem.clear();
        }
        changed_.insert(name);
        rebuild_estimator();
        return {};
    }

    Status set_attitude(const Vec3& g) {
        if (!g.allFinite()) return Status::fail(errc::invalid_argument, "the gravity vector must be three finite numbers");
        const bool clear = (g.array() == 0.0).all();   // exactly zero: Eigen's isZero() would take 5e-324 for it
        if (!clear) {
            // The norm in the caller's units; overflow (inf) and underflow (0 or denormal) are not readings.
            const double norm = g.norm();
            if (!std::isfinite(norm) || !(norm >= limits::kGravityNormMin && norm <= limits::kGravityNormMax))
                return Status::fail(errc::invalid_argument,
                                    fmt::format("the gravity vector's norm is {:g}; an accelerometer reading of gravity has a norm from {:g} "
                                                "to {:g} (g, m/s², mg or counts); (0,0,0) clears it",
                                                norm, limits::kGravityNormMin, limits::kGravityNormMax));
        }
        if (clear) gravity_.reset();
        else gravity_ = g;
        if (session_) session_->set_gravity(gravity_);
        manager_changed_ = true;
        return {};
    }

    Status claim_stream(const std::string& client) {
        if (client.empty()) return Status::fail(errc::invalid_argument, "a client id is required");
        ++claims_[client];
        update_active();
        return {};
    }
    Status release_stream(const std::string& client) {
        auto it = claims_.find(client);
        if (it == claims_.end()) return Status::fail(errc::not_running, fmt::format("{} holds no stream claim", client));
        if (--it->second <= 0) claims_.erase(it);
        update_active();
        return {};
    }
    void release_client(const std::string& client) {
        claims_.erase(client);
        update_active();
    }

    Status reload(Config next) {
        ConfigDiff d = diff(config_, next);
        if (d.bus_changed) spdlog::warn("dbus.bus changed from {} to {}: this needs a restart of magcald, not applied", config_.dbus.bus, next.dbus.bus);
        next.dbus.bus = config_.dbus.bus;
        if (session_ && session_->state() == SweepState::collecting) {
            for (const SweepSensor& s : session_->sensors()) {
                bool touched = std::find(d.changed.begin(), d.changed.end(), s.name) != d.changed.end() ||
                               std::find(d.removed.begin(), d.removed.end(), s.name) != d.removed.end();
                if (touched)
                    return Status::fail(errc::invalid_argument, fmt::format("sensor {} is being calibrated and its configuration changed",
                                                                            s.name));
            }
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
        spdlog::info("configuration reloaded: {} added, {} removed, {} changed{}", d.added.size(), d.removed.size(), d.changed.size(),
                     d.globals_changed ? ", global settings changed" : "");
        for (const std::string& p : problems) spdlog::warn("{}", p);
        return {};
    }

    // ---- loop ----
    ProcessResult process() {
        ProcessResult out;
        events_.clear();
        queue_.drain(events_);
        const bool stream = !claims_.empty();
        // One acquisition cycle = the events with one cycle stamp (the workers read a bus's sensors together).
        std::size_t i = 0;
        while (i < events_.size()) {
            if (events_[i].kind == AcqEventKind::watermark) {
                note_watermark(events_[i++]);
                continue;
            }
            std::size_t j = i;
            const std::int64_t t = events_[i].t_ns;
            bool any_sample = false;
            for (; j < events_.size() && (events_[j].t_ns == t || events_[j].kind == AcqEventKind::watermark); ++j) {
                if (events_[j].kind == AcqEventKind::watermark) note_watermark(events_[j]);
                else any_sample |= handle(events_[j], out);
            }
            if (any_sample) {
                estimate_heading();
                if (stream) out.batches.push_back(make_batch(t, i, j));
            }
            i = j;
        }
        if (session_) {
            const SweepState before = session_->state();
            if (session_->tick(options_.clock->monotonic_ns())) on_sweep_end(before, out);
            if (session_->state() == SweepState::collecting) {
                for (const SweepSensorProgress& p : session_->sensor_progress()) {
                    Sensor* s = find(p.name);
                    if (s && std::abs(p.coverage - s->reported_coverage) >= 0.01) {
                        s->reported_coverage = p.coverage;
                        changed_.insert(p.name);
                        manager_changed_ = true;
                    }
                }
            }
        }
        for (Sensor& s : sensors_) {
            SensorState st = state_of(s);
            if (st != s.reported) {
                s.reported = st;
                changed_.insert(s.config.name);
            }
        }
        out.complete_before_ns = complete_before();
        out.changed_sensors.insert(changed_.begin(), changed_.end());
        changed_.clear();
        out.manager_changed = manager_changed_ || out.manager_changed;
        manager_changed_ = false;
        return out;
    }

    bool streaming() const { return !claims_.empty(); }
    const CalibrationSession* session() const { return session_.get(); }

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
        v.last_sample_ns = s.last_ns;
        v.calibrated = s.record.has_value();
        if (s.record) {
            v.bias_uT = s.record->calibration.bias_uT;
            v.correction = s.record->calibration.correction;
            v.sigma_uT = s.record->calibration.sigma_uT;
            v.coverage = s.record->provenance.coverage;
            v.verdict = s.record->provenance.verdict;
            v.reasons = s.record->provenance.reasons;
            const auto now_s = std::chrono::duration_cast<std::chrono::seconds>(options_.clock->wall().time_since_epoch()).count();
            v.calibration_age_s = static_cast<double>(now_s - s.record->provenance.time_unix_s);
            v.alignment_deg = s.record->alignment ? s.record->alignment->angle_deg : kNaN;
            v.calibration_mode = s.record->provenance.mode;
            v.determined = s.record->provenance.determined;
            v.deviation = s.record->provenance.deviation;
        } else {
            v.sigma_uT = kNaN;
            v.calibration_age_s = kNaN;
            v.alignment_deg = kNaN;
        }
        // A sweep that includes this sensor shows its live or final numbers until the next one.
        if (session_) {
            if (auto idx = session_->index_of(s.config.name)) {
                if (session_->state() == SweepState::collecting) {
                    auto p = session_->sensor_progress()[*idx];
                    v.coverage = p.coverage;
                    v.missing_regions = p.missing_regions;
                } else if (session_->state() != SweepState::cancelled && *idx < session_->results().size() &&
                           !accepted_.count(s.config.name)) {
                    const SweepResult& r = session_->results()[*idx];
                    v.verdict = r.verdict;
                    v.reasons = r.reasons;
                    v.coverage = r.coverage;
                    v.calibration_mode = r.mode;
                    v.determined = r.determined;
                    v.deviation = DeviationCard{};
                    if (r.deviation) fill_deviation(*r.deviation, v.deviation);
                }
            }
        }
        if (s.faulted) v.fault = s.fault;
        else if (!s.storage_problem.empty()) v.fault = s.storage_problem;
        if (acquisition_)
            if (auto h = acquisition_->health(s.id)) {
                v.counters = s.counted_before;
                v.counters += h->counters;
                v.realtime = h->realtime;
                if (s.faulted && !h->last_error.empty()) v.fault = h->last_error;
            }
        return v;
    }

    ManagerView manager() const {
        ManagerView m;
        if (session_) {
            m.calibration_state = to_string(session_->state());
            m.calibration_failure = session_->message();
            m.calibration_progress = session_->progress();
            for (const SweepSensor& s : session_->sensors()) m.calibration_sensors.push_back(s.name);
            m.calibration_mode = session_->mode();
            m.calibration_heading_done = session_->headings_done();
        }
        m.field_norm_uT = field_.norm_uT;
        m.declination_deg = field_.declination_deg;
        m.inclination_deg = field_.inclination_deg;
        m.field_warning = field_.warning;
        const bool fresh = last_heading_ns_ > 0 && options_.clock->monotonic_ns() - last_heading_ns_ < 1'000'000'000;
        m.heading_deg = fresh && heading_.valid ? heading_.magnetic_deg : kNaN;
        m.true_heading_deg = fresh && heading_.valid && std::isfinite(field_.declination_deg)
                                 ? magcal::true_heading(heading_.magnetic_deg, field_.declination_deg)
                                 : kNaN;
        m.heading_accuracy_deg = fresh && heading_.valid ? heading_.sigma_deg : kNaN;
        m.gravity_platform = gravity_;
        for (const Sensor& s : sensors_) m.sensors.push_back(s.config.name);
        m.dropped_events = queue_.dropped();
        return m;
    }

    std::vector<SweepReport> sweep_report() const {
        std::vector<SweepReport> out;
        if (!session_) return out;
        for (const SweepResult& r : session_->results()) {
            SweepReport rep;
            rep.name = r.name;
            rep.verdict = r.verdict;
            rep.reasons = r.reasons;
            rep.explanations = r.explanations;
            rep.explanations.insert(rep.explanations.end(), r.alignment_warnings.begin(), r.alignment_warnings.end());
            rep.bias_uT = r.calibration.bias_uT;
            rep.correction = r.calibration.correction;
            rep.sigma_uT = r.sigma_uT;
            rep.residual_rms_uT = r.residual_rms_uT;
            rep.coverage = r.coverage;
            rep.samples = r.samples;
            rep.used_samples = r.used_samples;
            rep.alignment_deg = r.alignment ? r.alignment->angle_deg : kNaN;
            rep.accepted = accepted_.count(r.name) > 0;
            out.push_back(std::move(rep));
        }
        return out;
    }

    std::string summary() const {
        std::map<std::string, int> by;
        for (const Sensor& s : sensors_) ++by[to_string(state_of(s))];
        std::string out = fmt::format("{} sensors:", sensors_.size());
        bool first = true;
        for (auto& [k, n] : by) {
            out += fmt::format("{} {} {}", first ? "" : ",", n, k);
            first = false;
        }
        if (session_ && session_->state() == SweepState::collecting) out += fmt::format("; calibrating {:.0f}%", 100 * session_->progress());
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
    static Status unknown(const std::string& n) {
        const std::string shown = n.size() > limits::kSensorNameBytes ? n.substr(0, limits::kSensorNameBytes) + "..." : n;
        return Status::fail(errc::unknown_sensor, fmt::format("there is no sensor named \"{}\"; see the Sensors property for the names",
                                                              escape_untrusted(shown)));
    }

    std::int64_t stale_after_ns(const Sensor& s) const {
        return std::max<std::int64_t>(1'000'000'000, static_cast<std::int64_t>(3e9 / s.config.rate_hz));
    }

    void add_sensor(const SensorConfig& c) {
        Sensor s;
        s.id = next_id_++;
        s.config = c;
        sensors_.push_back(std::move(s));
    }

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
            spdlog::warn("{}: {}", s.config.name, why);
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
        const bool active = !claims_.empty() || (session_ && session_->state() == SweepState::collecting);
        if (acquisition_) acquisition_->set_active(active);
    }

    SensorState state_of(const Sensor& s) const {
        if (!s.config.enabled) return SensorState::disabled;
        if (s.faulted) return SensorState::faulted;
        if (session_ && session_->state() == SweepState::collecting && session_->index_of(s.config.name)) return SensorState::calibrating;
        if (!s.record) return SensorState::uncalibrated;
        return SensorState::ok;
    }

    void resolve_field() {
        field_ = Field{};
        if (config_.location) {
            std::string dir = options_.magnetic_model_dir ? options_.magnetic_model_dir->string() : config_.magnetic_model.path;
            auto model = magcal::geo::GeomagneticModel::load(config_.magnetic_model.name, dir);
            if (!model) {
                field_.warning = fmt::format("magnetic model {} could not be loaded: {}", config_.magnetic_model.name, model.error().message);
                spdlog::error("{}", field_.warning);
            } else {
                const LocationConfig& l = *config_.location;
                auto f = model->field(l.lat_deg, l.lon_deg, l.alt_m, decimal_year_of(options_.clock->wall()));
                if (!f) {
                    field_.warning = f.error().message;
                } else {
                    field_.norm_uT = f->total_uT();
                    field_.declination_deg = f->declination_deg;
                    field_.inclination_deg = f->inclination_deg;
                    field_.horizontal_uT = f->horizontal_nT * 1e-3;
                    field_.valid = f->valid;
                    field_.warning = f->warning;
                    field_.source = "model";
                    if (!f->valid) spdlog::warn("geomagnetic model: {}", f->warning);
                }
            }
        }
        if (config_.field_norm_uT) {
            field_.norm_uT = *config_.field_norm_uT;
            field_.source = "given";
        }
    }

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
        magcal::FieldReference ref;
        ref.total_uT = std::isfinite(field_.norm_uT) ? field_.norm_uT : 0.0;
        ref.horizontal_uT = std::isfinite(field_.horizontal_uT) ? field_.horizontal_uT : 0.0;
        ref.inclination_deg = std::isfinite(field_.inclination_deg) ? field_.inclination_deg : 0.0;
        ref.declination_deg = std::isfinite(field_.declination_deg) ? field_.declination_deg : 0.0;
        ref.valid = field_.valid;
        estimator_ = std::make_unique<magcal::ArrayHeadingEstimator>(std::move(list), ref);
        readings_.assign(sensors_.size(), magcal::SensorReading{Vec3::Zero(), false});
    }

    void note_watermark(const AcqEvent& e) {
        for (auto& [bus, t] : watermarks_)
            if (bus == e.sensor_id) {
                t = e.t_ns;
                return;
            }
        watermarks_.emplace_back(e.sensor_id, e.t_ns);
    }

    // The earliest watermark of the running bus workers (a worker not heard from yet holds everything).
    std::int64_t complete_before() {
        if (!acquisition_) return std::numeric_limits<std::int64_t>::max();
        acquisition_->bus_ids(live_buses_);
        std::erase_if(watermarks_, [&](const auto& w) { return std::find(live_buses_.begin(), live_buses_.end(), w.first) == live_buses_.end(); });
        std::int64_t before = std::numeric_limits<std::int64_t>::max();
        for (std::uint32_t bus : live_buses_) {
            auto w = std::find_if(watermarks_.begin(), watermarks_.end(), [&](const auto& x) { return x.first == bus; });
            before = std::min(before, w == watermarks_.end() ? std::int64_t{0} : w->second);
        }
        return before;
    }

    // Returns true for a usable sample.
    bool handle(const AcqEvent& e, ProcessResult& out) {
        Sensor* s = nullptr;
        std::size_t index = 0;
        for (std::size_t k = 0; k < sensors_.size(); ++k)
            if (sensors_[k].id == e.sensor_id) s = &sensors_[k], index = k;
        if (!s) return false;   // a sensor removed by a reload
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
        const magcal::Calibration cal = s->record ? s->record->calibration : magcal::Calibration::identity();
        s->field_platform = s->to_platform() * cal.apply(e.raw_uT);
        if (index < readings_.size()) readings_[index] = magcal::SensorReading{cal.apply(e.raw_uT), s->record.has_value()};
        if (session_ && session_->state() == SweepState::collecting)
            if (auto idx = session_->index_of(s->config.name)) session_->add(*idx, e.t_ns, e.raw_uT);
        (void)out;
        return true;
    }

    void estimate_heading() {
        const std::int64_t now = options_.clock->monotonic_ns();
        // Readings older than their staleness limit do not vote.
        for (std::size_t k = 0; k < sensors_.size() && k < readings_.size(); ++k) {
            const Sensor& s = sensors_[k];
            if (s.faulted || !s.record || now - s.last_ns > stale_after_ns(s)) readings_[k].healthy = false;
        }
        const Vec3* g = gravity_ ? &*gravity_ : nullptr;
        estimator_->estimate(readings_, g, heading_);
        last_heading_ns_ = now;
        for (std::size_t k = 0; k < sensors_.size() && k < heading_.sensors.size(); ++k) {
            Sensor& s = sensors_[k];
            const magcal::SensorHeadingResult& r = heading_.sensors[k];
            if (!s.record) {
                s.heading_deg = kNaN;
                s.disturbed = false;
                continue;
            }
            s.heading_deg = r.heading_deg;
            s.disturbed = r.disturbance.flags != magcal::kDisturbNone;
        }
    }

    SampleBatch make_batch(std::int64_t t, std::size_t from, std::size_t to) const {
        SampleBatch b;
        b.t_ns = t;
        for (std::size_t k = from; k < to; ++k) {
            const AcqEvent& e = events_[k];
            if (e.kind != AcqEventKind::sample) continue;
            for (const Sensor& s : sensors_)
                if (s.id == e.sensor_id) {
                    b.entries.push_back({s.config.name, s.field_platform, s.raw, s.heading_deg, s.record.has_value()});
                    break;
                }
        }
        b.array_heading_deg = heading_.valid ? heading_.magnetic_deg : kNaN;
        return b;
    }

    // When and where a calibration was made: shared by sweeps and imports.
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
        CalibrationRecord rec;
        rec.calibration = r.calibration;
        Provenance& p = rec.provenance;
        stamp_time_and_place(p);
        p.field_norm_source = r.field_norm_source;
        p.field_norm_uT = r.calibration.field_norm_uT;
        p.declination_deg = std::isfinite(field_.declination_deg) ? field_.declination_deg : 0.0;
        p.samples = r.samples;
        p.used_samples = r.used_samples;
        p.verdict = r.verdict;
        p.reasons = r.reasons;
        p.sigma_uT = r.sigma_uT;
        p.residual_rms_uT = std::isfinite(r.residual_rms_uT) ? r.residual_rms_uT : 0.0;
        p.coverage = std::isfinite(r.coverage) ? r.coverage : 0.0;
        p.conditioning = std::isfinite(r.conditioning) ? r.conditioning : 0.0;
        p.forced = forced;
        p.software_version = options_.software_version;
        p.sensor = identity_of(s.config);
        p.mode = r.mode;
        p.determined = r.determined;
        if (r.deviation) fill_deviation(*r.deviation, p.deviation);
        rec.alignment = r.alignment;
        rec.covariance = r.covariance;
        // A sweep of this sensor alone cannot align it to the array: the last alignment stays valid
        // (it is a property of the mounting and the chip, which did not change).
        if (!rec.alignment && s.record && s.record->alignment) rec.alignment = s.record->alignment;
        return rec;
    }

    void on_sweep_end(SweepState before, ProcessResult& out) {
        (void)before;
        out.calibration_finished = true;
        manager_changed_ = true;
        for (const SweepSensor& s : session_->sensors()) changed_.insert(s.name);
        if (session_->state() == SweepState::failed) {
            spdlog::warn("calibration sweep failed: {}", session_->failure_reason());
        } else {
            for (const SweepResult& r : session_->results())
                spdlog::info("sweep result {}: {} ({}) σ̂ = {:.3f} µT, {} samples, coverage {:.0f}%", r.name, r.verdict,
                             fmt::join(r.reasons, ", "), r.sigma_uT, r.used_samples, 100 * r.coverage);
            if (config_.calibration.auto_accept) {
                std::vector<std::string> good;
                for (const SweepResult& r : session_->results())
                    if (r.fitted && r.verdict == "good") good.push_back(r.name);
                if (!good.empty())
                    if (Status st = accept_calibration(good, false); !st) spdlog::error("auto-accept: {}", st.error().message);
            }
        }
        update_active();
    }

    std::unique_ptr<Acquisition> acquisition_;
    std::vector<std::pair<std::uint32_t, std::int64_t>> watermarks_;   // bus worker id -> its latest watermark
    std::vector<std::uint32_t> live_buses_;                            // scratch of complete_before()
    std::unique_ptr<CalibrationSession> session_;
    std::set<std::string> accepted_;
    std::map<std::string, SensorIdentity> swept_identity_;   // each swept sensor as configured when the sweep started
    std::map<std::string, int> claims_;
    std::optional<Vec3> gravity_;
    Field field_;
    std::unique_ptr<magcal::ArrayHeadingEstimator> estimator_;
    std::vector<magcal::SensorReading> readings_;
    magcal::ArrayHeading heading_;
    std::int64_t last_heading_ns_ = 0;
    std::vector<AcqEvent> events_;
    std::set<std::string> changed_;
    bool manager_changed_ = false;
    std::uint32_t next_id_ = 1;
};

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
Status Service::set_attitude(const Vec3& g) { return impl_->set_attitude(g); }
Status Service::claim_stream(const std::string& c) { return impl_->claim_stream(c); }
Status Service::release_stream(const std::string& c) { return impl_->release_stream(c); }
void Service::release_client(const std::string& c) { impl_->release_client(c); }
bool Service::streaming() const { return impl_->streaming(); }
Status Service::reload(Config c) { return impl_->reload(std::move(c)); }
int Service::wake_fd() const { return impl_->queue_.fd(); }
ProcessResult Service::process() { return impl_->process(); }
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
    if (!impl_->find(name)) return Error{errc::unknown_sensor, fmt::format("there is no sensor named \"{}\"", name)};
    const CalibrationSession* session = impl_->session();
    const auto idx = session ? session->index_of(name) : std::nullopt;
    if (!idx || *idx >= session->results().size())
        return Error{errc::not_running, fmt::format("no finished calibration sweep of this daemon run included {}; "
                                                    "run one (magcalctl calibrate {}) or report from a CSV", name, name)};
    const SweepResult& r = session->results()[*idx];
    SweepSamples out;
    out.t_s = r.sample_t_s;
    out.raw_uT = r.samples_uT;
    return out;
}
magcal::Result<std::string> Service::calibration_file_json(const std::string& name) const {
    if (!impl_->find(name)) return Error{errc::unknown_sensor, fmt::format("there is no sensor named \"{}\"", name)};
    auto f = impl_->store_->load(name);
    if (!f) return Error{errc::storage_failed, f.error().message};
    return serialize_calibration_file(*f);
}
std::string Service::status_summary() const { return impl_->summary(); }
bool Service::sensors_probed() const { return impl_->sensors_probed(); }

}  // namespace magcald
