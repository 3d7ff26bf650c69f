#pragma once
// One RootBus (and so one lock) per device path, however many sensors use it. The daemon keeps one
// registry and asks it for each sensor's bus:
//     BusRegistry buses;                                     // opens /dev/i2c-N with LinuxI2cBus
//     auto bus = buses.bus_for("/dev/i2c-1", MuxChannel{0x70, 3});
//     Hmc58xx chip(bus.value(), HmcConfig{...});
// Tests and the in-process emulation pass an opener that returns emulated root buses.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "common/result.hpp"
#include "io/tca9548a.hpp"

namespace magcal::io {

struct MuxChannel {
    std::uint8_t address = 0x70;   // 0x70..0x77
    int channel = 0;               // 0..7
};

class BusRegistry {
public:
    using Opener = std::function<Result<std::shared_ptr<I2cBus>>(const std::string& path)>;
    BusRegistry();                             // opens paths with LinuxI2cBus::open
    explicit BusRegistry(Opener opener);

    // The root bus of a device path, opened on first use (errors keep the opener's code).
    Result<std::shared_ptr<RootBus>> root(const std::string& path);
    // The bus a driver should use: the mux channel view, or the root segment when mux is empty.
    Result<std::shared_ptr<I2cBus>> bus_for(const std::string& path, std::optional<MuxChannel> mux);

private:
    Opener opener_;
    std::mutex mutex_;
    std::map<std::string, std::shared_ptr<RootBus>> roots_;
};

}  // namespace magcal::io
