#pragma once
// The emulated hardware of a whole EmulationConfig: one EmulatedRootBus per [[bus]], its TCA9548A
// models and one chip model per [[bus.sensor]] (the chip table's model for its chip), all keeping their state in a SharedState block
// (cross-process when it maps a file, private otherwise). The raw field each chip measures comes
// from a callback (normally Platform::raw_field_uT), indexed by the sensor's position in the config
// (buses in order, sensors in order within a bus).
//
// In-process use (tests, benchmarks):
//     auto hw = Hardware::create(cfg, field_fn).value();   // private state
//     io::BusRegistry buses(hw->opener());                 // "/dev/i2c-N" -> emulated bus N
//     auto bus = buses.bus_for("/dev/i2c-1", io::MuxChannel{0x70, 3});
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "emulation/emulated_bus.hpp"
#include "emulation/emulation_config.hpp"
#include "emulation/platform.hpp"
#include "emulation/shared_state.hpp"
#include "io/bus_registry.hpp"

namespace magcal::emu {

using RawFieldFn = std::function<Vec3(std::size_t sensor_index, double t_s, std::uint64_t sample_index)>;

class Hardware {
public:
    // state == nullptr: a private state block. A fresh state (new or re-initialised) is powered on.
    // Errors: "emulation_config" with the sensor and the problem (unknown chip, mux not on the bus, ...).
    static Result<std::unique_ptr<Hardware>> create(const EmulationConfig& cfg, RawFieldFn field,
                                                    std::unique_ptr<SharedState> state = nullptr);
    static std::size_t mux_count(const EmulationConfig& cfg);
    static std::size_t chip_count(const EmulationConfig& cfg);
    // 1 for "/dev/i2c-1" or "/dev/i2c/1"; empty for any other path.
    static std::optional<int> bus_number_from_path(std::string_view path);

    EmulatedRootBus* bus(int number);
    std::shared_ptr<EmulatedRootBus> shared_bus(int number);
    ChipModel* chip(std::string_view sensor_name);
    ChipModel* chip(std::size_t sensor_index);
    const std::vector<std::string>& sensor_names() const { return names_; }
    // Every chip's thermometer reads this (Platform::temperature_c); unset: 25 °C.
    void set_temperature_source(const std::function<double()>& fn);
    io::BusRegistry::Opener opener();           // for io::BusRegistry, answers the emulated paths

    SharedState& state() { return *state_; }
    double now_s() const { return state_->now_s(); }

private:
    Hardware() = default;
    std::unique_ptr<SharedState> state_;
    RawFieldFn field_;
    std::vector<std::unique_ptr<ChipModel>> chips_;
    std::vector<std::string> names_;
    std::vector<std::shared_ptr<EmulatedRootBus>> buses_;
};

// Everything an emulation file describes, ready to answer bus transactions: what the preload library
// (and any in-process user of an emulation file) builds from MAGCALD_EMULATION.
struct EmulatedWorld {
    std::unique_ptr<Platform> platform;
    std::unique_ptr<Hardware> hardware;
};
// toml_text: the emulation file's content; source_name: its name for messages; state_path: the shared
// state file ("" = process-private state). A platform.location is evaluated with the WMM
// (field_resolution.hpp); field_ned_uT is then only the fallback when no model file is found.
Result<EmulatedWorld> build_emulated_world(const std::string& toml_text, const std::string& source_name,
                                           const std::string& state_path);

}  // namespace magcal::emu
