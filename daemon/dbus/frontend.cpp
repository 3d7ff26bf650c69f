#include "frontend.hpp"

#include <cmath>

#include "log/log.hpp"

#include "authorization.hpp"
#include "handler_guard.hpp"
#include "manager_object.hpp"
#include "names.hpp"
#include "sensor_object.hpp"

namespace magcald::dbus {

Frontend::Frontend(sdbus::IConnection& connection, Service& service, std::string version)
    : connection_(connection), service_(service), version_(std::move(version)) {
    bus_driver_ = sdbus::createProxy(connection_, "org.freedesktop.DBus", "/org/freedesktop/DBus");
    manager_ = std::make_unique<ManagerObject>(connection_, *this);
    // A client that leaves the bus (exit, crash, killed) loses its stream claim.
    name_owner_match_ = connection_.addMatch(
        "type='signal',sender='org.freedesktop.DBus',interface='org.freedesktop.DBus',member='NameOwnerChanged'",
        [this](sdbus::Message& msg) { on_name_owner_changed(msg); });
}

Frontend::~Frontend() {
    name_owner_match_.reset();
    bus_driver_.reset();
    sensors_.clear();
    manager_.reset();
}

void Frontend::on_name_owner_changed(sdbus::Message& msg) {
    try {
        std::string name, old_owner, new_owner;
        msg >> name >> old_owner >> new_owner;
        if (!new_owner.empty() || !service_.holds_stream(name)) return;
        service_.release_client(name);
        magcald::log::debug("stream client {} left the bus; its claim is released", name);
        ++claim_activity_.departed;
        state_changed();
    } catch (const std::exception& e) {   // signal handlers must not throw either
        magcald::log::warn("NameOwnerChanged: {}", e.what());
    }
}

void Frontend::sync_sensor_objects() {
    begin_iteration();
    auto names = service_.sensor_names();
    std::set<std::string> wanted(names.begin(), names.end());
    for (auto it = sensors_.begin(); it != sensors_.end();) {
        if (wanted.count(it->first)) {
            ++it;
            continue;
        }
        try {
            it->second->emitInterfacesRemovedSignal({kSensorInterface});
        } catch (const sdbus::Error& e) {
            magcald::log::warn("InterfacesRemoved for {}: {}", it->first, e.getMessage());
        }
        magcald::log::info("sensor {} removed from D-Bus", it->first);
        it = sensors_.erase(it);
    }
    for (const auto& n : names) {
        if (sensors_.count(n)) continue;
        auto obj = std::make_unique<SensorObject>(connection_, n, *this);
        try {
            obj->emitInterfacesAddedSignal({kSensorInterface});
        } catch (const sdbus::Error& e) {
            magcald::log::warn("InterfacesAdded for {}: {}", n, e.getMessage());
        }
        sensors_.emplace(n, std::move(obj));
    }
}

void Frontend::begin_iteration() {
    manager_cache_.reset();
    sensor_cache_.clear();
    report_cache_.reset();
}

const SensorView* Frontend::sensor_view(const std::string& name) {
    auto it = sensor_cache_.find(name);
    if (it == sensor_cache_.end()) it = sensor_cache_.emplace(name, service_.sensor(name)).first;
    return it->second ? &*it->second : nullptr;
}

const ManagerView& Frontend::manager_view() {
    if (!manager_cache_) manager_cache_ = service_.manager();
    return *manager_cache_;
}

const SweepReport* Frontend::sweep_report(const std::string& name) {
    if (!report_cache_) report_cache_ = service_.sweep_report();
    for (const auto& r : *report_cache_)
        if (r.name == name) return &r;
    return nullptr;
}

void Frontend::state_changed() { begin_iteration(); }

void Frontend::require_control(const sdbus::Message& call, const char* action) {
    dbus::require_control(*bus_driver_, call, service_.config().daemon.control_group, action);
}

void Frontend::claim_stream(const sdbus::Message& call) {
    std::string client = call.getSender();
    if (service_.holds_stream(client)) return;   // one claim per connection
    throw_if_failed(service_.claim_stream(client));
    magcald::log::debug("stream claimed by {} ({} client(s))", client, service_.stream_clients());
    ++claim_activity_.claims;
}

void Frontend::release_stream(const sdbus::Message& call) {
    std::string client = call.getSender();
    if (!service_.holds_stream(client))
        throw sdbus::Error(error::kNotRunning, "ReleaseStream: this connection (" + client + ") holds no stream claim");
    throw_if_failed(service_.release_stream(client));
    magcald::log::debug("stream released by {} ({} client(s))", client, service_.stream_clients());
    ++claim_activity_.releases;
}

void Frontend::log_stream_summary(std::int64_t now_ns) {
    ClaimActivity& a = claim_activity_;
    if (a.since_ns == 0) a.since_ns = now_ns;
    if (now_ns - a.since_ns < kClaimSummaryPeriodNs) return;
    if (a.claims + a.releases + a.departed > 0)
        magcald::log::info("stream claims in the last {} s: {} claimed, {} released, {} client(s) left the bus; {} client(s) stream now",
                     (now_ns - a.since_ns) / 1'000'000'000, a.claims, a.releases, a.departed, service_.stream_clients());
    a = ClaimActivity{};
    a.since_ns = now_ns;
}

void Frontend::publish(const ProcessResult& result) {
    if (!service_.streaming()) return;
    for (const SampleBatch& batch : result.batches) emit_cycle(batch);
}

void Frontend::emit_cycle(const SampleBatch& batch) {
    try {
        manager_->emit_batch(batch);
    } catch (const sdbus::Error& e) {   // e.g. LimitsExceeded when the write queue is full
        if (emit_failures_++ % 1000 == 0) magcald::log::warn("Samples signal not sent: {}", e.getMessage());
    }
}

void Frontend::emit_property_changes() {
    try {
        manager_->emit_changes();
        for (auto& [name, obj] : sensors_) obj->emit_changes();
    } catch (const sdbus::Error& e) {
        if (emit_failures_++ % 1000 == 0) magcald::log::warn("PropertiesChanged not sent: {}", e.getMessage());
    }
}

}  // namespace magcald::dbus
