#pragma once
// Emulated hardware for daemon tests: a rigid platform with sensors behind TCA9548A muxes on emulated
// root buses (emulation), turning along a sweep in real time, and a BusFactory that answers their paths.
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "core/acquisition.hpp"
#include "core/config.hpp"
#include "emulation/emulation_config.hpp"
#include "emulation/hardware.hpp"
#include "emulation/platform.hpp"
#include "emulation/simulator.hpp"

namespace magcald::test {

inline const double kHm = magcal::Vec3(16.5, 4.0, 52.9).norm();   // |field| of the emulated paper platform, µT

class EmulatedBusFactory final : public BusFactory {
public:
    explicit EmulatedBusFactory(magcal::io::BusRegistry::Opener opener) : opener_(std::move(opener)) {}
    magcal::Result<std::shared_ptr<magcal::io::I2cBus>> open(const std::string& device) override {
        ++opens;
        return opener_(device);
    }
    std::atomic<int> opens{0};   // worker threads open buses concurrently

private:
    magcal::io::BusRegistry::Opener opener_;
};

struct EmulatedRig {
    // The chip's mode as the HMC58xx's mode register codes it (0 continuous, 2 idle), read under the
    // emulation's bus lock.
    int mode_of(const std::string& sensor) {
        hardware->state().lock();
        const int m = hardware->chip(sensor)->measuring() ? 0 : 2;
        hardware->state().unlock();
        return m;
    }
    // Changes a chip's faults under the emulation's bus lock (the acquisition thread reads them).
    void set_faults(const std::string& sensor, const magcal::emu::SensorFaults& f) {
        hardware->state().lock();
        hardware->chip(sensor)->set_faults(f);
        hardware->state().unlock();
    }

    magcal::emu::EmulationConfig emulation;
    std::unique_ptr<magcal::emu::Platform> platform;
    std::unique_ptr<magcal::emu::Hardware> hardware;
    std::shared_ptr<EmulatedBusFactory> factory;
    std::vector<SensorConfig> sensors;   // matching daemon config, names s00.., rate 50 Hz

    // n sensors on /dev/i2c-1 behind 0x70 (channels 0-5) and 0x71 (channels 0-5), like the paper
    // platform. Sensor 3 gets the paper's screw distortion (Table 3), the others the void one (Table 2).
    // With buses = 2 the odd-numbered sensors sit on /dev/i2c-2 instead (same mux addresses).
    static std::unique_ptr<EmulatedRig> paper_like(int n, magcal::emu::Phase::Kind motion = magcal::emu::Phase::Kind::sweep,
                                                   double rate_dps = 90, double rate_hz = 50, int buses = 1) {
        auto rig = std::make_unique<EmulatedRig>();
        magcal::emu::EmulationConfig& e = rig->emulation;
        e.source = "test";
        magcal::emu::Phase ph;
        ph.kind = motion;
        ph.rate_dps = rate_dps;
        e.phases = {ph};
        e.seed = 11;
        magcal::emu::EmulatedBus bus, bus2;
        bus.number = 1;
        bus.muxes = {0x70, 0x71};
        bus2.number = 2;
        bus2.muxes = {0x70, 0x71};
        const magcal::emu::SensorTruth voidcfg = magcal::emu::paper_void(), screw = magcal::emu::paper_screw();
        for (int i = 0; i < n; ++i) {
            magcal::emu::EmulatedSensor s;
            char name[16];
            std::snprintf(name, sizeof name, "s%02d", i);
            s.name = name;
            s.mux = static_cast<std::uint8_t>(i < 6 ? 0x70 : 0x71);
            s.channel = i % 6;
            const auto& t = i == 3 ? screw : voidcfg;
            s.A = t.A;
            s.b_uT = t.b_uT + magcal::Vec3(0.5 * i, -0.3 * i, 0.2 * i);
            s.noise_uT = 0.39;
            const bool second = buses == 2 && i % 2 == 1;
            (second ? bus2 : bus).sensors.push_back(s);
            SensorConfig c;
            c.name = name;
            c.device = second ? "/dev/i2c-2" : "/dev/i2c-1";
            c.mux = MuxConfig{*s.mux, s.channel};
            c.rate_hz = rate_hz;
            c.source = std::string("sensors.d/") + name + ".conf";
            rig->sensors.push_back(c);
        }
        e.buses = {bus};
        if (buses == 2) e.buses.push_back(bus2);
        rig->platform = std::make_unique<magcal::emu::Platform>(e);
        auto* p = rig->platform.get();
        auto hw = magcal::emu::Hardware::create(
            e, [p](std::size_t i, double t, std::uint64_t k) { return p->raw_field_uT(i, t, k); });
        if (!hw) throw std::runtime_error(hw.error().message);
        rig->hardware = std::move(hw.value());
        rig->factory = std::make_shared<EmulatedBusFactory>(rig->hardware->opener());
        return rig;
    }
};

}  // namespace magcald::test
