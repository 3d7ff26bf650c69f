#pragma once
// The numbers of an IIO magnetometer's sysfs files, parsed strictly: what the kernel prints and
// nothing else, so that a forged or broken file (nan, inf, 1e300, 0x1p8, a scale of 0 or −0.001)
// faults the sensor instead of becoming a measurement.
//   in_magn_<axis>_raw: "%d" — an optional '-' and decimal digits, within ±raw_limit (the chip's ADC).
//   in_magn[_<axis>]_scale: IIO_VAL_INT_PLUS_MICRO/NANO, FRACTIONAL ("0.000007692", "1.000000", "2"):
//     decimal digits with an optional fraction; no sign, exponent, hex, nan or inf.
// The scale's physical range (µT per count, after the driver quirk): kMinMicroteslaPerCount to
// kMaxMicroteslaPerCount. Why: the finest IIO magnetometer resolves about 0.013 µT per count (PNI RM3100,
// 24-bit), the coarsest about 0.6 µT (AK8975/AK09911; HMC5843 at its widest gain 0.36 µT), so 1e-4 to
// 1e3 leaves two decades below and three above every real chip while refusing 0, denormals and 1e308,
// whose products with a raw count are not fields (1e3 µT/count puts ±2 T on a 12-bit ADC).
#include <cstdint>
#include <string>
#include <string_view>

#include "common/result.hpp"

namespace magcal::io {

inline constexpr double kMinMicroteslaPerCount = 1e-4;
inline constexpr double kMaxMicroteslaPerCount = 1e3;
// An IIO magnetometer's raw values for a chip the quirk table does not know: the widest ADC among
// the kernel's magnetometer drivers is 24 bits (rm3100), so |raw| ≤ 2^24 leaves it a factor 2.
inline constexpr std::int32_t kDefaultIioRawLimit = 1 << 24;

// `file` names the value in messages ("…/iio:device0/in_magn_x_raw"). Error code "io".
Result<std::int32_t> parse_iio_raw(std::string_view text, std::int32_t raw_limit, const std::string& file);
Result<double> parse_iio_scale(std::string_view text, const std::string& file);

// Known departures of kernel IIO drivers from the ABI, keyed by the device's `name` attribute.
struct IioQuirk {
    std::string_view name;
    // Multiplies in_magn_scale when the kernel's scale is below applies_below_gauss_per_count (so a
    // kernel that one day reports the ABI's Gauss is taken as it is).
    double scale_factor = 1.0;
    double applies_below_gauss_per_count = 0.0;
    std::int32_t raw_limit = kDefaultIioRawLimit;   // |raw| beyond this is not a reading of this chip
    std::string_view why;
};
// nullptr for a driver without quirks.
const IioQuirk* find_iio_quirk(std::string_view device_name);

}  // namespace magcal::io
