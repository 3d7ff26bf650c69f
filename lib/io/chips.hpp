#pragma once
// The one table of supported magnetometer chips. The daemon's config (names, keys, rates, defaults),
// the acquisition (which driver to build) and the emulation (which register model answers) all read
// it; a chip's register facts stay in its own driver files. Adding a chip: a driver file pair
// implementing Magnetometer, its emulation model, one entry in chip_table() (chips.cpp), tests.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/clock.hpp"
#include "io/i2c_bus.hpp"
#include "io/magnetometer.hpp"

namespace magcal::io {

// Which driver and emulation model family a chip belongs to; `variant` selects within the family.
enum class ChipFamily { hmc58xx, qmc5883l };

// A sensor's chip settings as the config gives them; each chip uses the keys it has.
struct ChipSettings {
    std::uint8_t address = 0x1e;
    double rate_hz = 10.0;
    int gain = 1;               // chips with a gain index (HMC58xx: CRB GN 0..7)
    int range_gauss = 8;        // chips with a range in gauss (QMC5883L: 2 | 8)
    int oversampling = 512;     // chips with an oversampling ratio (QMC5883L: 512 | 256 | 128 | 64)
    int stuck_threshold = 25;   // identical consecutive samples that make a sample "stuck"
};

struct ChipInfo {
    std::string_view name;              // the config's chip = "..." and the emulation's
    ChipFamily family;
    int variant;                        // family-specific (HmcVariant for hmc58xx)
    std::uint8_t default_address;
    std::vector<double> rates_hz;       // selectable output rates, ascending
    double default_rate_hz;             // the chip's power-on rate
    std::vector<int> gains;             // empty: the chip has no `gain` key
    int default_gain;
    std::vector<int> ranges_gauss;      // empty: no `range_gauss` key
    int default_range_gauss;
    std::vector<int> oversampling;      // empty: no `oversampling` key
    int default_oversampling;
    // One count and the per-axis measurement range at these settings, µT (the calibration's limits).
    double (*lsb_uT)(const ChipInfo&, const ChipSettings&);
    double (*full_scale_uT)(const ChipInfo&, const ChipSettings&);
    std::unique_ptr<Magnetometer> (*make)(const ChipInfo&, std::shared_ptr<I2cBus>, const ChipSettings&, DriverClock);
};

const std::vector<ChipInfo>& chip_table();
const ChipInfo* find_chip(std::string_view name);       // nullptr when not in the table
std::vector<std::string_view> chip_names();             // table order
std::string chip_names_text();                          // "hmc5843, hmc5883l, hmc5983, qmc5883l"

// The chip's driver on `bus` (a RootBus view, an emulated bus, ...).
std::unique_ptr<Magnetometer> make_magnetometer(const ChipInfo& chip, std::shared_ptr<I2cBus> bus,
                                                const ChipSettings& settings, DriverClock clock = DriverClock::system());

}  // namespace magcal::io
