#pragma once
// The command error codes of daemon/core, an enum until the boundary: a command's magcal::Status
// carries the code's name (Error::code, the contract the tests and magcalctl read), and the D-Bus layer
// turns the name back into the enum and the enum into its error name (dbus/names.hpp). The names are
// written once, in kErrcNames.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "common/result.hpp"

namespace magcald {

enum class Errc {
    unknown_sensor,
    already_running,
    not_running,
    invalid_argument,
    not_allowed,      // poor result without force, rejected result, disabled sensor, a mode's refusal
    storage_failed,
};

inline constexpr std::array<std::pair<Errc, const char*>, 6> kErrcNames{{
    {Errc::unknown_sensor, "unknown_sensor"},
    {Errc::already_running, "already_running"},
    {Errc::not_running, "not_running"},
    {Errc::invalid_argument, "invalid_argument"},
    {Errc::not_allowed, "not_allowed"},
    {Errc::storage_failed, "storage_failed"},
}};

constexpr const char* errc_name(Errc code) {
    for (const auto& [c, name] : kErrcNames)
        if (c == code) return name;
    return "failed";
}

constexpr std::optional<Errc> parse_errc(std::string_view name) {
    for (const auto& [c, n] : kErrcNames)
        if (name == n) return c;
    return std::nullopt;
}

inline magcal::Error command_error(Errc code, std::string message) { return magcal::Error{errc_name(code), std::move(message)}; }
inline magcal::Status fail(Errc code, std::string message) { return command_error(code, std::move(message)); }

}  // namespace magcald
