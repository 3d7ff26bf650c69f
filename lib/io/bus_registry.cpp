#include "io/bus_registry.hpp"

#include "io/linux_i2c_bus.hpp"

namespace magcal::io {

BusRegistry::BusRegistry()
    : BusRegistry([](const std::string& path) -> Result<std::shared_ptr<I2cBus>> {
          auto bus = LinuxI2cBus::open(path);
          if (!bus) return bus.error();
          return std::shared_ptr<I2cBus>(std::move(bus.value()));
      }) {}

BusRegistry::BusRegistry(Opener opener) : opener_(std::move(opener)) {}

Result<std::shared_ptr<RootBus>> BusRegistry::root(const std::string& path) {
    std::lock_guard lock(mutex_);
    if (auto it = roots_.find(path); it != roots_.end()) return it->second;
    auto bus = opener_(path);
    if (!bus) return bus.error();
    auto root = RootBus::create(std::move(bus.value()));
    roots_.emplace(path, root);
    return root;
}

Result<std::shared_ptr<I2cBus>> BusRegistry::bus_for(const std::string& path, std::optional<MuxChannel> mux) {
    auto r = root(path);
    if (!r) return r.error();
    if (!mux) return r.value()->direct();
    auto view = r.value()->channel(mux->address, mux->channel);
    if (!view) return Error{"invalid", "mux address must be 0x70..0x77 and channel 0..7 (" + path + ")"};
    return view;
}

}  // namespace magcal::io
