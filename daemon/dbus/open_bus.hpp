#pragma once
// The one way magcald, magcalctl and magcald-bridge reach their bus from a config or option value:
// "system", "session", or a D-Bus address ("unix:path=/run/test/bus"). Throws sdbus::Error.
#include <memory>
#include <string>

#include <sdbus-c++/sdbus-c++.h>

namespace magcald::dbus {

inline std::unique_ptr<sdbus::IConnection> open_bus(const std::string& bus) {
    if (bus == "system") return sdbus::createSystemBusConnection();
    if (bus == "session") return sdbus::createSessionBusConnection();
    return sdbus::createSessionBusConnectionWithAddress(bus);
}

}  // namespace magcald::dbus
