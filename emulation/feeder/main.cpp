// magcald-stub-feeder [--emulation FILE] [--device /dev/i2c-N] [--start-at S] [--tick-hz HZ] [--log-every S]
// Plays the chips of an emulation file into the kernel's i2c-stub (emulation/stub_feeder.hpp) until
// SIGTERM or SIGINT: the platform turns along the file's trajectory (repeating), each chip model
// follows the configuration written into the stub and writes its measurements back. --start-at S starts
// the trajectory S seconds in (e.g. at the level turns after the sweep). Load the stub first with the
// file's addresses, e.g. `modprobe i2c-stub chip_addr=0x0d,0x1e,0x1f,0x70`.
// Exit codes: 0 stopped by a signal, 1 the file or the device could not be used, 2 usage.
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>

#include "emulation/field_resolution.hpp"
#include "emulation/stub_feeder.hpp"
#include "linux_stub.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double monotonic_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int fail(const std::string& what) {
    std::fprintf(stderr, "magcald-stub-feeder: %s\n", what.c_str());
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace magcal::emu;
    CLI::App app{"Plays emulated magnetometers into the kernel's i2c-stub registers"};
    std::string emulation = "/usr/share/magcald-emulation/i2c-stub.toml";
    std::string device;
    double tick_hz = 200, log_every_s = 10, start_at_s = 0;
    app.add_option("--emulation", emulation, "emulation file (config/emulation.md)")->capture_default_str();
    app.add_option("--device", device, "the stub's /dev/i2c-N (default: the adapter named \"SMBus stub driver\")");
    app.add_option("--start-at", start_at_s, "seconds into the trajectory to start at")->check(CLI::Range(0.0, 1e6));
    app.add_option("--tick-hz", tick_hz, "passes over the chips per second")->capture_default_str()->check(CLI::Range(1.0, 2000.0));
    app.add_option("--log-every", log_every_s, "seconds between progress lines (0: none)")->capture_default_str()->check(CLI::Range(0.0, 3600.0));
    CLI11_PARSE(app, argc, argv);

    std::ifstream in(emulation);
    if (!in) return fail("cannot read " + emulation);
    std::stringstream text;
    text << in.rdbuf();
    auto cfg = parse_emulation(text.str(), emulation);
    if (!cfg) return fail(cfg.error().message);
    if (auto st = resolve_field(cfg.value()); !st) return fail(st.error().message);
    if (device.empty()) device = LinuxStub::find_stub_device();
    if (device.empty()) return fail("no adapter named \"SMBus stub driver\" (modprobe i2c-stub chip_addr=...), and no --device");
    auto stub = LinuxStub::open(device);
    if (!stub) return fail(stub.error().message);
    auto feeder = StubFeeder::create(cfg.value(), *stub.value());
    if (!feeder) return fail(feeder.error().message);
    StubFeeder& f = *feeder.value();

    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    const double t0 = monotonic_s() - start_at_s;
    const int powered = f.power_on_blank_chips(start_at_s);
    std::printf("magcald-stub-feeder: %s on %s, field (%.1f, %.1f, %.1f) uT NED, trajectory repeats every %.0f s, %d chip(s) powered on:",
                emulation.c_str(), device.c_str(), cfg.value().field_ned_uT.x(), cfg.value().field_ned_uT.y(),
                cfg.value().field_ned_uT.z(), f.cycle_length_s(), powered);
    for (const auto& s : f.stats()) std::printf(" %s=%s@0x%02x", s.name.c_str(), s.chip.c_str(), s.address);
    std::printf("\n");
    std::fflush(stdout);

    const double period = 1.0 / tick_hz;
    double next = start_at_s, next_log = start_at_s + log_every_s;
    while (!g_stop) {
        const double t = monotonic_s() - t0;
        f.tick(t);
        if (log_every_s > 0 && t >= next_log) {
            next_log += log_every_s;
            std::printf("t %.0f s (cycle %.1f s):", t, f.cycle_length_s() > 0 ? std::fmod(t, f.cycle_length_s()) : t);
            for (const auto& s : f.stats())
                std::printf(" %s %llu samples %llu configs %llu errors;", s.name.c_str(), static_cast<unsigned long long>(s.samples),
                            static_cast<unsigned long long>(s.config_changes), static_cast<unsigned long long>(s.errors));
            std::printf("\n");
            std::fflush(stdout);
        }
        next += period;
        const double wait = next - (monotonic_s() - t0);
        if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
        else next = monotonic_s() - t0;   // fell behind (a loaded VM): no burst of catch-up ticks
    }
    return 0;
}
