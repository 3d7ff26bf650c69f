#pragma once
// A magnetometer owned by a kernel IIO driver, as one Magnetometer: the sysfs files of
// /sys/bus/iio/devices/iio:deviceN (IioMagnetometer) read once per acquisition. The kernel drives the
// chip, so idle/continuous change nothing here and there is no register to repair; init() (re)opens
// the device directory, so a device that disappears (module unloaded, chip gone) faults with
// "no_device" and comes back with the next successful init().
// The scale: the kernel's, corrected by the quirk table for the device's `name` (iio_values.hpp), or
// scale_uT_per_count when given (config key iio_scale).
// init() writes rate_hz to in_magn_sampling_frequency (or sampling_frequency) when that file is
// writable; a driver that refuses the value keeps its own rate (the acquisition's grid is rate_hz).
#include <optional>
#include <string>

#include "io/iio_magnetometer.hpp"
#include "io/magnetometer.hpp"

namespace magcal::io {

class IioSensor final : public Magnetometer {
public:
    // device_path: "/sys/bus/iio/devices/iio:device0".
    IioSensor(std::string device_path, double rate_hz, int stuck_threshold = 25,
              std::optional<double> scale_uT_per_count = std::nullopt);

    Status init() override;
    Result<MagSample> read() override;
    Result<bool> check_and_repair() override;   // false while the device is there
    Status set_idle() override { return {}; }
    Status set_continuous() override { return {}; }
    const MagCounters& counters() const override { return counters_; }
    double output_rate_hz() const override { return rate_hz_; }
    std::string describe() const override;
    std::string init_note() const override;   // how the scale is obtained, when not the kernel's as is
    bool rate_written() const { return rate_written_; }   // sampling frequency accepted by the driver

private:
    Error fail(const Error& e);

    std::string path_;
    double rate_hz_;
    std::optional<double> scale_uT_per_count_;
    std::optional<IioMagnetometer> dev_;
    bool rate_written_ = false;
    RepeatDetector repeats_;
    MagCounters counters_;
};

}  // namespace magcal::io
