#pragma once
// StubRegisters on a real /dev/i2c-N through libi2c's I2C-block transfers (the SMBus calls i2c-stub
// answers). I2C_SLAVE_FORCE: the kernel's hmc5843 driver owns the address of the chip it is bound to.
#include <memory>
#include <string>

#include "common/result.hpp"
#include "emulation/stub_feeder.hpp"

namespace magcal::emu {

class LinuxStub final : public StubRegisters {
public:
    static Result<std::unique_ptr<LinuxStub>> open(const std::string& path);
    // The /dev/i2c-N of the adapter named "SMBus stub driver" (modprobe i2c-stub), or "" when none.
    static std::string find_stub_device();
    ~LinuxStub() override;

    bool read(std::uint8_t address, std::uint8_t reg, std::span<std::uint8_t> out) override;
    bool write(std::uint8_t address, std::uint8_t reg, std::span<const std::uint8_t> bytes) override;

private:
    explicit LinuxStub(int fd) : fd_(fd) {}
    bool select(std::uint8_t address);
    int fd_;
    int selected_ = -1;
};

}  // namespace magcal::emu
