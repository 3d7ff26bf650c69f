#pragma once
// An emulated root I2C bus (one /dev/i2c-N): the muxes on it, the chips on its root segment and on
// the mux channels, and the byte-level transactions of i2c-dev (a list of messages with repeated
// STARTs and one STOP, as I2C_RDWR). Only devices reachable through the connected channels answer;
// several chips answering one address drive the open-drain bus together, so their read bytes are
// wired-AND (two enabled 0x1E chips corrupt each other, with no NACK, as on real hardware).
// The caller (Hardware) serialises transactions (the shared state's lock) and supplies the time.
#include <cerrno>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "emulation/chip_model.hpp"
#include "emulation/tca9548a_model.hpp"
#include "io/i2c_bus.hpp"

namespace magcal::emu {

struct I2cMessage {
    std::uint8_t addr = 0;
    bool read = false;
    std::uint8_t* data = nullptr;   // read: filled; write: sent
    std::size_t len = 0;
};

struct BusFault {               // a whole-bus failure for tests: every nth transaction fails with err
    int err = 0;                // 0 = none; e.g. ETIMEDOUT, EIO, EAGAIN, EBUSY
    std::uint64_t every = 1;
};

class EmulatedRootBus final : public io::I2cBus {
public:
    // lock/unlock serialise transactions (across processes with a shared state); now_s is the
    // platform time.
    struct Hooks {
        std::function<void()> lock, unlock;
        std::function<double()> now_s;
    };
    EmulatedRootBus(int number, Hooks hooks);

    void add_mux(Tca9548aModel mux);
    // A chip on the root segment (mux empty) or on channel `channel` of the mux at `mux`.
    void add_chip(ChipModel* chip, std::uint8_t address, std::optional<std::uint8_t> mux, int channel);

    // One combined transaction. Stops at the first message whose address nobody acknowledges.
    io::I2cError transfer(std::span<I2cMessage> messages);

    io::I2cError write(std::uint8_t addr, std::span<const std::uint8_t> bytes) override;
    io::I2cError read(std::uint8_t addr, std::span<std::uint8_t> out) override;
    io::I2cError write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes,
                            std::span<std::uint8_t> in) override;
    std::string describe() const override;

    int number() const { return number_; }
    void set_nack_errno(int e) { nack_errno_ = e; }      // ENXIO (default) or EREMOTEIO
    // An SMBus-only adapter (a PC SMBus controller, the kernel's i2c-stub): the preload answers I2C_FUNCS
    // without I2C_FUNC_I2C and refuses I2C_RDWR and plain read()/write() (config/emulation.md bus.adapter).
    void set_smbus_only(bool on) { smbus_only_ = on; }
    bool smbus_only() const { return smbus_only_; }
    void set_fault(BusFault f) { fault_ = f; }
    std::uint64_t transactions() const { return transactions_; }
    const std::vector<Tca9548aModel>& muxes() const { return muxes_; }

private:
    struct Slot {
        ChipModel* chip;
        std::uint8_t address;
        int mux_index;   // −1: root segment
        int channel;
    };
    io::I2cError transfer_locked(std::span<I2cMessage> messages, double t);

    int number_;
    Hooks hooks_;
    std::vector<Tca9548aModel> muxes_;
    std::vector<Slot> chips_;
    int nack_errno_ = ENXIO;
    bool smbus_only_ = false;
    BusFault fault_;
    std::uint64_t transactions_ = 0;
};

}  // namespace magcal::emu
