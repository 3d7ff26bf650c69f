#pragma once
// The emulation the LD_PRELOAD library answers from, parsed again by a test program for the truth
// (i2c_linux_bus_preload.cpp, i2c_smbus_preload.cpp). Run through ctest: it sets LD_PRELOAD,
// MAGCALD_EMULATION and MAGCALD_EMULATION_STATE. Constructing one starts a fresh emulated world.
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "emulation/platform.hpp"

namespace magcal::test {

inline double preload_mono_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct PreloadEmulation {
    emu::EmulationConfig cfg;
    std::unique_ptr<emu::Platform> platform;
    double t0 = 0;   // CLOCK_MONOTONIC just before the first open: ≤ the emulation's epoch
    PreloadEmulation() {
        const char* path = std::getenv("MAGCALD_EMULATION");
        const char* state = std::getenv("MAGCALD_EMULATION_STATE");
        if (!path || !state || !std::getenv("LD_PRELOAD")) {
            ADD_FAILURE() << "run me through ctest: LD_PRELOAD, MAGCALD_EMULATION and MAGCALD_EMULATION_STATE must be set";
            return;
        }
        std::ifstream in(path);
        std::stringstream ss;
        ss << in.rdbuf();
        auto c = emu::parse_emulation(ss.str(), path);
        EXPECT_TRUE(c.ok()) << c.error().message;
        if (!c) return;
        cfg = c.value();
        platform = std::make_unique<emu::Platform>(cfg);
        ::unlink(state);   // a fresh emulated world: its clock starts at our first open
        t0 = preload_mono_s();
    }
    double t() const { return preload_mono_s() - t0; }
};

}  // namespace magcal::test
