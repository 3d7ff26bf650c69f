#include "sensor_object.hpp"

#include <cmath>
#include <limits>
#include <optional>

#include "handler_guard.hpp"
#include "names.hpp"
#include "wire_names.hpp"

namespace magcald::dbus {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

sdbus::Struct<double, double, double> triple(const magcal::Vec3& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> flat(const magcal::Vec3& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> flat(const magcal::Mat3& m) {
    std::vector<double> out;
    out.reserve(9);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out.push_back(m(r, c));   // row-major
    return out;
}
double nan_unless_calibrated(const SensorView& v, double x) { return v.calibrated ? x : kNaN; }
// Verdict on D-Bus: "good", "poor", "rejected", or "" when there is none.
std::string verdict_name(const std::optional<magcal::Verdict>& v) { return v ? std::string(magcal::to_string(*v)) : std::string(); }

}  // namespace

SensorObject::SensorObject(sdbus::IConnection& connection, std::string name, Context& context)
    : AdaptorInterfaces(connection, sensor_path(name)), name_(std::move(name)), ctx_(context) {
    gone_.name = name_;
    gone_.state = SensorState::disabled;
    gone_.field_platform_uT = gone_.raw_sensor_uT = magcal::Vec3::Constant(kNaN);
    registerAdaptor();   // sdbus-c++ 1.x: last in the constructor
    tracker_.changed(snapshot());
}

SensorObject::~SensorObject() { unregisterAdaptor(); }   // 1.x: first in the destructor

const SensorView& SensorObject::view() {
    const SensorView* v = ctx_.sensor_view(name_);
    return v ? *v : gone_;
}

namespace {
std::string deviation_fp(const std::vector<std::pair<double, double>>& c, const std::vector<double>& k) {
    std::string s;
    for (const auto& [h, d] : c) {
        append_fp(s, h);
        append_fp(s, d);
    }
    s += ';';   // the card and the coefficients apart
    for (double x : k) append_fp(s, x);
    return s;
}
}  // namespace

ChangeTracker::Snapshot SensorObject::snapshot() { return properties(view(), ctx_.sweep_report(name_)); }

ChangeTracker::Snapshot SensorObject::properties(const SensorView& v, const SweepReport* r) {
    std::string pending = r ? (verdict_name(r->verdict) + fp(r->bias_uT) + fp(r->accepted) + fp(r->sigma_uT)) : "";
    return {{"State", to_string(v.state)},
            {"FaultReason", v.fault},
            {"Device", v.location},
            {"Field", fp(v.field_platform_uT)},
            {"RawField", fp(v.raw_sensor_uT)},
            {"Heading", fp(v.heading_deg)},
            {"Disturbed", fp(v.disturbed)},
            {"Health", health_name(v.health)},
            {"Disagreement", fp(v.disagreement_angle_deg) + ',' + fp(v.disagreement_length_uT)},
            {"Drift", fp(v.drift_uT)},
            {"LearnedBias", fp(v.learned_bias_uT)},
            {"Temperature", fp(std::round(v.temperature_c * 10.0) / 10.0)},   // 0.1 °C steps
            {"TemperatureCoefficients", fp(v.temperature_coefficients_uT_per_c)},

            {"Interference", fp(v.interference_uT_per_A)},
            {"Bias", fp(v.bias_uT)},
            {"Correction", fp(v.correction)},
            {"Sigma", fp(nan_unless_calibrated(v, v.sigma_uT))},
            {"Coverage", fp(v.coverage)},
            {"MissingDirections", fp(v.missing_regions)},
            {"Verdict", verdict_name(v.verdict)},
            {"Reasons", fp(v.reasons)},
            {"CalibrationAge", fp(v.calibrated ? std::floor(v.calibration_age_s / 60.0) : kNaN)},   // minute steps
            {"AlignmentAngle", fp(v.alignment_deg)},
            {"MountingSuspect", v.mounting_suspect ? fp(*v.mounting_suspect) : std::string()},
            {"PendingResult", pending},
            {"RateHz", fp(v.rate_hz)},
            {"SampleCount", fp(static_cast<unsigned long long>(v.counters.samples))},
            {"MissedDeadlines", fp(static_cast<unsigned long long>(v.counters.missed_deadlines))},
            {"RealTime", fp(v.realtime)},
            {"CalibrationMode", calibration_mode_name(v.calibration_mode)},
            {"Determined", fp(v.determined)},
            {"Deviation", deviation_fp(v.deviation.after, v.deviation.after_coefficients)},
            {"DeviationCoefficients", deviation_fp({}, v.deviation.after_coefficients)},
            {"DeviationBefore", deviation_fp(v.deviation.before, {})},
            {"DeviationCoefficientsBefore", deviation_fp({}, v.deviation.before_coefficients)},
            {"ErrorCounts", fp(static_cast<unsigned long long>(v.counters.errors + v.counters.overflows +
                                                                 v.counters.not_ready + v.counters.stuck +
                                                                 v.counters.faults + v.counters.recoveries))}};
}

void SensorObject::emit_changes() {
    auto names = tracker_.changed(snapshot());
    if (!names.empty()) getObject().emitPropertiesChangedSignal(kSensorInterface, names);
}

// ---- methods ----

void SensorObject::ResetCalibration() {
    guarded("ResetCalibration", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "ResetCalibration");
        throw_if_failed(ctx_.service().reset_calibration(name_));
        ctx_.state_changed();
    });
}

