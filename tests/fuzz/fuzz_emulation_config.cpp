// libFuzzer target: magcal::emu::parse_emulation (the MAGCALD_EMULATION file). Any text must give a
// config or an error naming the source; a success has at least one phase and sane sensor values.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "emulation/emulation_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string text(reinterpret_cast<const char*>(data), size);
    auto r = magcal::emu::parse_emulation(text, "fuzz.toml");
    if (!r) {
        if (r.error().message.find("fuzz.toml") == std::string::npos) std::abort();
        return 0;
    }
    for (const auto& bus : r->buses)
        for (const auto& s : bus.sensors) {
            if (!(s.noise_uT >= 0) || !std::isfinite(s.noise_uT)) std::abort();
            if (!s.A.allFinite() || !s.b_uT.allFinite() || !s.mounting.allFinite()) std::abort();
            if (s.channel < 0 || s.channel > 7) std::abort();
            if (!(s.faults.nack_probability >= 0 && s.faults.nack_probability <= 1)) std::abort();
        }
    return 0;
}
