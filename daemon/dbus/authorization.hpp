#pragma once
// Who may change state (start/cancel/accept/reset...): uid 0 and members of the configured control group.
// Decided from the caller's credentials as the bus daemon reports them (GetConnectionCredentials), never
// from anything the caller sends.
#include <cstdint>
#include <string>
#include <vector>

namespace sdbus {
class Message;
}

namespace magcald::dbus {

struct CallerCredentials {
    std::uint32_t uid = 0;
    std::uint32_t gid = 0;
    std::vector<std::uint32_t> groups;   // supplementary groups of the calling process
    bool groups_known = false;           // false: the bus did not report them
};

// Pure decision, testable without a bus. control_group: group name; empty or unknown = root only.
bool may_control(const CallerCredentials& caller, const std::string& control_group);

// Throws org.freedesktop.DBus.Error.AccessDenied unless the sender of `call` may control the daemon.
// `action` names the method in the message and the log.
void require_control(const sdbus::Message& call, const std::string& control_group, const char* action);

}  // namespace magcald::dbus
