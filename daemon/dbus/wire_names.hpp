#pragma once
// How core's enums are spelled in the D-Bus properties (dbus/org.magcald.*.xml): the one place where
// they become strings on the way out.
#include <optional>
#include <string>

#include "core/field_reference.hpp"
#include "core/service_types.hpp"
#include "fit/calibrator.hpp"

namespace magcald::dbus {

// FieldNormSource: "config" ([field] norm_uT), "model" (the magnetic model at [location]) or
// "estimated" (no Hm known: each fit estimates it).
inline const char* field_norm_source_name(FieldNormSource source) {
    switch (source) {
        case FieldNormSource::given: return "config";
        case FieldNormSource::model: return "model";
        case FieldNormSource::estimated: return "estimated";
    }
    return "estimated";
}

// CalibrationMode: "sphere", "level", "heading" or "interference"; "" when there is none (uncalibrated, no sweep yet).
inline std::string calibration_mode_name(const std::optional<magcal::CalibrationMode>& mode) {
    return mode ? std::string(to_string(*mode)) : std::string();
}

// Disturbance: "none", "local" or "external".
inline const char* disturbance_name(Disturbance d) {
    switch (d) {
        case Disturbance::none: return "none";
        case Disturbance::local: return "local";
        case Disturbance::external: return "external";
    }
    return "none";
}

// HealthState (Sensor1.Health): "unknown", "ok", "drifting" or "inconsistent".
inline const char* health_name(HealthState h) {
    switch (h) {
        case HealthState::unknown: return "unknown";
        case HealthState::ok: return "ok";
        case HealthState::drifting: return "drifting";
        case HealthState::inconsistent: return "inconsistent";
    }
    return "unknown";
}

}  // namespace magcald::dbus
