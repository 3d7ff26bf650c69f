#pragma once
// magcald's configuration as plain, validated structs. Sources: DIR/magcald.conf (global) and
// DIR/sensors.d/*.conf (one sensor per file), TOML, parsed with toml++. Every key is documented in
// config/README.md. Every problem is a ConfigMessage that names the file, line and key and says what
// is expected, e.g. "sensors.d/s03.conf:7: rate_hz: expected one of 0.5, 1, 2, 5, 10, 20, 50 (got 100)".
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/types.hpp"
#include "config_message.hpp"   // ConfigMessage: file (relative to the config directory), line, key, text
#include "io/chips.hpp"

namespace magcald {

struct LocationConfig {
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double alt_m = 0.0;
};

struct MagneticModelConfig {
    std::string name = "wmm2025";
    std::string path;  // directory holding the model files; empty = installed/build-tree search
};

struct DbusConfig {
    std::string bus = "system";  // "system" | "session" | a D-Bus address ("unix:path=/tmp/bus")
};

struct DaemonConfig {
    std::string state_dir = "/var/lib/magcald";   // unless magcald.conf sets it: $STATE_DIRECTORY (systemd's StateDirectory=) when set
    bool state_dir_set = false;                    // state_dir was given in magcald.conf
    std::string log_level = "info";      // trace | debug | info | warn | error | critical | off
    std::string control_group = "magcal";  // may start/cancel/accept/reset; root always may
};

struct CalibrationConfig {
    bool auto_accept = false;
    double timeout_s = 180.0;            // a sweep that has not met its thresholds by then fails
    int min_samples = 300;               // per sensor, after spacing (als.md §7 row 1: N >= 300-500)
    double min_coverage = 0.80;          // fraction of sphere cells holding a sample (0..1)
    double min_spacing_deg = 2.0;        // a sample closer than this to the last kept one is skipped
    int max_samples = 5000;              // retained per sensor for the outlier refit (bounded memory)
    double outlier_sigma = 5.0;          // drop |‖h‖ − Hm| > k σ̂ and refit (als.md §7 row 2)
    int history = 5;                     // calibrations kept per sensor for rollback
    bool apply_alignment = true;         // apply the inter-sensor alignment to the platform vectors
    // In-use learning of a moved hard iron (lib/fit/inuse_monitor.hpp): "off" (monitor only),
    // "suggest" (expose Sensor1.LearnedBias, wait for Manager1.AcceptLearned) or "apply" (store it).
    std::string learn = "suggest";
};

struct AcquisitionConfig {
    int fault_after_errors = 3;            // consecutive failed reads that make a sensor faulted
    double retry_initial_s = 0.1;        // first re-initialisation delay of a faulted sensor ...
    double retry_max_s = 4.0;            // ... doubling up to this
    int stuck_after_samples = 0;         // identical samples in a row that count as stuck (0 = driver default, 25)
    int realtime_priority = 10;          // SCHED_FIFO priority of the bus workers, 1..99; 0 = ordinary scheduling
    friend bool operator==(const AcquisitionConfig&, const AcquisitionConfig&) = default;
};

struct MuxConfig {
    std::uint8_t address = 0x70;  // TCA9548A 0x70..0x77
    int channel = 0;              // 0..7
};

// How a sensor is read: our driver on an I2C bus, or the kernel's IIO driver through sysfs.
enum class SensorBackend { i2c, iio };

struct SensorConfig {
    std::string name;                 // [A-Za-z0-9_]+, used in D-Bus object paths
    SensorBackend backend = SensorBackend::i2c;   // config key backend = "i2c" | "iio"
    std::string iio_device;           // backend "iio": "/sys/bus/iio/devices/iio:deviceN"
    std::optional<double> iio_scale;  // backend "iio": µT per count instead of the kernel's scale (and its quirk)
    std::string device;               // root bus, "/dev/i2c-1" (backend "iio": iio_device)
    std::optional<MuxConfig> mux;     // empty = chip directly on the bus
    std::string chip = "hmc5843";     // a name of io::chip_table(): hmc5843 | hmc5883l | hmc5983 | qmc5883l ("iio" for backend "iio")
    std::uint8_t address = 0x1e;      // default: the chip's
    int gain = 1;                     // HMC58xx: GN index 0..7 (hardware.md §1.7)
    int range_gauss = 8;              // QMC5883L: 2 | 8
    int oversampling = 512;           // QMC5883L: 512 | 256 | 128 | 64
    double rate_hz = 10.0;            // one of the chip's output rates (hardware.md §1.5)
    magcal::Mat3 mounting = magcal::Mat3::Identity();  // sensor -> platform rotation
    bool enabled = true;
    bool always_on = false;           // keep measuring when nobody streams and no sweep runs
    std::string source;               // "sensors.d/s00.conf", for messages

