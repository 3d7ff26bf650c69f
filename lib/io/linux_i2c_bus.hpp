#pragma once
// I2cBus on a Linux i2c-dev node (/dev/i2c-N, path configurable) using I2C_RDWR combined transfers,
// so a register-pointer write and the data read share one repeated START (hardware.md §3.4).
// On an SMBus-only adapter (PC SMBus controllers, the kernel's i2c-stub: I2C_FUNCS without
// I2C_FUNC_I2C) the same transfers go through libi2c's SMBus calls instead: a register read
// (pointer write + read of n) is one "I2C block read" of n from that register, so a 6-byte sample is
// still one transaction; writes are "send byte" (1 byte, the TCA9548A select), "write byte data"
// (pointer + 1) or "I2C block write" (pointer + 2..32). Anything else is refused as invalid.
#include <memory>
#include <string>

#include "common/result.hpp"
#include "io/i2c_bus.hpp"

namespace magcal::io {

class LinuxI2cBus final : public I2cBus {
public:
    // Opens the node O_RDWR|O_CLOEXEC and checks I2C_FUNCS: plain I2C (I2C_FUNC_I2C), else the SMBus
    // functions the drivers need (send byte, write byte data, I2C block read and write).
    // Error codes: to_string(kind) of the failure, e.g. "no_device", "permission", "invalid".
    static Result<std::unique_ptr<LinuxI2cBus>> open(const std::string& path);
    ~LinuxI2cBus() override;
    LinuxI2cBus(const LinuxI2cBus&) = delete;
    LinuxI2cBus& operator=(const LinuxI2cBus&) = delete;

    I2cError write(std::uint8_t addr, std::span<const std::uint8_t> bytes) override;
    I2cError read(std::uint8_t addr, std::span<std::uint8_t> out) override;
    I2cError write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes,
                        std::span<std::uint8_t> in) override;
    std::string describe() const override { return path_; }

    // libi2c SMBus "read byte data" (I2C_SLAVE + I2C_SMBUS). Returns the byte or the error.
    I2cError smbus_read_byte_data(std::uint8_t addr, std::uint8_t reg, std::uint8_t& value);

    // Adapter settings (i2c-dev I2C_TIMEOUT in units of 10 ms, I2C_RETRIES on NACK); they apply to
    // every user of the adapter, as in the kernel.
    I2cError set_timeout_ms(int ms);
    I2cError set_retries(int retries);

    unsigned long functionality() const { return funcs_; }
    bool smbus_only() const { return (funcs_ & 1ul) == 0; }   // I2C_FUNC_I2C missing: the SMBus path
    int fd() const { return fd_; }

private:
    LinuxI2cBus(std::string path, int fd, unsigned long funcs) : path_(std::move(path)), fd_(fd), funcs_(funcs) {}
    I2cError rdwr(void* msgs, unsigned count);
    I2cError select(std::uint8_t addr);   // I2C_SLAVE for the SMBus calls (kept while unchanged)
    I2cError smbus_write(std::uint8_t addr, std::span<const std::uint8_t> bytes);
    I2cError smbus_write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes, std::span<std::uint8_t> in);

    std::string path_;
    int fd_ = -1;
    unsigned long funcs_ = 0;
    int slave_ = -1;   // the address I2C_SLAVE last set on fd_
};

}  // namespace magcal::io
