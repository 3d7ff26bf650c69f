#include "manager_object.hpp"

#include <cmath>
#include <limits>
#include <set>

#include <systemd/sd-bus.h>

#include "common/angles.hpp"
#include "handler_guard.hpp"
#include "limits.hpp"
#include "names.hpp"

namespace magcald::dbus {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

sdbus::Struct<double, double, double> location_of(const Config& c) {
    if (!c.location) return {kNaN, kNaN, kNaN};
    return {c.location->lat_deg, c.location->lon_deg, c.location->alt_m};
}

}  // namespace

void check_sensor_name(const std::string& name, const char* method) {
    if (name.empty()) throw sdbus::Error(error::kInvalidArgument, std::string(method) + ": an empty sensor name");
    if (name.size() > limits::kSensorNameBytes)
        throw sdbus::Error(error::kInvalidArgument, std::string(method) + ": a sensor name of " + std::to_string(name.size()) +
                                                        " bytes; names have at most " + std::to_string(limits::kSensorNameBytes));
}

void check_sensor_list(const std::vector<std::string>& names, const char* method) {
    if (names.size() > limits::kSensors)
        throw sdbus::Error(error::kInvalidArgument, std::string(method) + ": " + std::to_string(names.size()) +
                                                        " sensor names; at most " + std::to_string(limits::kSensors) + " are accepted");
    std::set<std::string> seen;
    for (const auto& n : names) {
        check_sensor_name(n, method);
        if (!seen.insert(n).second)
            throw sdbus::Error(error::kInvalidArgument, std::string(method) + ": sensor '" + n + "' named twice");
    }
}

ManagerObject::ManagerObject(sdbus::IConnection& connection, Context& context)
    : AdaptorInterfaces(connection, kManagerPath), ctx_(context) {
    registerAdaptor();
    tracker_.changed(snapshot());
}

ManagerObject::~ManagerObject() { unregisterAdaptor(); }

ChangeTracker::Snapshot ManagerObject::snapshot() {
    const ManagerView& m = ctx_.manager_view();
    return properties(m, ctx_.service().config(), disturbance_name(m.disturbance), ctx_.stream_clients());
}

ChangeTracker::Snapshot ManagerObject::properties(const ManagerView& m, const Config& config, const std::string& disturbance,
                                                  unsigned stream_clients) {
    return {{"Sensors", fp(m.sensors)},
            {"CalibrationState", std::string(to_string(m.calibration_state))},
            {"CalibrationProgress", fp(m.calibration_progress)},
            {"CalibrationSensors", fp(m.calibration_sensors)},
            {"CalibrationMode", calibration_mode_name(m.calibration_mode)},
            {"CalibrationHeadingDone", [&] {
                 std::string s;
                 for (double h : m.calibration_heading_done) s += fp(h) + ',';
                 return s;
             }()},
            {"CalibrationMessage", m.calibration_failure},
            {"FieldNorm", fp(m.field_norm_uT)},
            {"Location", [&] {
                 auto l = location_of(config);
                 return fp(magcal::Vec3(std::get<0>(l), std::get<1>(l), std::get<2>(l)));
             }()},
            {"FieldNormSource", field_norm_source_name(m.field_norm_source)},
            {"Declination", fp(m.declination_deg)},
            {"FieldWarning", m.field_warning},
            {"Inclination", fp(m.inclination_deg)},
            {"Heading", fp(m.heading_deg)},
            {"TrueHeading", fp(m.true_heading_deg)},
            {"HeadingAccuracy", fp(m.heading_accuracy_deg)},
            {"Disturbance", disturbance},
            {"StreamClients", fp(stream_clients)},
            {"DroppedEvents", fp(static_cast<unsigned long long>(m.dropped_events))}};
}

void ManagerObject::emit_changes() {
    auto names = tracker_.changed(snapshot());
    if (!names.empty()) getObject().emitPropertiesChangedSignal(kManagerInterface, names);
}

