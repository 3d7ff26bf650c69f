#pragma once
// Optional kernel path: a magnetometer bound to the kernel's IIO driver, read through sysfs
// (hardware.md §4): field = in_magn_<axis>_raw × scale, scale from in_magn_scale or the per-axis
// in_magn_<axis>_scale, in gauss per count by the ABI. Drivers that depart from the ABI are corrected
// by the quirk table keyed by the device's `name` (iio_values.hpp: the kernel's hmc5843 driver reports
// a scale 100× too small); a caller that knows better gives the scale itself (µT per count).
// Every file is read as a sysfs attribute (sysfs_attribute.hpp: bounded, non-blocking, regular files
// only) and every value parsed strictly (iio_values.hpp): a bad file is an error naming it, never a
// measurement. The sysfs root is configurable ("/sys/bus/iio/devices" on a real system, a temp dir in tests).
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "common/result.hpp"
#include "common/types.hpp"
#include "io/iio_values.hpp"

namespace magcal::io {

class IioMagnetometer {
public:
    // devices_root: the directory holding iio:deviceN; device: "iio:device0".
    // scale_uT_per_count: replaces the kernel's scale (and its quirk) for every axis; it must lie within
    // kMin/kMaxMicroteslaPerCount (an "invalid" error otherwise).
    static Result<IioMagnetometer> open(const std::string& devices_root, const std::string& device,
                                        std::optional<double> scale_uT_per_count = std::nullopt);
    // The first iio:deviceN under devices_root whose `name` is `name` (e.g. "hmc5843").
    static Result<std::string> find_by_name(const std::string& devices_root, const std::string& name);

    // Sensor frame X, Y, Z; raw (optional) receives in_magn_<axis>_raw as read.
    Result<Vec3> read_uT(std::array<std::int32_t, 3>* raw = nullptr) const;
    Status set_sampling_frequency(double hz) const;      // writes one of sampling_frequency_available
    const std::string& name() const { return name_; }
    const std::string& path() const { return dir_; }
    const IioQuirk* quirk() const { return quirk_; }     // nullptr: the driver follows the ABI
    // How the scale is obtained, for the log: "in_magn_scale × 100 (the kernel's hmc5843 driver ...)",
    // "iio_scale 0.0769 µT per count (configured)", or "in_magn_scale (gauss per count)".
    std::string scale_source() const;

private:
    // µT per count of one axis from the kernel's scale file (quirk applied) or the override.
    Result<double> uT_per_count(const std::string& scale_file) const;

    std::string dir_;
    std::string name_;
    const IioQuirk* quirk_ = nullptr;
    std::optional<double> override_uT_per_count_;
};

}  // namespace magcal::io
