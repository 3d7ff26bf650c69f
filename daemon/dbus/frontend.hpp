#pragma once
// The D-Bus face of a magcald::Service: the manager object, one object per configured sensor, stream
// claims tied to the callers' connections (one per connection; the Service keeps them, released when a
// client leaves the bus: NameOwnerChanged), the Samples signal and low-rate PropertiesChanged. It only
// translates: the Service assembles the cycles and computes every value they carry. Everything runs on
// the loop thread: the loop calls begin_iteration(), publish() after Service::process(), and
// emit_property_changes() on its slow timer.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <sdbus-c++/sdbus-c++.h>

#include "context.hpp"

namespace magcald::dbus {

class ManagerObject;
class SensorObject;

class Frontend final : public Context {
public:
    Frontend(sdbus::IConnection& connection, Service& service, std::string version);
    ~Frontend() override;
    Frontend(const Frontend&) = delete;
    Frontend& operator=(const Frontend&) = delete;

    // Creates/removes sensor objects to match the Service's configuration (startup and after a reload);
    // announces them with InterfacesAdded/InterfacesRemoved.
    void sync_sensor_objects();
    // Forget the cached views: call once per loop iteration before dispatching.
    void begin_iteration();
    // Emits the Samples signal, one per whole acquisition cycle of result.batches (only while some
    // client holds a claim).
    void publish(const ProcessResult& result);
    // PropertiesChanged for every property whose value changed since the last call.
    void emit_property_changes();
    // Stream claims and releases are logged at debug level, each one; at info, one summary line per
    // kClaimSummaryPeriod in which any happened (call once a second or so: the loop's timer). A client
    // looping ClaimStream/ReleaseStream then costs one line a minute, not hundreds a second, and cannot
    // push magcald's real warnings past journald's rate limit.
    void log_stream_summary(std::int64_t now_ns);
    static constexpr std::int64_t kClaimSummaryPeriodNs = 60'000'000'000;

    // Context
    Service& service() override { return service_; }
    const SensorView* sensor_view(const std::string& name) override;
    const ManagerView& manager_view() override;
    const SweepReport* sweep_report(const std::string& name) override;
    void state_changed() override;
    void require_control(const sdbus::Message& call, const char* action) override;
    void claim_stream(const sdbus::Message& call) override;
    void release_stream(const sdbus::Message& call) override;
    unsigned stream_clients() const override { return service_.stream_clients(); }
    const std::string& version() const override { return version_; }

private:
    void on_name_owner_changed(sdbus::Message& msg);

    sdbus::IConnection& connection_;
    std::unique_ptr<sdbus::IProxy> bus_driver_;   // org.freedesktop.DBus: the callers' credentials
    Service& service_;
    std::string version_;
    std::unique_ptr<ManagerObject> manager_;
    std::map<std::string, std::unique_ptr<SensorObject>> sensors_;
    void emit_cycle(const SampleBatch& batch);

    sdbus::Slot name_owner_match_;

    // Per-iteration caches.
    std::optional<ManagerView> manager_cache_;
    std::map<std::string, std::optional<SensorView>> sensor_cache_;
    std::optional<std::vector<SweepReport>> report_cache_;
    std::uint64_t emit_failures_ = 0;   // signals not sent: one warning per thousand
    struct ClaimActivity {
        std::uint64_t claims = 0, releases = 0, departed = 0;   // since the last summary
        std::int64_t since_ns = 0;                              // 0: no summary yet
    } claim_activity_;
};

}  // namespace magcald::dbus
