#include "emulation/emulated_bus.hpp"

#include <algorithm>
#include <array>

namespace magcal::emu {
namespace {
constexpr std::size_t kMaxResponders = 16;
}

EmulatedRootBus::EmulatedRootBus(int number, Hooks hooks) : number_(number), hooks_(std::move(hooks)) {}

void EmulatedRootBus::add_mux(Tca9548aModel mux) { muxes_.push_back(mux); }

void EmulatedRootBus::add_chip(ChipModel* chip, std::uint8_t address, std::optional<std::uint8_t> mux, int channel) {
    int index = -1;
    if (mux) {
        for (std::size_t i = 0; i < muxes_.size(); ++i)
            if (muxes_[i].address() == *mux) index = static_cast<int>(i);
    }
    chips_.push_back(Slot{chip, address, index, channel});
}

std::string EmulatedRootBus::describe() const { return "/dev/i2c-" + std::to_string(number_) + " (emulated)"; }

io::I2cError EmulatedRootBus::transfer(std::span<I2cMessage> messages) {
    hooks_.lock();
    io::I2cError e = transfer_locked(messages, hooks_.now_s());
    hooks_.unlock();
    return e;
}

io::I2cError EmulatedRootBus::transfer_locked(std::span<I2cMessage> messages, double t) {
    ++transactions_;
    if (fault_.err != 0 && fault_.every > 0 && transactions_ % fault_.every == 0) return io::i2c_error_from_errno(fault_.err);
    io::I2cError result;
    for (I2cMessage& m : messages) {
        // Who answers this address? Muxes on the root segment, root-segment chips, and chips on the
        // connected channels (as of the last STOP).
        Tca9548aModel* mux = nullptr;
        for (auto& x : muxes_)
            if (x.address() == m.addr) mux = &x;
        std::array<ChipModel*, kMaxResponders> chips{};
        std::size_t n = 0;
        for (const Slot& s : chips_) {
            if (s.address != m.addr) continue;
            if (s.mux_index >= 0 && !muxes_[static_cast<std::size_t>(s.mux_index)].connected(s.channel)) continue;
            if (n < kMaxResponders && s.chip->address(t, transactions_)) chips[n++] = s.chip;
        }
        if (!mux && n == 0) {
            result = io::i2c_error_from_errno(nack_errno_);
            break;   // the adapter aborts the transfer at the NACK and sends STOP
        }
        if (!m.read) {
            const std::span<const std::uint8_t> bytes(m.data, m.len);
            if (mux) mux->write(bytes);
            for (std::size_t i = 0; i < n; ++i) chips[i]->write(bytes, t);
        } else {
            std::fill(m.data, m.data + m.len, std::uint8_t{0xff});   // released bus reads high
            std::array<std::uint8_t, 64> tmp{};
            for (std::size_t off = 0; off < m.len; off += tmp.size()) {
                const std::size_t len = std::min(tmp.size(), m.len - off);
                // Every responder drives each bit; open drain: a 0 from anyone wins (wired-AND).
                auto merge = [&] {
                    for (std::size_t k = 0; k < len; ++k) m.data[off + k] &= tmp[k];
                };
                if (mux) {
                    mux->read(std::span(tmp.data(), len));
                    merge();
                }
                for (std::size_t i = 0; i < n; ++i) {
                    chips[i]->read(std::span(tmp.data(), len), t);
                    merge();
                }
            }
        }
    }
    for (auto& x : muxes_) x.stop();   // the STOP: new mux selections take effect now
    return result;
}

io::I2cError EmulatedRootBus::write(std::uint8_t addr, std::span<const std::uint8_t> bytes) {
    I2cMessage m{addr, false, const_cast<std::uint8_t*>(bytes.data()), bytes.size()};
    return transfer(std::span(&m, 1));
}

io::I2cError EmulatedRootBus::read(std::uint8_t addr, std::span<std::uint8_t> out) {
    I2cMessage m{addr, true, out.data(), out.size()};
    return transfer(std::span(&m, 1));
}

io::I2cError EmulatedRootBus::write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes,
                                         std::span<std::uint8_t> in) {
    I2cMessage m[2] = {{addr, false, const_cast<std::uint8_t*>(out_bytes.data()), out_bytes.size()},
                       {addr, true, in.data(), in.size()}};
    return transfer(m);
}

}  // namespace magcal::emu
