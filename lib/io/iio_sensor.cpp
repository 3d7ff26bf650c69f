#include "io/iio_sensor.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "io/sysfs_attribute.hpp"

namespace magcal::io {
namespace fs = std::filesystem;

IioSensor::IioSensor(std::string device_path, double rate_hz, int stuck_threshold, std::optional<double> scale_uT_per_count)
    : path_(std::move(device_path)), rate_hz_(rate_hz), scale_uT_per_count_(scale_uT_per_count), repeats_(stuck_threshold) {
    while (path_.size() > 1 && path_.back() == '/') path_.pop_back();
}

std::string IioSensor::describe() const {
    return dev_ && !dev_->name().empty() ? dev_->name() + " (IIO) at " + path_ : "IIO device " + path_;
}

std::string IioSensor::init_note() const {
    if (!dev_ || (!scale_uT_per_count_ && !dev_->quirk())) return {};
    return describe() + ": scale from " + dev_->scale_source();
}

Error IioSensor::fail(const Error& e) {
    // sysfs errors counted like bus errors: a vanished device is "no_device", a garbled file "io".
    const I2cErrorKind k = e.code == "no_device" ? I2cErrorKind::no_device : e.code == "permission" ? I2cErrorKind::permission
                                                                                                    : I2cErrorKind::io;
    ++counters_.bus_errors[static_cast<std::size_t>(k)];
    return Error{e.code, describe() + ": " + e.message};
}

Status IioSensor::init() {
    const fs::path p(path_);
    auto dev = IioMagnetometer::open(p.parent_path().string(), p.filename().string(), scale_uT_per_count_);
    if (!dev) return fail(dev.error());
    dev_ = std::move(dev.value());
    repeats_.reset();
    // The rate where the driver lets us write it (root-owned 0644 files are read-only to others).
    rate_written_ = false;
    for (const char* file : {"in_magn_sampling_frequency", "sampling_frequency"}) {
        const fs::path f = p / file;
        std::error_code ec;
        if (!fs::exists(fs::symlink_status(f, ec))) continue;
        if (::access(f.c_str(), W_OK) == 0) {
            char text[32];
            std::snprintf(text, sizeof text, "%g\n", rate_hz_);
            rate_written_ = write_sysfs_attribute(f.string(), text).ok();
        }
        break;
    }
    return {};
}

Result<MagSample> IioSensor::read() {
    if (!dev_) return Error{"not_initialised", describe() + ": init() has not succeeded"};
    MagSample s;
    auto v = dev_->read_uT(&s.counts);
    if (!v) return fail(v.error());
    s.field_uT = v.value();
    repeats_.apply(s);
    count_sample(counters_, s);
    return s;
}

Result<bool> IioSensor::check_and_repair() {
    if (!dev_) return Error{"not_initialised", describe() + ": init() has not succeeded"};
    std::error_code ec;
    if (!fs::exists(fs::path(path_) / "name", ec)) return fail(Error{"no_device", "the device directory is gone"});
    return false;
}

}  // namespace magcal::io