namespace {
// sdbus-c++ 1.2 keeps a message's sd_bus_message* in a protected member and has no bulk append; a
// pointer to that member, formed in a derived class, reads it from any message.
struct MessageAccess : sdbus::Message {
    static void* sdbus::Message::*member() { return &MessageAccess::msg_; }
};
sd_bus_message* raw(sdbus::Message& m) { return static_cast<sd_bus_message*>(m.*MessageAccess::member()); }

void check(int r, const char* what) {
    if (r < 0) throw sdbus::createError(-r, std::string("Samples signal: ") + what);
}

// One (st(ddd)(ddd)du) entry with sd-bus's typed appends: what sd_bus_message_append() does after
// parsing its format string, without parsing it again for every entry (and without its variadic
// walk); the first error stops the entry, as sd_bus_message_append() would.
int append_vec3(sd_bus_message* m, const magcal::Vec3& v) {
    int r = sd_bus_message_open_container(m, 'r', "ddd");
    for (int i = 0; i < 3 && r >= 0; ++i) {
        const double x = v[i];
        r = sd_bus_message_append_basic(m, 'd', &x);
    }
    return r < 0 ? r : sd_bus_message_close_container(m);
}
int append_entry(sd_bus_message* m, const char* name, uint64_t t_us, const magcal::Vec3& field, const magcal::Vec3& raw,
                 double heading_deg, uint32_t flags) {
    int r = sd_bus_message_open_container(m, 'r', "st(ddd)(ddd)du");
    if (r >= 0) r = sd_bus_message_append_basic(m, 's', name);
    if (r >= 0) r = sd_bus_message_append_basic(m, 't', &t_us);
    if (r >= 0) r = append_vec3(m, field);
    if (r >= 0) r = append_vec3(m, raw);
    if (r >= 0) r = sd_bus_message_append_basic(m, 'd', &heading_deg);
    if (r >= 0) r = sd_bus_message_append_basic(m, 'u', &flags);
    return r < 0 ? r : sd_bus_message_close_container(m);
}
}  // namespace

// Translation only: every value comes computed with the batch. The signal is built with sd-bus directly,
// its entries with sd-bus's typed appends (append_entry): sdbus-c++'s operator<< builds the struct signatures as
// std::strings for every element (a third of the signal's CPU). The wire signature is the XML's,
// t a(st(ddd)(ddd)du) d d d (tests/integration/daemon_test_stream.sh reads it back).
void ManagerObject::emit_batch(const SampleBatch& batch) {
    static const std::string kInterface = kManagerInterface, kMember = "Samples";
    const auto t_us = static_cast<uint64_t>(batch.t_ns / 1000);
    sdbus::Signal signal = getObject().createSignal(kInterface, kMember);
    sd_bus_message* m = raw(signal);
    check(sd_bus_message_append_basic(m, 't', &t_us), "time_us");
    check(sd_bus_message_open_container(m, 'a', "(st(ddd)(ddd)du)"), "samples");
    for (const SampleBatch::Entry& e : batch.entries) {
        uint32_t flags = e.calibrated ? 0u : kFlagUncalibrated;
        if (std::isnan(e.field_platform_uT.x())) flags |= kFlagOverflow;
        if (e.disturbed) flags |= kFlagDisturbed;
        check(append_entry(m, ctx_.service().sensor_name(e.sensor).c_str(), t_us, e.field_platform_uT, e.raw_sensor_uT,
                           e.heading_deg, flags),
              "an entry");
    }
    check(sd_bus_message_close_container(m), "samples");
    check(sd_bus_message_append(m, "ddd", batch.array_heading_deg, batch.true_heading_deg, batch.heading_accuracy_deg),
          "headings");
    getObject().emitSignal(signal);
}

// ---- methods ----

void ManagerObject::StartCalibration(const std::vector<std::string>& sensors) {
    guarded("StartCalibration", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "StartCalibration");
        check_sensor_list(sensors, "StartCalibration");
        throw_if_failed(ctx_.service().start_calibration(sensors));
        ctx_.state_changed();
    });
}

void ManagerObject::CancelCalibration() {
    guarded("CancelCalibration", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "CancelCalibration");
        throw_if_failed(ctx_.service().cancel_calibration());
        ctx_.state_changed();
    });
}

