#include "authorization.hpp"

#include <grp.h>
#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <optional>

#include <sdbus-c++/Error.h>
#include <sdbus-c++/IProxy.h>
#include <sdbus-c++/Message.h>
#include "log/log.hpp"

#include "names.hpp"

namespace magcald::dbus {
namespace {

std::optional<gid_t> group_id(const std::string& name) {
    if (name.empty()) return std::nullopt;
    std::vector<char> buf(16384);
    group gr{};
    group* out = nullptr;
    if (getgrnam_r(name.c_str(), &gr, buf.data(), buf.size(), &out) != 0 || out == nullptr) return std::nullopt;
    return out->gr_gid;
}

// Fallback when the bus does not report supplementary groups: the groups the user database gives the uid.
std::vector<std::uint32_t> database_groups(uid_t uid) {
    std::vector<char> buf(16384);
    passwd pw{};
    passwd* out = nullptr;
    if (getpwuid_r(uid, &pw, buf.data(), buf.size(), &out) != 0 || out == nullptr) return {};
    int n = 64;
    std::vector<gid_t> gids(static_cast<std::size_t>(n));
    if (getgrouplist(out->pw_name, out->pw_gid, gids.data(), &n) < 0) {
        gids.resize(static_cast<std::size_t>(n));
        if (getgrouplist(out->pw_name, out->pw_gid, gids.data(), &n) < 0) return {};
    }
    gids.resize(static_cast<std::size_t>(n));
    return {gids.begin(), gids.end()};
}

// The bus daemon's answer is short and local: a second is plenty, and a wedged bus must not hold the loop.
constexpr std::uint64_t kCredentialsTimeoutUs = 2'000'000;

CallerCredentials credentials_of(sdbus::IProxy& bus_driver, const sdbus::Message& call) {
    auto query = bus_driver.createMethodCall("org.freedesktop.DBus", "GetConnectionCredentials");
    query << call.getSender();
    auto reply = query.send(kCredentialsTimeoutUs);   // sd_bus_call: fine from a handler on the loop thread
    std::map<std::string, sdbus::Variant> creds;
    reply >> creds;
    return credentials_from_bus(creds);
}

}  // namespace

CallerCredentials credentials_from_bus(const std::map<std::string, sdbus::Variant>& reply) {
    CallerCredentials c;
    auto uid = reply.find("UnixUserID");
    if (uid == reply.end() || !uid->second.containsValueOfType<std::uint32_t>())
        throw sdbus::Error(error::kAccessDenied, "the bus reported no UnixUserID for the caller");
    c.uid = uid->second.get<std::uint32_t>();
    auto groups = reply.find("UnixGroupIDs");
    if (groups != reply.end() && groups->second.containsValueOfType<std::vector<std::uint32_t>>()) {
        c.groups = groups->second.get<std::vector<std::uint32_t>>();
        c.groups_known = true;
    } else {
        // An older bus (dbus-daemon < 1.12, or a kernel without SO_PEERGROUPS) reports no groups: fall
        // back to the groups the user database gives the uid. That misses groups a process gained or
        // dropped itself (setgroups), so it may admit a member who dropped the group; it never admits
        // a uid the database does not list in the control group.
        c.groups = database_groups(c.uid);
    }
    return c;
}

bool may_control(const CallerCredentials& caller, const std::string& control_group) {
    if (caller.uid == 0) return true;
    auto gid = group_id(control_group);
    if (!gid) return false;
    if (caller.gid && *caller.gid == *gid) return true;
    return std::find(caller.groups.begin(), caller.groups.end(), *gid) != caller.groups.end();
}

void require_control(sdbus::IProxy& bus_driver, const sdbus::Message& call, const std::string& control_group,
                     const char* action) {
    CallerCredentials caller;
    try {
        caller = credentials_of(bus_driver, call);
    } catch (const sdbus::Error& e) {
        magcald::log::warn("{}: denied to {}: credentials unavailable ({})", action, call.getSender(), e.getMessage());
        throw sdbus::Error(error::kAccessDenied,
                           std::string(action) + " needs the caller's credentials, which the bus did not report");
    }
    if (may_control(caller, control_group)) return;
    magcald::log::info("{}: denied to {} (uid {}): not root and not in group '{}'", action, call.getSender(), caller.uid,
                 control_group);
    throw sdbus::Error(error::kAccessDenied,
                       std::string(action) + " is allowed only for root and members of the group '" + control_group +
                           "' (uid " + std::to_string(caller.uid) + " is neither); add the user to that group");
}

}  // namespace magcald::dbus
