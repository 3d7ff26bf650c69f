// The calibration controller: which command the sweep's state allows, the sweep's transitions and the
// acceptance rules of its results.
#include "calibration_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include "log/log.hpp"

#include "io/chips.hpp"
#include "limits.hpp"
#include "sweep_result.hpp"
#include "text_escape.hpp"

namespace magcald {

using magcal::Error;
using magcal::Status;

SensorIdentity identity_of(const SensorConfig& c) {
    SensorIdentity id;
    id.name = c.name;
    id.device = c.device;
    id.chip = c.chip;
    id.mux_address = c.mux ? c.mux->address : -1;
    id.mux_channel = c.mux ? c.mux->channel : -1;
    id.address = c.address;
    id.gain = c.gain;
    // The range sets a QMC5883L's scale as the gain sets an HMC58xx's: a calibration is made at one.
    if (const auto* chip = magcal::io::find_chip(c.chip); chip && !chip->ranges_gauss.empty()) id.range_gauss = c.range_gauss;
    return id;
}

bool same_identity(const SensorIdentity& a, const SensorIdentity& b) {
    return a.device == b.device && a.mux_address == b.mux_address && a.mux_channel == b.mux_channel && a.address == b.address &&
           a.chip == b.chip && a.gain == b.gain && a.range_gauss == b.range_gauss;
}

std::string describe(const SensorIdentity& id) {
    std::string out = fmt::format("{} {}", id.chip, id.device);
    if (id.mux_address >= 0) out += fmt::format(" mux {:#04x} ch {}", id.mux_address, id.mux_channel);
    out += fmt::format(" addr {:#04x}", id.address);
    return out + (id.range_gauss != 0 ? fmt::format(" range {} G", id.range_gauss) : fmt::format(" gain {}", id.gain));
}

Status unknown_sensor(const std::string& n) {
    const std::string shown = n.size() > limits::kSensorNameBytes ? n.substr(0, limits::kSensorNameBytes) + "..." : n;
    return fail(Errc::unknown_sensor, fmt::format("there is no sensor named \"{}\"; see the Sensors property for the names",
                                                          escape_untrusted(shown)));
}

// The sweep's state decides through its transition table (sweep_state.hpp); a refusal names what to do.
Status CalibrationController::allow(Command command, const std::string& sensor) const {
    const SweepState st = state();
    switch (command) {
        case Command::start:
            if (!next_state(st, SweepEvent::start))
                return fail(Errc::already_running, fmt::format("a calibration sweep is already running ({:.0f}% done); cancel it first",
                                                               100 * session_->progress()));
            return {};
        case Command::next_heading:
            if (!next_state(st, SweepEvent::record))
                return fail(Errc::not_running, "no calibration is collecting; start one in mode heading first");
            return {};
        case Command::cancel:
            if (!next_state(st, SweepEvent::cancel))
                return fail(Errc::not_running, "no calibration sweep is running or waiting for acceptance");
            return {};
        case Command::accept:
            if (next_state(st, SweepEvent::accept)) return {};
            if (st == SweepState::collecting)
                return fail(Errc::not_running, "the sweep is still collecting; wait until it has finished (or cancel it)");
            return fail(Errc::not_running, "there is no finished calibration sweep to accept; start one first");
        case Command::import_calibration:
            if (collecting(sensor))
                return fail(Errc::already_running, fmt::format("sensor {} is being calibrated by the running sweep; "
                                                               "cancel it or wait for it to finish before importing", sensor));
            return {};
        case Command::reconfigure:
            if (collecting(sensor))
                return fail(Errc::invalid_argument, fmt::format("sensor {} is being calibrated and its configuration changed", sensor));
            return {};
    }
    return {};
}

Status CalibrationController::check_request(const CalibrationRequest& req, const EarthField& field) {
    if (req.heading_deg && (req.mode != CalibrationMode::heading || !std::isfinite(*req.heading_deg)))
        return fail(Errc::invalid_argument, "heading_deg is a finite number of degrees and belongs to mode heading");
    if (req.timeout_s && !(*req.timeout_s >= limits::kCalibrationTimeoutMinS && *req.timeout_s <= limits::kCalibrationTimeoutMaxS))
        return fail(Errc::invalid_argument, "timeout_s must be from 1 to 86400 seconds (a day)");
    if (req.mode == CalibrationMode::heading && !(std::isfinite(field.norm_uT) && std::isfinite(field.inclination_deg)))
        return fail(Errc::invalid_argument, "mode heading needs the model field: configure [location] so magcald knows "
                                                    "the field's direction");
    return {};
}

SweepOptions CalibrationController::options_for(const CalibrationRequest& req, const CalibrationConfig& thresholds,
                                                const EarthField& field) {
    SweepOptions opt;
    opt.thresholds = thresholds;
    opt.mode = req.mode;
    if (req.timeout_s) opt.thresholds.timeout_s = *req.timeout_s;
    opt.inclination_deg = field.inclination_deg;
    opt.declination_deg = field.declination_deg;
    opt.field_norm_uT = std::isfinite(field.norm_uT) ? field.norm_uT : 0.0;
    opt.field_norm_source = field.source == FieldNormSource::model ? FieldNormSource::model : FieldNormSource::given;
    return opt;
}

void CalibrationController::start(std::vector<SweepSensor> sensors, SweepOptions options,
                                  std::map<std::string, SensorIdentity> identities, std::optional<double> held_heading_deg,
                                  const std::optional<magcal::Vec3>& gravity_platform, std::int64_t now_ns) {
    options.held_heading_deg = held_heading_deg;
    session_ = std::make_unique<Sweep>(std::move(sensors), std::move(options), now_ns);
    session_->set_gravity(gravity_platform);
    swept_identity_ = std::move(identities);
}

Status CalibrationController::next_heading(double heading_deg) {
    if (Status st = allow(Command::next_heading); !st) return st;
    return session_->next_heading(heading_deg);
}

magcal::Result<bool> CalibrationController::end_for_accept() {
    if (!collecting()) return false;
    if (Status st = session_->end_for_accept(); !st) return st.error();
    return !collecting();
}

Status CalibrationController::cancel() {
    if (Status st = allow(Command::cancel); !st) return st;
    session_->cancel();
    magcald::log::info("calibration sweep cancelled; the calibrations in force are unchanged");
    return {};
}

magcal::Result<std::vector<const SweepResult*>> CalibrationController::acceptable(
    const std::vector<std::string>& names, bool force, const std::function<const SensorConfig*(const std::string&)>& configured) const {
    if (Status st = allow(Command::accept); !st) return st.error();
    std::vector<std::string> wanted = names;
    if (wanted.empty()) {
        for (const SweepSensor& s : session_->sensors())
            if (!session_->accepted(s.name)) wanted.push_back(s.name);
        if (wanted.empty())
            return command_error(Errc::not_running, "every result of the last sweep is already accepted and in force; "
                                            "a result is accepted once (start a new sweep to recalibrate)");
    }
    std::vector<const SweepResult*> results;
    for (const std::string& n : wanted) {
        const SensorConfig* config = configured(n);
        if (!config) return unknown_sensor(n).error();
        auto idx = session_->index_of(n);
        if (!idx) return command_error(Errc::invalid_argument, fmt::format("sensor {} was not part of the last sweep", n));
        if (session_->accepted(n))
            return command_error(Errc::not_running, fmt::format("the result of {} from the last sweep is already accepted and in force; "
                                                        "a result is accepted once (nothing was changed)", n));
        const SweepResult& r = session_->results()[*idx];
        if (!r.fitted || r.verdict == magcal::Verdict::rejected)
            return command_error(Errc::not_allowed, fmt::format("the result of {} is rejected ({}); it cannot be accepted: recalibrate", n,
                                                        fmt::join(reason_names(r.reasons), ", ")));
        if (r.verdict == magcal::Verdict::poor && !force)
            return command_error(Errc::not_allowed, fmt::format("the result of {} is poor ({}); accept it with force, or recalibrate", n,
                                                        fmt::join(reason_names(r.reasons), ", ")));
        // The result belongs to the chip, bus position and gain it was measured with.
        if (auto it = swept_identity_.find(n); it != swept_identity_.end() && !same_identity(it->second, identity_of(*config)))
            return command_error(Errc::not_allowed, fmt::format("the result of {} was measured as {}, but the configuration now says {}; "
                                                        "it cannot be accepted: recalibrate, or restore the old configuration",
                                                        n, describe(it->second), describe(identity_of(*config))));
        if (std::find(results.begin(), results.end(), &r) == results.end()) results.push_back(&r);
    }
    return results;
}

void CalibrationController::mark_accepted(const std::vector<const SweepResult*>& results) {
    std::vector<std::string> names;
    for (const SweepResult* r : results) names.push_back(r->name);
    session_->mark_accepted(names);
}

void CalibrationController::add(const std::string& sensor, std::int64_t t_ns, const magcal::Vec3& raw_uT) {
    if (!collecting()) return;
    if (auto idx = session_->index_of(sensor)) session_->add(*idx, t_ns, raw_uT);
}

bool CalibrationController::tick(std::int64_t now_ns) { return session_ && session_->tick(now_ns); }

void CalibrationController::set_gravity(const std::optional<magcal::Vec3>& gravity_platform) {
    if (session_) session_->set_gravity(gravity_platform);
}

void CalibrationController::set_load(double load_a, std::int64_t t_ns) {
    if (collecting()) (void)session_->input(LoadInput{load_a, t_ns});
}

bool CalibrationController::collecting() const { return state() == SweepState::collecting; }

bool CalibrationController::collecting(const std::string& sensor) const {
    return collecting() && session_->index_of(sensor).has_value();
}

double CalibrationController::progress() const { return session_ ? session_->progress() : 0.0; }

std::vector<std::string> CalibrationController::swept_sensors() const {
    std::vector<std::string> out;
    if (session_)
        for (const SweepSensor& s : session_->sensors()) out.push_back(s.name);
    return out;
}

std::vector<SweepSensorProgress> CalibrationController::sensor_progress() const {
    return collecting() ? session_->sensor_progress() : std::vector<SweepSensorProgress>{};
}

std::optional<SweepSensorProgress> CalibrationController::progress_of(const std::string& sensor) const {
    if (!collecting()) return std::nullopt;
    auto idx = session_->index_of(sensor);
    if (!idx) return std::nullopt;
    return session_->sensor_progress()[*idx];
}

const SweepResult* CalibrationController::pending_result(const std::string& sensor) const {
    const SweepState st = state();
    if (!session_ || st == SweepState::collecting || st == SweepState::cancelled || session_->accepted(sensor)) return nullptr;
    auto idx = session_->index_of(sensor);
    if (!idx || *idx >= session_->results().size()) return nullptr;
    return &session_->results()[*idx];
}

const SweepResult* CalibrationController::finished_result(const std::string& sensor) const {
    if (!session_ || state() == SweepState::collecting) return nullptr;
    auto idx = session_->index_of(sensor);
    if (!idx || *idx >= session_->results().size()) return nullptr;
    return &session_->results()[*idx];
}

void CalibrationController::fill(ManagerView& m) const {
    if (!session_) return;
    m.calibration_state = session_->state();
    m.calibration_failure = session_->message();
    m.calibration_progress = session_->progress();
    m.calibration_sensors = swept_sensors();
    m.calibration_mode = session_->mode();
    m.calibration_heading_done = session_->headings_done();
}

std::vector<SweepReport> CalibrationController::report() const {
    std::vector<SweepReport> out;
    if (!session_) return out;
    for (const SweepResult& r : session_->results()) {
        SweepReport rep;
        rep.name = r.name;
        copy_fit_figures(r, rep);
        rep.explanations = r.explanations;
        rep.explanations.insert(rep.explanations.end(), r.alignment_warnings.begin(), r.alignment_warnings.end());
        rep.bias_uT = r.calibration.bias_uT;
        rep.correction = r.calibration.correction;
        rep.residual_rms_uT = r.residual_rms_uT;
        rep.coverage = r.coverage;
        rep.alignment_deg = r.alignment ? r.alignment->angle_deg : std::numeric_limits<double>::quiet_NaN();
        rep.accepted = session_->accepted(r.name);
        out.push_back(std::move(rep));
    }
    return out;
}

magcal::Result<SweepSamples> CalibrationController::samples(const std::string& name) const {
    const auto idx = session_ ? session_->index_of(name) : std::nullopt;
    if (!idx || *idx >= session_->results().size())
        return command_error(Errc::not_running, fmt::format("no finished calibration sweep of this daemon run included {}; "
                                                    "run one (magcalctl calibrate {}) or report from a CSV", name, name));
    const SweepResult& r = session_->results()[*idx];
    SweepSamples out;
    out.t_s = r.sample_t_s;
    out.raw_uT = r.samples_uT;
    return out;
}

}  // namespace magcald
