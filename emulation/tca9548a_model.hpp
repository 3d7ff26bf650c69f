#pragma once
// Register model of a TCA9548A / PCA9548A switch (hardware.md §2): one control byte, no register
// address, bit n connects channel n, several bits may be set, 0x00 at power-on. A new value takes
// effect at the STOP of the transaction that wrote it (EmulatedRootBus calls stop()).
#include <cstdint>
#include <span>

namespace magcal::emu {

struct MuxState {
    std::uint8_t control;   // the register (what a read returns)
    std::uint8_t active;    // the channels actually connected (control as of the last STOP)
};

class Tca9548aModel {
public:
    Tca9548aModel(std::uint8_t address, MuxState* state) : address_(address), s_(state) {}
    static void power_on(MuxState& s) { s = MuxState{0, 0}; }

    std::uint8_t address() const { return address_; }
    void write(std::span<const std::uint8_t> bytes) {
        if (!bytes.empty()) s_->control = bytes.back();   // several bytes: the last one is kept
    }
    void read(std::span<std::uint8_t> out) const {
        for (auto& b : out) b = s_->control;
    }
    void stop() { s_->active = s_->control; }
    bool connected(int channel) const { return (s_->active >> channel) & 1u; }
    std::uint8_t control() const { return s_->control; }

private:
    std::uint8_t address_;
    MuxState* s_;
};

}  // namespace magcal::emu
