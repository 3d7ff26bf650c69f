#pragma once
// The D-Bus contract's names (dbus/org.magcald.*.xml), shared by the daemon and magcalctl.
#include <optional>
#include <string>
#include <string_view>

#include "core/errc.hpp"

namespace magcald::dbus {

inline constexpr const char* kBusName = "org.magcald.Magcald1";
inline constexpr const char* kManagerPath = "/org/magcald/Magcald1";
inline constexpr const char* kSensorPathPrefix = "/org/magcald/Magcald1/sensors/";
inline constexpr const char* kManagerInterface = "org.magcald.Manager1";
inline constexpr const char* kSensorInterface = "org.magcald.Sensor1";

namespace error {
inline constexpr const char* kUnknownSensor = "org.magcald.Error.UnknownSensor";
inline constexpr const char* kAlreadyRunning = "org.magcald.Error.AlreadyRunning";
inline constexpr const char* kNotRunning = "org.magcald.Error.NotRunning";
inline constexpr const char* kInvalidArgument = "org.magcald.Error.InvalidArgument";
inline constexpr const char* kNotAllowed = "org.magcald.Error.NotAllowed";
inline constexpr const char* kStorageFailed = "org.magcald.Error.StorageFailed";
inline constexpr const char* kFailed = "org.magcald.Error.Failed";
inline constexpr const char* kAccessDenied = "org.freedesktop.DBus.Error.AccessDenied";
}  // namespace error

// Samples signal entry flags (Manager1.xml).
inline constexpr unsigned kFlagOverflow = 1u << 0;
inline constexpr unsigned kFlagDisturbed = 1u << 1;
inline constexpr unsigned kFlagUncalibrated = 1u << 2;
inline constexpr unsigned kFlagStale = 1u << 3;

inline std::string sensor_path(std::string_view name) { return std::string(kSensorPathPrefix) + std::string(name); }

// Maps the command error codes (Errc, daemon/core/errc.hpp: its one name table) to the D-Bus error
// names; unknown codes -> kFailed.
inline const char* error_name_for(std::string_view code) {
    const std::optional<Errc> c = parse_errc(code);
    if (!c) return error::kFailed;
    switch (*c) {
        case Errc::unknown_sensor: return error::kUnknownSensor;
        case Errc::already_running: return error::kAlreadyRunning;
        case Errc::not_running: return error::kNotRunning;
        case Errc::invalid_argument: return error::kInvalidArgument;
        case Errc::not_allowed: return error::kNotAllowed;
        case Errc::storage_failed: return error::kStorageFailed;
    }
    return error::kFailed;
}

}  // namespace magcald::dbus