void ManagerObject::AcceptCalibration(const std::vector<std::string>& sensors) {
    guarded("AcceptCalibration", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "AcceptCalibration");
        check_sensor_list(sensors, "AcceptCalibration");
        throw_if_failed(ctx_.service().accept_calibration(sensors, false));
        ctx_.state_changed();
    });
}

void ManagerObject::ForceAcceptCalibration(const std::vector<std::string>& sensors) {
    guarded("ForceAcceptCalibration", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "ForceAcceptCalibration");
        check_sensor_list(sensors, "ForceAcceptCalibration");
        throw_if_failed(ctx_.service().accept_calibration(sensors, true));
        ctx_.state_changed();
    });
}

void ManagerObject::AcceptLearned(const std::vector<std::string>& sensors) {
    guarded("AcceptLearned", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "AcceptLearned");
        check_sensor_list(sensors, "AcceptLearned");
        throw_if_failed(ctx_.service().accept_learned(sensors));
        ctx_.state_changed();
    });
}

void ManagerObject::ImportCalibration(const std::string& sensor, const std::vector<double>& bias,
                                      const std::vector<double>& correction, const double& field_norm, const double& sigma,
                                      const std::string& source, const bool& force) {
    guarded("ImportCalibration", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "ImportCalibration");
        check_sensor_name(sensor, "ImportCalibration");
        if (source.size() > limits::kSourceBytes)
            throw sdbus::Error(error::kInvalidArgument, "ImportCalibration: source is " + std::to_string(source.size()) +
                                                            " bytes; at most " + std::to_string(limits::kSourceBytes) + " are accepted");
        if (bias.size() != 3 || correction.size() != 9)
            throw sdbus::Error(error::kInvalidArgument,
                               "ImportCalibration: bias needs 3 values (µT) and correction 9 (row-major A⁻¹); got " +
                                   std::to_string(bias.size()) + " and " + std::to_string(correction.size()));
        auto finite = [](const std::vector<double>& v) {
            for (double x : v)
                if (!std::isfinite(x)) return false;
            return true;
        };
        if (!finite(bias) || !finite(correction) || !std::isfinite(field_norm) || !std::isfinite(sigma))
            throw sdbus::Error(error::kInvalidArgument, "ImportCalibration: NaN or infinite numbers given");
        if (field_norm < 0 || sigma < 0)
            throw sdbus::Error(error::kInvalidArgument, "ImportCalibration: field_norm and sigma must not be negative (0 = unknown)");
        magcal::Calibration cal;
        cal.bias_uT = magcal::Vec3(bias[0], bias[1], bias[2]);
        for (int i = 0; i < 9; ++i) cal.correction(i / 3, i % 3) = correction[static_cast<std::size_t>(i)];
        cal.field_norm_uT = field_norm;
        cal.sigma_uT = sigma;
        throw_if_failed(ctx_.service().import_calibration(sensor, cal, source, force));
        ctx_.state_changed();
    });
}

void ManagerObject::SetAttitude(const double& x, const double& y, const double& z) {
    guarded("SetAttitude", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "SetAttitude");
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
            throw sdbus::Error(error::kInvalidArgument,
                               "SetAttitude: the gravity vector must be finite (NaN/inf given); (0,0,0) clears it");
        throw_if_failed(ctx_.service().set_attitude(magcal::Vec3(x, y, z)));
        ctx_.state_changed();
    });
}

void ManagerObject::SetCourseReference(const double& track_deg, const double& speed_mps, const double& sigma_deg) {
    guarded("SetCourseReference", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "SetCourseReference");
        // Service's message names the argument and its range; InvalidArgument keeps the method's name first.
        magcal::Status st = ctx_.service().set_course_reference(track_deg, speed_mps, sigma_deg);
        if (!st) throw sdbus::Error(error::kInvalidArgument, "SetCourseReference: " + st.error().message);
    });
}

