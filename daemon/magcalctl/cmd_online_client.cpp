#include "cmd_online_client.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include <CLI/Error.hpp>  // CLI::Error, CLI::RuntimeError only: the whole of CLI11 costs ~5 s a file

#include "commands.hpp"
#include "open_bus.hpp"

namespace magcald::ctl {
namespace {

std::atomic<bool> g_interrupted{false};

void on_interrupt(int) { g_interrupted.store(true); }

// The daemon's errors carry sentences already; D-Bus's own get a hint where one helps.
std::string describe(const sdbus::Error& e) {
    const std::string& name = e.getName();
    const std::string bus = bus_option();
    if (name == "org.freedesktop.DBus.Error.ServiceUnknown" || name == "org.freedesktop.DBus.Error.NameHasNoOwner")
        return "magcald is not running on the " + bus + " bus (no owner of " + dbus::kBusName +
               "); start it with `systemctl start magcald` or choose the bus with --bus";
    if (name == "org.freedesktop.DBus.Error.AccessDenied")
        return e.getMessage() + " [" + name + "]";
    if (name == "org.freedesktop.DBus.Error.NoReply" || name == "org.freedesktop.DBus.Error.Timeout")
        return "magcald did not answer in time (" + e.getMessage() + ")";
    return e.getMessage() + " [" + name + "]";
}

}  // namespace

const std::string& bus_option() { return magcald::global_options().bus; }

ManagerProxy::ManagerProxy(sdbus::IConnection& connection)
    : ProxyInterfaces(connection, dbus::kBusName, dbus::kManagerPath) {
    registerProxy();
}
ManagerProxy::~ManagerProxy() { unregisterProxy(); }

void ManagerProxy::onSamples(const uint64_t& time_us, const std::vector<SampleEntry>& samples, const double& heading,
                             const double& true_heading, const double& heading_accuracy) {
    if (samples_) samples_(time_us, samples, heading, true_heading, heading_accuracy);
}

SensorProxy::SensorProxy(sdbus::IConnection& connection, const std::string& name)
    : ProxyInterfaces(connection, dbus::kBusName, dbus::sensor_path(name)) {
    registerProxy();
}
SensorProxy::~SensorProxy() { unregisterProxy(); }

Client::Client(const std::string& bus) {
    try {
        connection_ = dbus::open_bus(bus);
    } catch (const sdbus::Error& e) {
        throw CommandError{1, "cannot connect to the " + bus + " bus: " + e.getMessage()};
    }
    manager_ = std::make_unique<ManagerProxy>(*connection_);
}

Client::~Client() {
    sensors_.clear();
    manager_.reset();
    if (loop_running_) connection_->leaveEventLoop();
}

SensorProxy& Client::sensor(const std::string& name) {
    auto it = sensors_.find(name);
    if (it == sensors_.end()) it = sensors_.emplace(name, std::make_unique<SensorProxy>(*connection_, name)).first;
    return *it->second;
}

Props Client::manager_props() { return manager_->GetAll(dbus::kManagerInterface); }
Props Client::sensor_props(const std::string& name) { return sensor(name).GetAll(dbus::kSensorInterface); }

std::vector<std::string> Client::sensor_names() {
    std::vector<std::string> out;
    for (const auto& path : manager_->Sensors()) {
        const std::string& p = path;
        out.push_back(p.substr(p.rfind('/') + 1));
    }
    return out;
}

void Client::check_sensors(const std::vector<std::string>& names) {
    auto known = sensor_names();
    std::string unknown;
    for (const auto& n : names)
        if (std::find(known.begin(), known.end(), n) == known.end()) unknown += (unknown.empty() ? "" : ", ") + n;
    if (unknown.empty()) return;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : " ") + k;
    throw CommandError{1, "no sensor named " + unknown + " (configured: " + list + ")"};
}

void Client::start_event_loop() {
    if (loop_running_) return;
    connection_->enterEventLoopAsync();
    loop_running_ = true;
}

int run_online(const char* command, const std::function<int()>& body) {
    try {
        return body();
    } catch (const CommandError& e) {
        std::cerr << "magcalctl " << command << ": " << e.message << "\n";
        return e.code;
    } catch (const sdbus::Error& e) {
        std::cerr << "magcalctl " << command << ": " << describe(e) << "\n";
        return 1;
    } catch (const CLI::Error&) {
        throw;
    } catch (const std::exception& e) {
        std::cerr << "magcalctl " << command << ": " << e.what() << "\n";
        return 1;
    }
}

void exit_with(int rc) {
    if (rc != 0) throw CLI::RuntimeError(rc);
}

void install_interrupt_handler() {
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

bool interrupted() { return g_interrupted.load(); }

double get_double(const Props& p, const std::string& key, double fallback) {
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<double>()) return fallback;
    return it->second.get<double>();
}
std::string get_string(const Props& p, const std::string& key, const std::string& fallback) {
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<std::string>()) return fallback;
    return it->second.get<std::string>();
}
std::vector<std::string> get_strings(const Props& p, const std::string& key) {
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<std::vector<std::string>>()) return {};
    return it->second.get<std::vector<std::string>>();
}
std::vector<double> get_doubles(const Props& p, const std::string& key) {
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<std::vector<double>>()) return {};
    return it->second.get<std::vector<double>>();
}
uint64_t get_u64(const Props& p, const std::string& key, uint64_t fallback) {
    auto it = p.find(key);
    if (it == p.end()) return fallback;
    if (it->second.containsValueOfType<uint64_t>()) return it->second.get<uint64_t>();
    if (it->second.containsValueOfType<uint32_t>()) return it->second.get<uint32_t>();
    return fallback;
}
int get_int(const Props& p, const std::string& key, int fallback) {
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<int32_t>()) return fallback;
    return it->second.get<int32_t>();
}
bool get_bool(const Props& p, const std::string& key, bool fallback) {
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<bool>()) return fallback;
    return it->second.get<bool>();
}
std::vector<double> get_triple(const Props& p, const std::string& key) {
    using T = sdbus::Struct<double, double, double>;
    auto it = p.find(key);
    double nan = std::numeric_limits<double>::quiet_NaN();
    if (it == p.end() || !it->second.containsValueOfType<T>()) return {nan, nan, nan};
    T t = it->second.get<T>();
    return {std::get<0>(t), std::get<1>(t), std::get<2>(t)};
}

bool stdout_is_terminal() { return ::isatty(STDOUT_FILENO) == 1; }

std::string num(double v, int decimals) {
    if (!std::isfinite(v)) return "-";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

}  // namespace magcald::ctl
