#pragma once
// What the Service tests share: a daemon config for an emulated rig (emulated_platform.hpp) in which a
// 90 °/s sweep completes in seconds, the options that give the Service the rig's buses, a plausible
// calibration to import, and the event loop run until a condition holds.
#include <poll.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

#include "core/service.hpp"
#include "emulated_platform.hpp"

namespace magcald {
// gtest prints a SweepState by its name.
inline void PrintTo(SweepState s, std::ostream* os) { *os << to_string(s); }
}  // namespace magcald

namespace magcald::test {

// The rig's model field norm (the emulation's default field, no [location]), sweeps accepted after
// 150 samples at 60 % coverage, fast bus retries.
inline Config sweep_config(const EmulatedRig& rig, const std::filesystem::path& state_dir) {
    Config c;
    c.field_norm_uT = rig.emulation.field_ned_uT.norm();
    c.daemon.state_dir = state_dir.string();
    c.sensors = rig.sensors;
    c.calibration.min_samples = 150;
    c.calibration.min_coverage = 0.6;
    c.calibration.timeout_s = 60;
    c.acquisition.retry_initial_s = 0.05;
    c.acquisition.retry_max_s = 0.4;
    return c;
}

// acquire = false: no bus workers (tests of imports, resets and property logic only).
inline ServiceOptions rig_options(const EmulatedRig& rig, bool acquire = true) {
    ServiceOptions o;
    o.bus_factory = rig.factory;
    o.acquire = acquire;
    return o;
}

// A calibration that passes every import check for a field of norm hm_uT (the paper's void case).
inline magcal::Calibration plausible_calibration(double hm_uT) {
    magcal::Calibration c;
    c.bias_uT = magcal::Vec3(4.29, 44.15, -27.86);
    c.correction << 0.97, -0.02, 0.02, -0.02, 0.99, 0.01, 0.02, 0.01, 1.0;
    c.field_norm_uT = hm_uT;
    c.sigma_uT = 0.39;
    return c;
}

// "ok" or the error's code.
inline std::string status_code(const magcal::Status& st) { return st ? std::string("ok") : st.error().code; }

// Runs the loop (poll on wake_fd, process) until done(the last process() result) or limit_s (a safety
// net, not a speed test).
inline void run_service_until(Service& s, const std::function<bool(const ProcessResult&)>& done, double limit_s = 60) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
    while (std::chrono::steady_clock::now() < end) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 100);
        if (done(s.process())) return;
    }
}
inline void run_service_until(Service& s, const std::function<bool()>& done, double limit_s = 60) {
    run_service_until(s, [&](const ProcessResult&) { return done(); }, limit_s);
}

}  // namespace magcald::test
