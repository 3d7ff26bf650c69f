// One acquisition cycle of twelve HMC5843 behind two TCA9548A (8 + 4) through the bus layer
// (RootBus channel views -> driver burst reads) on the emulated hardware, as the daemon does it.
// CPU time per cycle; items/s = sensor reads per second (per-read time = 1 / that).
//   BM_Cycle12_InProcess   : emulated root bus in this process (register models + platform model)
//   BM_Read_SameChannel    : one sensor again and again (no select: one transfer per read)
//   BM_Cycle12_LinuxI2cBus : LinuxI2cBus on /dev/i2c-1 through the LD_PRELOAD library (ioctl
//                            interposition, shared-memory state); only when run with
//                            LD_PRELOAD=.../libmagcald-emu-preload.so MAGCALD_EMULATION=paper-platform.toml
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <memory>

#include "emulation/hardware.hpp"
#include "emulation/platform.hpp"
#include "io/bus_registry.hpp"
#include "io/hmc58xx.hpp"

using namespace magcal;

namespace {

emu::EmulationConfig twelve_sensor_platform() {
    emu::EmulationConfig cfg;
    cfg.source = "bench";
    emu::Phase sweep;
    sweep.kind = emu::Phase::Kind::sweep;
    sweep.rate_dps = 60;
    cfg.phases = {sweep};
    emu::EmulatedBus b;
    b.number = 1;
    b.muxes = {0x70, 0x71};
    for (int i = 0; i < 12; ++i) {
        emu::EmulatedSensor s;
        s.name = "s" + std::to_string(i);
        s.mux = static_cast<std::uint8_t>(i < 8 ? 0x70 : 0x71);
        s.channel = i < 8 ? i : i - 8;
        s.b_uT = Vec3(1.0 * i, -0.5 * i, 2.0);
        s.noise_uT = 0.39;
        b.sensors.push_back(s);
    }
    cfg.buses = {b};
    return cfg;
}

struct Stack {
    std::unique_ptr<emu::Platform> platform;
    std::unique_ptr<emu::Hardware> hw;
    std::unique_ptr<io::BusRegistry> buses;
    std::vector<std::unique_ptr<io::Hmc58xx>> chips;

    // In process: the emulated hardware of cfg here. Otherwise LinuxI2cBus on the buses of cfg (the
    // LD_PRELOAD library answers them from the same file).
    Stack(const emu::EmulationConfig& cfg, bool emulated_in_process) {
        if (emulated_in_process) {
            platform = std::make_unique<emu::Platform>(cfg);
            const emu::Platform* p = platform.get();
            hw = std::move(emu::Hardware::create(cfg, [p](std::size_t i, double t, std::uint64_t n) {
                               return p->raw_field_uT(i, t, n);
                           }).value());
            buses = std::make_unique<io::BusRegistry>(hw->opener());
        } else {
            buses = std::make_unique<io::BusRegistry>();   // LinuxI2cBus on /dev/i2c-1
        }
        io::HmcConfig c;
        c.rate_hz = 50;
        c.stuck_threshold = 1 << 30;   // the benchmark reads faster than the chips measure
        for (const auto& b : cfg.buses)
            for (const auto& sensor : b.sensors) {
                std::optional<io::MuxChannel> mux;
                if (sensor.mux) mux = io::MuxChannel{*sensor.mux, sensor.channel};
                auto bus = buses->bus_for("/dev/i2c-" + std::to_string(b.number), mux);
                if (!bus) throw std::runtime_error(bus.error().message);
                chips.push_back(std::make_unique<io::Hmc58xx>(bus.value(), c));
                if (auto st = chips.back()->init(); !st) throw std::runtime_error(st.error().message);
            }
        for (auto& chip : chips) (void)chip->read();   // the first read also verifies the configuration
    }
};

void cycle(benchmark::State& state, Stack& stack) {
    std::uint64_t errors = 0;
    for (auto _ : state) {
        for (auto& chip : stack.chips) {
            auto r = chip->read();
            errors += !r.ok();
            benchmark::DoNotOptimize(r);
        }
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(stack.chips.size()));
    state.counters["errors"] = static_cast<double>(errors);
}

void BM_Cycle12_InProcess(benchmark::State& state) {
    Stack stack(twelve_sensor_platform(), true);
    const auto before = stack.hw->bus(1)->transactions();
    cycle(state, stack);
    state.counters["transfers_per_cycle"] =
        static_cast<double>(stack.hw->bus(1)->transactions() - before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Cycle12_InProcess);

void BM_Read_SameChannel(benchmark::State& state) {
    Stack stack(twelve_sensor_platform(), true);
    auto& chip = *stack.chips[3];
    for (auto _ : state) {
        auto r = chip.read();
        benchmark::DoNotOptimize(r);
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Read_SameChannel);

emu::EmulationConfig emulation_file() {
    std::ifstream in(std::getenv("MAGCALD_EMULATION"));
    std::stringstream text;
    text << in.rdbuf();
    auto cfg = emu::parse_emulation(text.str(), std::getenv("MAGCALD_EMULATION"));
    if (!cfg) throw std::runtime_error(cfg.error().message);
    return cfg.value();
}

void BM_Cycle12_LinuxI2cBus(benchmark::State& state) {
    Stack stack(emulation_file(), false);
    cycle(state, stack);
}

const bool registered = [] {
    if (std::getenv("MAGCALD_EMULATION") && std::getenv("LD_PRELOAD")) BENCHMARK(BM_Cycle12_LinuxI2cBus);
    return true;
}();

}  // namespace