std::string SensorObject::History() {
    return guarded("History", [&] {
        auto json = ctx_.service().calibration_file_json(name_);
        if (!json.ok()) throw sdbus::Error(error_name_for(json.error().code), json.error().message);
        return json.value();
    });
}

void SensorObject::Rollback(const uint32_t& n) {
    guarded("Rollback", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "Rollback");
        if (n == 0)
            throw sdbus::Error(error::kInvalidArgument,
                               "Rollback: n = 0; n counts the earlier calibrations as History numbers them, 1 being the previous one");
        // n beyond the history is refused by the store with the number this sensor has.
        throw_if_failed(ctx_.service().rollback_calibration(name_, static_cast<std::int64_t>(n)));
        ctx_.state_changed();
    });
}

std::vector<sdbus::Struct<double, double, double, double>> SensorObject::GetSweepSamples() {
    return guarded("GetSweepSamples", [&] {
        auto got = ctx_.service().sweep_samples(name_);
        if (!got.ok()) throw sdbus::Error(error_name_for(got.error().code), got.error().message);
        std::vector<sdbus::Struct<double, double, double, double>> out;
        out.reserve(got->raw_uT.size());
        for (std::size_t i = 0; i < got->raw_uT.size(); ++i) {
            const magcal::Vec3& x = got->raw_uT[i];
            out.emplace_back(i < got->t_s.size() ? got->t_s[i] : kNaN, x.x(), x.y(), x.z());
        }
        return out;
    });
}

// ---- properties ----

