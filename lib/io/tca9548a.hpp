#pragma once
// TCA9548A / PCA9548A channel selection as a layer on a root bus (hardware.md §2).
//
// RootBus owns one physical bus (/dev/i2c-N) and its only lock: drivers never lock. It hands out
// views implementing I2cBus: channel(mux, ch) for a chip behind a mux, direct() for a chip on the
// root segment. Every call on a view takes the lock, makes the selection right, then does exactly
// the one transfer asked for. Rules it keeps:
//   - at most one channel of all muxes on the bus is ever enabled (it writes 1 << ch, never a mask),
//     so two 0x1E chips are never connected at once;
//   - before a mux is used, every other mux on the bus that is not known to be deselected gets 0x00;
//   - the selection is cached, so a sensor read costs one transfer (plus one select when the previous
//     access was to another channel); after ANY error the cache is dropped and the next access
//     re-selects;
//   - a direct() access first deselects all muxes (a root-segment chip may share an address).
// Nothing else may write the muxes while a RootBus is in use (another process or a kernel
// i2c-mux-pca954x driver would make the cache lie).
#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "io/i2c_bus.hpp"

namespace magcal::io {

struct RootBusStats {
    std::uint64_t device_transfers = 0;   // transfers to devices (what the drivers asked for)
    std::uint64_t select_writes = 0;      // control-byte writes that enabled a channel
    std::uint64_t deselect_writes = 0;    // control-byte writes of 0x00
    std::uint64_t cache_invalidations = 0;
    std::uint64_t absent_muxes = 0;       // deselects that were not acknowledged (mux treated as off)
};

class RootBus : public std::enable_shared_from_this<RootBus> {
public:
    static std::shared_ptr<RootBus> create(std::shared_ptr<I2cBus> bus);

    // Declares a mux on this bus (channel() does it implicitly). Declared muxes are deselected
    // before any other mux or the root segment is used.
    void add_mux(std::uint8_t mux_address);
    // A view of channel 0..7 of the mux at mux_address (0x70..0x77).
    std::shared_ptr<I2cBus> channel(std::uint8_t mux_address, int channel);
    // A view of the root segment (all muxes deselected).
    std::shared_ptr<I2cBus> direct();

    // Forget what the muxes are set to (e.g. after another program touched the bus).
    void invalidate();
    RootBusStats stats() const;
    std::string describe() const { return bus_->describe(); }

    // For the views: one locked operation on a target (mux address 0 = root segment).
    template <typename Op>
    I2cError locked(std::uint8_t mux_address, int channel, Op&& op) {
        std::lock_guard lock(mutex_);
        if (I2cError e = select_locked(mux_address, channel)) return e;
        I2cError e = op(*bus_);
        ++stats_.device_transfers;
        if (e) invalidate_locked();
        return e;
    }

private:
    explicit RootBus(std::shared_ptr<I2cBus> bus) : bus_(std::move(bus)) {}
    static constexpr int kUnknown = -2, kNone = -1;
    struct Mux {
        std::uint8_t address;
        int selected;   // kUnknown, kNone or the enabled channel
    };
    I2cError select_locked(std::uint8_t mux_address, int channel);
    Mux& mux_locked(std::uint8_t mux_address);
    void invalidate_locked();

    std::shared_ptr<I2cBus> bus_;
    mutable std::mutex mutex_;
    std::vector<Mux> muxes_;
    RootBusStats stats_;
};

}  // namespace magcal::io