void ManagerObject::SetLoad(const double& current_a) {
    guarded("SetLoad", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "SetLoad");
        // Service's message says what is wrong (not finite, negative, above the limit); the method's name first.
        magcal::Status st = ctx_.service().set_load(current_a);
        if (!st) throw sdbus::Error(error::kInvalidArgument, "SetLoad: " + st.error().message);
    });
}

double ManagerObject::Load() {
    return guarded("Load", [&] { return ctx_.service().load_a(); });
}

void ManagerObject::ClaimStream() {
    guarded("ClaimStream", [&] { ctx_.claim_stream(*getObject().getCurrentlyProcessedMessage()); });
}

void ManagerObject::ReleaseStream() {
    guarded("ReleaseStream", [&] { ctx_.release_stream(*getObject().getCurrentlyProcessedMessage()); });
}

// ---- properties ----

std::string ManagerObject::Version() { return ctx_.version(); }
std::vector<sdbus::ObjectPath> ManagerObject::Sensors() {
    return guarded("Sensors", [&] {
        std::vector<sdbus::ObjectPath> out;
        for (const auto& n : ctx_.manager_view().sensors) out.emplace_back(sensor_path(n));
        return out;
    });
}
std::string ManagerObject::CalibrationState() {
    return guarded("CalibrationState", [&] { return std::string(to_string(ctx_.manager_view().calibration_state)); });
}
double ManagerObject::CalibrationProgress() {
    return guarded("CalibrationProgress", [&] { return ctx_.manager_view().calibration_progress; });
}
std::vector<std::string> ManagerObject::CalibrationSensors() {
    return guarded("CalibrationSensors", [&] { return ctx_.manager_view().calibration_sensors; });
}
std::string ManagerObject::CalibrationMessage() {
    return guarded("CalibrationMessage", [&] { return ctx_.manager_view().calibration_failure; });
}
sdbus::Struct<double, double, double> ManagerObject::Location() {
    return guarded("Location", [&] { return location_of(ctx_.service().config()); });
}
double ManagerObject::FieldNorm() {
    return guarded("FieldNorm", [&] { return ctx_.manager_view().field_norm_uT; });
}
std::string ManagerObject::FieldNormSource() {
    return guarded("FieldNormSource", [&] { return std::string(field_norm_source_name(ctx_.manager_view().field_norm_source)); });
}
double ManagerObject::Declination() {
    return guarded("Declination", [&] { return ctx_.manager_view().declination_deg; });
}
std::string ManagerObject::FieldWarning() {
    return guarded("FieldWarning", [&] { return ctx_.manager_view().field_warning; });
}
double ManagerObject::Inclination() {
    return guarded("Inclination", [&] { return ctx_.manager_view().inclination_deg; });
}
double ManagerObject::Heading() {
    return guarded("Heading", [&] { return ctx_.manager_view().heading_deg; });
}
double ManagerObject::TrueHeading() {
    return guarded("TrueHeading", [&] { return ctx_.manager_view().true_heading_deg; });
}
double ManagerObject::HeadingAccuracy() {
    return guarded("HeadingAccuracy", [&] { return ctx_.manager_view().heading_accuracy_deg; });
}
std::string ManagerObject::Disturbance() {
    return guarded("Disturbance", [&] { return std::string(disturbance_name(ctx_.manager_view().disturbance)); });
}
uint32_t ManagerObject::StreamClients() { return ctx_.stream_clients(); }
uint64_t ManagerObject::DroppedEvents() {
    return guarded("DroppedEvents", [&] { return static_cast<uint64_t>(ctx_.manager_view().dropped_events); });
}

sdbus::Struct<double, double, double, uint64_t> ManagerObject::CourseReference() {
    return guarded("CourseReference", [&] {
        const auto c = ctx_.service().course_reference();
        if (!c) return sdbus::Struct<double, double, double, uint64_t>{kNaN, kNaN, kNaN, 0};
        return sdbus::Struct<double, double, double, uint64_t>{c->track_deg, c->speed_mps, c->sigma_deg,
                                                               static_cast<uint64_t>(c->t_ns / 1000)};
    });
}

}  // namespace magcald::dbus