std::string SensorObject::Name() { return name_; }
std::string SensorObject::State() {
    return guarded("State", [&] { return std::string(to_string(view().state)); });
}
std::string SensorObject::FaultReason() {
    return guarded("FaultReason", [&] { return view().fault; });
}
std::string SensorObject::Device() {
    return guarded("Device", [&] { return view().location; });
}
sdbus::Struct<double, double, double> SensorObject::Field() {
    return guarded("Field", [&] { return triple(view().field_platform_uT); });
}
sdbus::Struct<double, double, double> SensorObject::RawField() {
    return guarded("RawField", [&] { return triple(view().raw_sensor_uT); });
}
double SensorObject::Heading() {
    return guarded("Heading", [&] { return view().heading_deg; });
}
bool SensorObject::Disturbed() {
    return guarded("Disturbed", [&] { return view().disturbed; });
}
std::string SensorObject::Health() {
    return guarded("Health", [&] { return std::string(health_name(view().health)); });
}
std::vector<double> SensorObject::Disagreement() {
    return guarded("Disagreement", [&] { return std::vector<double>{view().disagreement_angle_deg, view().disagreement_length_uT}; });
}
std::vector<double> SensorObject::Drift() {
    return guarded("Drift", [&] { return flat(view().drift_uT); });
}
std::vector<double> SensorObject::LearnedBias() {
    return guarded("LearnedBias", [&] { return flat(view().learned_bias_uT); });
}
double SensorObject::Temperature() {
    return guarded("Temperature", [&] { return view().temperature_c; });
}
std::vector<double> SensorObject::TemperatureCoefficients() {
    return guarded("TemperatureCoefficients", [&] { return flat(view().temperature_coefficients_uT_per_c); });
}
std::vector<double> SensorObject::Interference() {
    return guarded("Interference", [&] { return flat(view().interference_uT_per_A); });
}
std::vector<double> SensorObject::Bias() {
    return guarded("Bias", [&] { return flat(view().bias_uT); });
}
std::vector<double> SensorObject::Correction() {
    return guarded("Correction", [&] { return flat(view().correction); });
}
double SensorObject::Sigma() {
    return guarded("Sigma", [&] { return nan_unless_calibrated(view(), view().sigma_uT); });
}
double SensorObject::Coverage() {
    return guarded("Coverage", [&] { return view().coverage; });
}
std::vector<std::string> SensorObject::MissingDirections() {
    return guarded("MissingDirections", [&] { return view().missing_regions; });
}
std::string SensorObject::Verdict() {
    return guarded("Verdict", [&] { return verdict_name(view().verdict); });
}
std::vector<std::string> SensorObject::Reasons() {
    return guarded("Reasons", [&] { return view().reasons; });
}
double SensorObject::CalibrationAge() {
    return guarded("CalibrationAge", [&] { return nan_unless_calibrated(view(), view().calibration_age_s); });
}
double SensorObject::AlignmentAngle() {
    return guarded("AlignmentAngle", [&] { return view().alignment_deg; });
}
std::vector<double> SensorObject::MountingSuspect() {
    return guarded("MountingSuspect", [&] {
        const auto& m = view().mounting_suspect;
        return m ? flat(*m) : std::vector<double>{};
    });
}
std::map<std::string, sdbus::Variant> SensorObject::PendingResult() {
    return guarded("PendingResult", [&] {
        std::map<std::string, sdbus::Variant> out;
        const SweepReport* r = ctx_.sweep_report(name_);
        if (!r) return out;
        out["verdict"] = sdbus::Variant(verdict_name(r->verdict));
        out["reasons"] = sdbus::Variant(r->reasons);
        out["explanations"] = sdbus::Variant(r->explanations);
        out["bias_uT"] = sdbus::Variant(flat(r->bias_uT));
        out["correction"] = sdbus::Variant(flat(r->correction));
        out["sigma_uT"] = sdbus::Variant(r->sigma_uT);
        out["residual_rms_uT"] = sdbus::Variant(r->residual_rms_uT);
        out["coverage"] = sdbus::Variant(r->coverage);
        out["samples"] = sdbus::Variant(static_cast<int32_t>(r->samples));
        out["used_samples"] = sdbus::Variant(static_cast<int32_t>(r->used_samples));
        out["alignment_deg"] = sdbus::Variant(r->alignment_deg);
        out["accepted"] = sdbus::Variant(r->accepted);
        return out;
    });
}
double SensorObject::RateHz() {
    return guarded("RateHz", [&] { return view().rate_hz; });
}
uint64_t SensorObject::SampleCount() {
    return guarded("SampleCount", [&] { return static_cast<uint64_t>(view().counters.samples); });
}
uint64_t SensorObject::MissedDeadlines() {
    return guarded("MissedDeadlines", [&] { return static_cast<uint64_t>(view().counters.missed_deadlines); });
}
bool SensorObject::RealTime() {
    return guarded("RealTime", [&] { return view().realtime; });
}
std::map<std::string, uint64_t> SensorObject::ErrorCounts() {
    return guarded("ErrorCounts", [&] {
        const auto& c = view().counters;
        return std::map<std::string, uint64_t>{{"errors", c.errors},
                                               {"no_ack", c.no_ack},
                                               {"timeouts", c.timeouts},
                                               {"other_errors", c.other_errors},
                                               {"overflows", c.overflows},
                                               {"not_ready", c.not_ready},
                                               {"stuck", c.stuck},
                                               {"missed_deadlines", c.missed_deadlines},
                                               {"late_wakeups", c.late_wakeups},
                                               {"faults", c.faults},
                                               {"recoveries", c.recoveries}};
    });
}

}  // namespace magcald::dbus

// ---- calibration modes (level, heading) ----

namespace magcald::dbus {

namespace {
std::vector<sdbus::Struct<double, double>> card(const std::vector<std::pair<double, double>>& c) {
    std::vector<sdbus::Struct<double, double>> out;
    for (const auto& [h, d] : c) out.emplace_back(h, d);
    return out;
}
}  // namespace

std::string SensorObject::CalibrationMode() {
    return guarded("CalibrationMode", [&] { return calibration_mode_name(view().calibration_mode); });
}
std::vector<std::string> SensorObject::Determined() {
    return guarded("Determined", [&] { return view().determined; });
}
std::vector<sdbus::Struct<double, double>> SensorObject::Deviation() {
    return guarded("Deviation", [&] { return card(view().deviation.after); });
}
std::vector<double> SensorObject::DeviationCoefficients() {
    return guarded("DeviationCoefficients", [&] { return view().deviation.after_coefficients; });
}
std::vector<sdbus::Struct<double, double>> SensorObject::DeviationBefore() {
    return guarded("DeviationBefore", [&] { return card(view().deviation.before); });
}
std::vector<double> SensorObject::DeviationCoefficientsBefore() {
    return guarded("DeviationCoefficientsBefore", [&] { return view().deviation.before_coefficients; });
}

}  // namespace magcald::dbus