    // The identity that two sensors must not share: "/dev/i2c-1 mux 0x70 ch 0 addr 0x1e".
    std::string location() const;
    magcal::io::ChipSettings chip_settings() const;   // what the chip's driver is given
};

struct Config {
    std::optional<LocationConfig> location;   // either a location ...
    std::optional<double> field_norm_uT;      // ... or a fixed field norm ([field] norm_uT); never both
    MagneticModelConfig magnetic_model;
    DbusConfig dbus;
    DaemonConfig daemon;
    CalibrationConfig calibration;
    AcquisitionConfig acquisition;
    std::vector<SensorConfig> sensors;        // sorted by name
    std::filesystem::path directory;          // where it was read from

    const SensorConfig* find(const std::string& name) const;
};

struct ConfigLoad {
    Config config;                        // meaningful only when ok()
    std::vector<ConfigMessage> errors;
    bool global_missing = false;          // DIR/magcald.conf does not exist: built-in defaults for every global key
    bool ok() const { return errors.empty(); }
    std::string summary() const;          // all messages, one per line
};

// Reads DIR/magcald.conf and DIR/sensors.d/*.conf. A missing sensors.d is an error (no sensors).
// `state_directory`: the value of $STATE_DIRECTORY (systemd's StateDirectory=; the first of a
// colon-separated list), the state directory when magcald.conf gives no daemon.state_dir; nullptr or
// empty = the built-in default. Without the argument the process environment is read.
ConfigLoad load_config(const std::filesystem::path& dir);
ConfigLoad load_config(const std::filesystem::path& dir, const char* state_directory);

// For `magcald --check-config`: every message, empty when the configuration is valid. Beyond
// load_config() it also checks that the magnetic model a [location] needs can be found.
std::vector<std::string> check_config(const std::filesystem::path& dir);

// The same validation on texts already in memory (also the fuzz target). `sensor_files` holds
// (name for messages, text) pairs, e.g. {"sensors.d/s00.conf", "..."}.
ConfigLoad parse_config(const std::string& global_text, const std::string& global_name,
                        const std::vector<std::pair<std::string, std::string>>& sensor_files);

// What a reload changes, sensor by sensor (names). `restart_all` when a global setting that the
// running daemon cannot change in place differs (dbus.bus).
struct ConfigDiff {
    std::vector<std::string> added;
    std::vector<std::string> removed;
    std::vector<std::string> changed;     // hardware or mounting settings differ
    bool globals_changed = false;         // location, field, model, calibration, daemon.log_level...
    bool bus_changed = false;             // dbus.bus: needs a restart, not applied by reload
    bool empty() const { return added.empty() && removed.empty() && changed.empty() && !globals_changed && !bus_changed; }
};
ConfigDiff diff(const Config& before, const Config& after);

// The settings a sensor is read with (backend, bus, mux, chip, address, gain, range, oversampling, rate,
// enabled, always_on): what the acquisition compares to keep a worker or open the sensor anew. Not
// the name, nor the mounting (applied after the read).
bool same_reading(const SensorConfig& a, const SensorConfig& b);
// same_reading() and the same mounting: what a reload reports as a changed sensor.
bool same_sensor(const SensorConfig& a, const SensorConfig& b);

// One name per I2C bus for comparisons: "//" and "/./" collapse (lexically), and udev's "/dev/i2c/N" is
// "/dev/i2c-N". Two sensors whose device paths have the same key, or name the same character device
// (st_rdev, where both exist), are on one bus: the configuration must spell it once.
std::string bus_path_key(const std::string& device);

// The chip's selectable output rates (io::chip_table()), for messages and validation; empty for an unknown chip.
std::vector<double> allowed_rates_hz(const std::string& chip);

}  // namespace magcald
