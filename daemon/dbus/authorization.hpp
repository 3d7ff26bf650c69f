#pragma once
// Who may change state (start/cancel/accept/reset...): uid 0 and members of the configured control group.
// Decided from the caller's credentials as the bus daemon reports them (GetConnectionCredentials), never
// from anything the caller sends.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sdbus-c++/Types.h>

namespace sdbus {
class Message;
class IProxy;
}

namespace magcald::dbus {

struct CallerCredentials {
    std::uint32_t uid = 0;
    std::optional<std::uint32_t> gid;    // primary group, when known (the bus does not report it)
    std::vector<std::uint32_t> groups;   // supplementary groups of the calling process
    bool groups_known = false;           // false: the bus did not report them (groups from the user database)
};

// The answer of org.freedesktop.DBus.GetConnectionCredentials (a{sv}): UnixUserID (u) is required
// (throws sdbus::Error AccessDenied without it), UnixGroupIDs (au, dbus-daemon >= 1.12 on Linux >= 4.13)
// gives the groups; without it the groups come from the user database (getgrouplist of the uid).
CallerCredentials credentials_from_bus(const std::map<std::string, sdbus::Variant>& reply);

// Pure decision, testable without a bus. control_group: group name; empty or unknown = root only.
bool may_control(const CallerCredentials& caller, const std::string& control_group);

// Throws org.freedesktop.DBus.Error.AccessDenied unless the sender of `call` may control the daemon.
// `bus_driver` is a proxy of org.freedesktop.DBus on the daemon's connection: the caller's credentials are
// asked from the bus daemon (GetConnectionCredentials), never read from /proc/<pid>, which the unit's
// ProtectProc=invisible hides. `action` names the method in the message and the log.
void require_control(sdbus::IProxy& bus_driver, const sdbus::Message& call, const std::string& control_group,
                     const char* action);

}  // namespace magcald::dbus
