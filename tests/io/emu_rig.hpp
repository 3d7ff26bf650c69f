#pragma once
// A test rig: emulated hardware in-process on a manual clock, with a field whose every value is
// known. Bus 1: TCA9548A 0x70 with HMC5843s on channels 0..7 (s00..s07) and 0x71 with channels 0..3
// (s08..s11); bus 2: one HMC5883L directly on the bus (d00). ThermoRig: the chips with thermometers.
#include <memory>

#include "emulation/hardware.hpp"
#include "io/bus_registry.hpp"
#include "io/clock.hpp"

namespace magcal::rig {

// Sensor i sees (20 + i, −10 − i, 40 + 0.5 i) µT plus a small wobble of the sample index, so
// consecutive samples differ by whole counts (not "stuck").
inline Vec3 rig_field(std::size_t i, std::uint64_t n) {
    const double w = 0.2 * static_cast<double>(n % 5);
    return Vec3(20.0 + static_cast<double>(i) + w, -10.0 - static_cast<double>(i), 40.0 + 0.5 * static_cast<double>(i) - w);
}

inline emu::EmulationConfig rig_config() {
    emu::EmulationConfig cfg;
    cfg.source = "rig";
    emu::EmulatedBus b1;
    b1.number = 1;
    b1.muxes = {0x70, 0x71};
    for (int i = 0; i < 12; ++i) {
        emu::EmulatedSensor s;
        s.name = (i < 10 ? "s0" : "s") + std::to_string(i);
        s.mux = static_cast<std::uint8_t>(i < 8 ? 0x70 : 0x71);
        s.channel = i < 8 ? i : i - 8;
        b1.sensors.push_back(s);
    }
    emu::EmulatedBus b2;
    b2.number = 2;
    emu::EmulatedSensor d;
    d.name = "d00";
    d.chip = "hmc5883l";
    b2.sensors.push_back(d);
    cfg.buses = {b1, b2};
    return cfg;
}

struct Rig {
    double t = 1.0;   // platform seconds (manual)
    std::unique_ptr<emu::Hardware> hw;
    std::unique_ptr<io::BusRegistry> buses;
    std::function<Vec3(std::size_t, double, std::uint64_t)> field = [](std::size_t i, double, std::uint64_t n) {
        return rig_field(i, n);
    };

    Rig(const Rig&) = delete;   // the callbacks capture this
    Rig& operator=(const Rig&) = delete;
    explicit Rig(emu::EmulationConfig cfg = rig_config()) {
        auto state = emu::SharedState::create_private(emu::Hardware::mux_count(cfg), emu::Hardware::chip_count(cfg));
        state->set_clock([this] { return t; });
        hw = std::move(emu::Hardware::create(cfg, [this](std::size_t i, double ts, std::uint64_t n) { return field(i, ts, n); },
                                             std::move(state)).value());
        buses = std::make_unique<io::BusRegistry>(hw->opener());
    }
    io::DriverClock clock() {
        return io::DriverClock{[this] { return t; }, [this](double s) { t += s; }};
    }
    std::shared_ptr<io::I2cBus> channel(std::uint8_t mux, int ch) {
        return buses->bus_for("/dev/i2c-1", io::MuxChannel{mux, ch}).value();
    }
    std::shared_ptr<io::I2cBus> sensor_bus(int i) {
        return i < 8 ? channel(0x70, i) : channel(0x71, i - 8);
    }
    emu::EmulatedRootBus& raw(int bus = 1) { return *hw->bus(bus); }
};

// The thermometer rig: bus 2 an HMC5983 "h" (0x1e), bus 3 a QMC5883L "q" (0x0d) and, with_hmc5883l,
// bus 4 an HMC5883L "l" (no thermometer), each directly on its bus; the chips read `celsius`.
inline emu::EmulationConfig thermo_config(bool with_hmc5883l) {
    emu::EmulationConfig cfg;
    cfg.source = "thermo";
    auto bus = [&cfg](int number, const char* name, const char* chip, std::uint8_t address) {
        emu::EmulatedSensor s;
        s.name = name;
        s.chip = chip;
        s.address = address;
        emu::EmulatedBus b;
        b.number = number;
        b.sensors = {s};
        cfg.buses.push_back(b);
    };
    bus(2, "h", "hmc5983", 0x1e);
    bus(3, "q", "qmc5883l", 0x0d);
    if (with_hmc5883l) bus(4, "l", "hmc5883l", 0x1e);
    return cfg;
}

struct ThermoRig {
    Rig rig;
    double celsius = 25.0;
    explicit ThermoRig(bool with_hmc5883l = true) : rig(thermo_config(with_hmc5883l)) {
        rig.hw->set_temperature_source([this] { return celsius; });
    }
    ThermoRig(const ThermoRig&) = delete;   // the temperature source captures this
    ThermoRig& operator=(const ThermoRig&) = delete;
};

}  // namespace magcal::rig
