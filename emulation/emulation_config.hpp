#pragma once
// The emulation file (TOML, selected by MAGCALD_EMULATION=PATH), as plain structs. Keys are documented
// in config/emulation.md. parse_emulation() takes the file's text (lib/ reads no files it is not handed).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "common/types.hpp"
#include "emulation/trajectory.hpp"

namespace magcal::emu {

struct SensorFaults {
    double nack_probability = 0.0;   // each transaction to the chip NACKs with this probability
    double disconnect_after_s = 0;   // 0 = never; from then on the chip does not acknowledge ...
    double reconnect_after_s = 0;    // ... until this time (0 = never comes back)
    double stuck_after_s = 0;        // 0 = never; from then on the data registers stop changing
    double overflow_after_s = 0;     // 0 = never; from then on every axis reads −4096
};

struct EmulatedSensor {
    std::string name;
    std::string chip = "hmc5843";               // a name of io::chip_table()
    std::optional<std::uint8_t> mux;            // mux address; empty = directly on the bus
    int channel = 0;
    std::uint8_t address = 0x1e;                // default: the chip's
    Mat3 mounting = Mat3::Identity();           // sensor -> platform rotation
    Mat3 A = Mat3::Identity();
    Vec3 b_uT = Vec3::Zero();
    double noise_uT = 0.0;
    SensorFaults faults;
    // In-use disturbances (config/emulation.md): b_eff = b + k·I + c·(T − t0), sensor frame.
    Vec3 interference_uT_per_A = Vec3::Zero();  // k: per ampere of [platform.load]
    Vec3 tempco_uT_per_C = Vec3::Zero();        // c: per °C of [platform.temperature]
    double t0_c = 25.0;
};

// [[platform.event]]: from at_s on, sensor `sensor` has the given A and/or b (a step); with until_s the
// distortion in force before the event returns at until_s (a local disturbance).
struct DistortionEvent {
    double at_s = 0.0;
    std::optional<double> until_s;
    std::size_t sensor = 0;                     // index in file order over all buses
    std::optional<Vec3> b_uT;
    std::optional<Mat3> A;
};

// [platform.gnss]: NMEA sentences of the platform's true course and speed, sent by magcald-emu-gnss.
struct GnssConfig {
    std::string nmea_udp;                       // "HOST:PORT", empty = none
    std::string nmea_log;                       // a file receiving the sentences, empty = none
    double rate_hz = 5.0;
    double course_noise_deg = 0.3;
};

struct EmulatedBus {
    int number = 1;                             // answers /dev/i2c-N and /dev/i2c/N
    bool smbus_only = false;                    // adapter = "smbus": I2C_FUNCS as i2c-stub's, no I2C_RDWR
    std::vector<std::uint8_t> muxes;            // TCA9548A addresses on this bus
    std::vector<EmulatedSensor> sensors;
};

struct EmulationLocation {
    double lat_deg = 0, lon_deg = 0, alt_m = 0;
    std::string date;                           // YYYY-MM-DD
};

struct EmulationConfig {
    std::string source;                         // file name, for messages
    std::vector<Phase> phases;                  // one phase for a plain trajectory
    std::uint64_t seed = 7;
    Vec3 field_ned_uT{16.5, 4.0, 52.9};
    bool field_ned_given = false;               // platform.field_ned_uT was in the file (else the default above)
    std::optional<EmulationLocation> location;  // when given, the field comes from the WMM (resolved by the caller)
    std::string truth_log;                      // empty = none
    std::vector<DistortionEvent> events;        // sorted by at_s (stable: file order among equal times)
    std::optional<GnssConfig> gnss;
    std::string load_file;                      // [platform.load] file: current in A; empty = none (0 A)
    std::string temperature_file;               // [platform.temperature] file: °C; empty = none (25 °C)
    std::vector<EmulatedBus> buses;
};

// Errors name the file, line and key: "paper.toml:12: bus.sensor.noise_uT: expected a number >= 0".
Result<EmulationConfig> parse_emulation(const std::string& toml_text, const std::string& source_name);

}  // namespace magcal::emu
