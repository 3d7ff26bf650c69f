#pragma once
// The D-Bus client side of magcalctl's online subcommands (status, watch, calibrate, accept, ...):
// connection by --bus, the generated proxies (dbus/org.magcald.*.xml), property access, error reporting.
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <sdbus-c++/sdbus-c++.h>

#include "manager1-proxy.h"
#include "names.hpp"
#include "sensor1-proxy.h"

namespace magcald::ctl {

// The bus to reach magcald on: magcalctl's global --bus (commands.hpp), "system" by default.
const std::string& bus_option();

// A failure to report as one line on stderr and exit code `code`.
struct CommandError {
    int code = 1;
    std::string message;
};

using SampleEntry = sdbus::Struct<std::string, uint64_t, sdbus::Struct<double, double, double>,
                                  sdbus::Struct<double, double, double>, double, uint32_t>;
using Props = std::map<std::string, sdbus::Variant>;

class ManagerProxy final : public sdbus::ProxyInterfaces<org::magcald::Manager1_proxy, sdbus::Properties_proxy> {
public:
    using SamplesHandler = std::function<void(uint64_t time_us, const std::vector<SampleEntry>& samples,
                                              double heading, double true_heading, double accuracy)>;
    ManagerProxy(sdbus::IConnection& connection);
    ~ManagerProxy();
    void on_samples(SamplesHandler handler) { samples_ = std::move(handler); }

private:
    void onSamples(const uint64_t& time_us, const std::vector<SampleEntry>& samples, const double& heading,
                   const double& true_heading, const double& heading_accuracy) override;
    void onPropertiesChanged(const std::string&, const Props&, const std::vector<std::string>&) override {}
    SamplesHandler samples_;
};

class SensorProxy final : public sdbus::ProxyInterfaces<org::magcald::Sensor1_proxy, sdbus::Properties_proxy> {
public:
    SensorProxy(sdbus::IConnection& connection, const std::string& name);
    ~SensorProxy();

private:
    void onPropertiesChanged(const std::string&, const Props&, const std::vector<std::string>&) override {}
};

class Client {
public:
    explicit Client(const std::string& bus);   // throws CommandError when the bus cannot be reached
    ~Client();
    sdbus::IConnection& connection() { return *connection_; }
    ManagerProxy& manager() { return *manager_; }
    SensorProxy& sensor(const std::string& name);   // cached proxies
    Props manager_props();
    Props sensor_props(const std::string& name);
    std::vector<std::string> sensor_names();   // configured sensors, config order
    // Throws CommandError(1) naming the sensors that are not configured.
    void check_sensors(const std::vector<std::string>& names);
    // Runs the connection's event loop in a thread (needed for signals).
    void start_event_loop();

private:
    std::unique_ptr<sdbus::IConnection> connection_;
    std::unique_ptr<ManagerProxy> manager_;
    std::map<std::string, std::unique_ptr<SensorProxy>> sensors_;
    bool loop_running_ = false;
};

// Runs a subcommand body: sdbus::Error, CommandError and std::exception become one clear line on stderr
// ("magcalctl CMD: ...") and a non-zero exit code, returned.
int run_online(const char* command, const std::function<int()>& body);
// Throws CLI::RuntimeError(rc) when rc != 0 (CLI11's way of setting magcalctl's exit code).
void exit_with(int rc);

// Ctrl-C / SIGTERM while a command waits: sets interrupted() instead of killing the process.
void install_interrupt_handler();
bool interrupted();

// Property access with defaults (a daemon of another version may lack a property).
double get_double(const Props& p, const std::string& key, double fallback = std::numeric_limits<double>::quiet_NaN());
std::string get_string(const Props& p, const std::string& key, const std::string& fallback = "");
std::vector<std::string> get_strings(const Props& p, const std::string& key);
std::vector<double> get_doubles(const Props& p, const std::string& key);
uint64_t get_u64(const Props& p, const std::string& key, uint64_t fallback = 0);
bool get_bool(const Props& p, const std::string& key, bool fallback = false);
std::vector<double> get_triple(const Props& p, const std::string& key);   // (ddd) -> 3 values
int get_int(const Props& p, const std::string& key, int fallback = 0);

bool stdout_is_terminal();
// "12.3" / "nan" -> "-" formatting for tables.
std::string num(double v, int decimals = 2);

}  // namespace magcald::ctl
