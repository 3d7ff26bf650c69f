// libFuzzer target: magcald::parse_calibration_file (STATE_DIR/<sensor>.json). Any bytes give a
// SensorFile or Error{"corrupt"}; a parsed file serializes and parses again to the same text
// (serialize o parse is idempotent), so nothing accepted is lost by the next write.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "core/store.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string_view text(reinterpret_cast<const char*>(data), size);
    auto r = magcald::parse_calibration_file(text);
    if (!r) {
        if (r.error().code != "corrupt") std::abort();
        return 0;
    }
    const std::string once = magcald::serialize_calibration_file(*r);
    auto again = magcald::parse_calibration_file(once);
    if (!again) std::abort();   // we must be able to read what we wrote
    if (magcald::serialize_calibration_file(*again) != once) std::abort();
    if (r->current && !r->current->calibration.correction.allFinite()) std::abort();
    return 0;
}
