// StartCalibrationWithOptions' a{sv} and NextHeading (dbus/org.magcald.Manager1.xml): every key is checked
// for its name and type before the Service sees the request, so a typo is an InvalidArgument naming it.
#include <cmath>

#include "handler_guard.hpp"
#include "limits.hpp"
#include "manager_object.hpp"
#include "names.hpp"

namespace magcald::dbus {

namespace {

CalibrationRequest parse_options(const std::map<std::string, sdbus::Variant>& options) {
    CalibrationRequest req;
    const char* m = "StartCalibrationWithOptions: ";
    for (const auto& [key, value] : options) {
        const std::string sig = value.peekValueType();
        if (key == "mode") {
            if (sig != "s") throw sdbus::Error(error::kInvalidArgument, std::string(m) + "option 'mode' must be a string (s), got " + sig);
            const std::string name = value.get<std::string>();
            const auto mode = magcal::parse_calibration_mode(name);
            if (!mode) throw sdbus::Error(error::kInvalidArgument, std::string(m) + "unknown mode '" + name + "' (sphere, level, heading or interference)");
            req.mode = *mode;
        } else if (key == "heading_deg") {
            if (sig != "d") throw sdbus::Error(error::kInvalidArgument, std::string(m) + "option 'heading_deg' must be a double (d), got " + sig);
            const double h = value.get<double>();
            if (!std::isfinite(h)) throw sdbus::Error(error::kInvalidArgument, std::string(m) + "option 'heading_deg' is not finite");
            req.heading_deg = h;
        } else if (key == "timeout_s") {
            if (sig != "u") throw sdbus::Error(error::kInvalidArgument, std::string(m) + "option 'timeout_s' must be a uint32 (u), got " + sig);
            const auto t = value.get<uint32_t>();
            // The configuration's range ([calibration] timeout_s), so a call cannot ask for what a file may not.
            if (t < limits::kCalibrationTimeoutMinS || t > limits::kCalibrationTimeoutMaxS)
                throw sdbus::Error(error::kInvalidArgument, std::string(m) + "option 'timeout_s' is " + std::to_string(t) +
                                                                " s; it must be from " + std::to_string(limits::kCalibrationTimeoutMinS) +
                                                                " to " + std::to_string(limits::kCalibrationTimeoutMaxS) + " s (a day)");
            req.timeout_s = double(t);
        } else {
            throw sdbus::Error(error::kInvalidArgument, std::string(m) + "unknown option '" + key + "' (mode, heading_deg, timeout_s)");
        }
    }
    if (req.heading_deg && req.mode != magcal::CalibrationMode::heading)
        throw sdbus::Error(error::kInvalidArgument, std::string(m) + "option 'heading_deg' belongs to mode heading");
    return req;
}

}  // namespace

void check_sensor_list(const std::vector<std::string>& names, const char* method);   // manager_object.cpp

void ManagerObject::StartCalibrationWithOptions(const std::vector<std::string>& sensors,
                                                const std::map<std::string, sdbus::Variant>& options) {
    guarded("StartCalibrationWithOptions", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "StartCalibrationWithOptions");
        check_sensor_list(sensors, "StartCalibrationWithOptions");
        throw_if_failed(ctx_.service().start_calibration(sensors, parse_options(options)));
        ctx_.state_changed();
    });
}

void ManagerObject::NextHeading(const double& heading_deg) {
    guarded("NextHeading", [&] {
        ctx_.require_control(*getObject().getCurrentlyProcessedMessage(), "NextHeading");
        if (!std::isfinite(heading_deg)) throw sdbus::Error(error::kInvalidArgument, "NextHeading: the heading is not finite");
        throw_if_failed(ctx_.service().next_heading(heading_deg));
        ctx_.state_changed();
    });
}

std::string ManagerObject::CalibrationMode() {
    return guarded("CalibrationMode", [&] { return calibration_mode_name(ctx_.manager_view().calibration_mode); });
}

std::vector<double> ManagerObject::CalibrationHeadingDone() {
    return guarded("CalibrationHeadingDone", [&] { return ctx_.manager_view().calibration_heading_done; });
}

}  // namespace magcald::dbus
