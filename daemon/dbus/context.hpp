#pragma once
// What the adaptor objects need from the D-Bus front end: the Service, read-only views cached for one
// loop iteration (a GetAll of twelve sensors must not copy every view twelve times), and bookkeeping.
#include <string>

#include "service.hpp"

namespace sdbus {
class Message;
}

namespace magcald::dbus {

class Context {
public:
    virtual ~Context() = default;
    virtual Service& service() = 0;
    // Views as of the current loop iteration; nullptr when the sensor is no longer configured.
    virtual const SensorView* sensor_view(const std::string& name) = 0;
    virtual const ManagerView& manager_view() = 0;
    virtual const SweepReport* sweep_report(const std::string& name) = 0;
    // After a command changed state: views are re-read and PropertiesChanged goes out soon.
    virtual void state_changed() = 0;
    // Throws AccessDenied unless the call's sender is root or in the control group.
    virtual void require_control(const sdbus::Message& call, const char* action) = 0;
    // Stream claims of the sender of `call` (one per connection).
    virtual void claim_stream(const sdbus::Message& call) = 0;
    virtual void release_stream(const sdbus::Message& call) = 0;
    virtual unsigned stream_clients() const = 0;
    virtual const std::string& version() const = 0;
};

}  // namespace magcald::dbus
