#pragma once
// Optional kernel path: a magnetometer bound to the kernel's IIO driver, read through sysfs
// (hardware.md §4): field = in_magn_<axis>_raw × scale, scale from in_magn_scale or the per-axis
// in_magn_<axis>_scale. The ABI says Gauss; the kernel's hmc5843 driver reports a scale 100× too
// small (hardware.md §4 "Scale caveat"), so the caller can give a correction factor.
// The sysfs root is configurable ("/sys/bus/iio/devices" on a real system, a temp dir in tests).
#include <array>
#include <cstdint>
#include <string>

#include "common/result.hpp"
#include "common/types.hpp"

namespace magcal::io {

class IioMagnetometer {
public:
    // devices_root: the directory holding iio:deviceN; device: "iio:device0".
    // scale_correction multiplies raw×scale (1 for ABI-conforming drivers, 100 for hmc5843).
    static Result<IioMagnetometer> open(const std::string& devices_root, const std::string& device,
                                        double scale_correction = 1.0);
    // The first iio:deviceN under devices_root whose `name` is `name` (e.g. "hmc5843").
    static Result<std::string> find_by_name(const std::string& devices_root, const std::string& name);

    // Sensor frame X, Y, Z; raw (optional) receives in_magn_<axis>_raw as read.
    Result<Vec3> read_uT(std::array<std::int32_t, 3>* raw = nullptr) const;
    Status set_sampling_frequency(double hz) const;      // writes one of sampling_frequency_available
    const std::string& name() const { return name_; }
    const std::string& path() const { return dir_; }

private:
    std::string dir_;
    std::string name_;
    double scale_correction_ = 1.0;
};

}  // namespace magcal::io
