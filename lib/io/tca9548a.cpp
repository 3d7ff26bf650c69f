#include "io/tca9548a.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>

namespace magcal::io {
namespace {

// A view: forwards each call as one locked operation of its root bus.
class RootBusView final : public I2cBus {
public:
    RootBusView(std::shared_ptr<RootBus> root, std::uint8_t mux, int channel)
        : root_(std::move(root)), mux_(mux), channel_(channel) {}

    I2cError write(std::uint8_t addr, std::span<const std::uint8_t> bytes) override {
        return root_->locked(mux_, channel_, [&](I2cBus& b) { return b.write(addr, bytes); });
    }
    I2cError read(std::uint8_t addr, std::span<std::uint8_t> out) override {
        return root_->locked(mux_, channel_, [&](I2cBus& b) { return b.read(addr, out); });
    }
    I2cError write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes,
                        std::span<std::uint8_t> in) override {
        return root_->locked(mux_, channel_, [&](I2cBus& b) { return b.write_read(addr, out_bytes, in); });
    }
    std::string describe() const override {
        if (mux_ == 0) return root_->describe();
        char buf[48];
        std::snprintf(buf, sizeof buf, " mux 0x%02x ch %d", mux_, channel_);
        return root_->describe() + buf;
    }

private:
    std::shared_ptr<RootBus> root_;
    std::uint8_t mux_;
    int channel_;
};

}  // namespace

std::shared_ptr<RootBus> RootBus::create(std::shared_ptr<I2cBus> bus) {
    return std::shared_ptr<RootBus>(new RootBus(std::move(bus)));
}

void RootBus::add_mux(std::uint8_t mux_address) {
    std::lock_guard lock(mutex_);
    mux_locked(mux_address);
}

std::shared_ptr<I2cBus> RootBus::channel(std::uint8_t mux_address, int channel) {
    if (mux_address < 0x70 || mux_address > 0x77 || channel < 0 || channel > 7) return nullptr;
    add_mux(mux_address);
    return std::make_shared<RootBusView>(shared_from_this(), mux_address, channel);
}

std::shared_ptr<I2cBus> RootBus::direct() { return std::make_shared<RootBusView>(shared_from_this(), 0, 0); }

void RootBus::invalidate() {
    std::lock_guard lock(mutex_);
    invalidate_locked();
}

RootBusStats RootBus::stats() const {
    std::lock_guard lock(mutex_);
    return stats_;
}

RootBus::Mux& RootBus::mux_locked(std::uint8_t mux_address) {
    auto it = std::find_if(muxes_.begin(), muxes_.end(), [&](const Mux& m) { return m.address == mux_address; });
    if (it != muxes_.end()) return *it;
    muxes_.push_back(Mux{mux_address, kUnknown});
    return muxes_.back();
}

void RootBus::invalidate_locked() {
    for (Mux& m : muxes_) m.selected = kUnknown;
    ++stats_.cache_invalidations;
}

I2cError RootBus::select_locked(std::uint8_t mux_address, int channel) {
    // First switch every other mux off, so only the wanted channel can ever be connected.
    for (Mux& m : muxes_) {
        if (m.address == mux_address || m.selected == kNone) continue;
        const std::uint8_t off = 0x00;
        I2cError e = bus_->write(m.address, std::span(&off, 1));
        ++stats_.deselect_writes;
        if (e.kind == I2cErrorKind::no_ack) {
            // A mux that does not answer cannot be driving a channel we know of; treating it as off
            // keeps one broken mux from stopping every sensor on the bus. It is retried after errors.
            ++stats_.absent_muxes;
        } else if (e) {
            invalidate_locked();
            e.at_mux = m.address;
            return e;
        }
        m.selected = kNone;
    }
    if (mux_address == 0) return {};
    Mux& target = mux_locked(mux_address);
    if (target.selected == channel) return {};
    const std::uint8_t on = static_cast<std::uint8_t>(1u << channel);
    I2cError e = bus_->write(mux_address, std::span(&on, 1));
    ++stats_.select_writes;
    if (e) {
        invalidate_locked();
        e.at_mux = mux_address;
        return e;
    }
    target.selected = channel;
    return {};
}

}  // namespace magcal::io
