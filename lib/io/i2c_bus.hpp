#pragma once
// The small bus interface every driver is written against. Implementations: LinuxI2cBus (/dev/i2c-N via
// libi2c / I2C_RDWR), the TCA9548A channel layer, and the emulated buses in emulation. Addresses are 7-bit.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace magcal::io {

enum class I2cErrorKind {
    none,
    no_ack,         // ENXIO or EREMOTEIO: nobody acknowledged the address or a byte
    timeout,        // ETIMEDOUT
    arbitration,    // EAGAIN: arbitration lost
    busy,           // EBUSY
    io,             // EIO and anything else the adapter reports
    no_device,      // ENOENT/ENODEV: the bus device node is missing
    permission,     // EACCES/EPERM
    invalid,        // EINVAL, EOPNOTSUPP: the request itself is wrong or unsupported
};

const char* to_string(I2cErrorKind kind);

// Number of kinds (for per-kind counter arrays indexed by static_cast<size_t>(kind)).
inline constexpr std::size_t kI2cErrorKindCount = static_cast<std::size_t>(I2cErrorKind::invalid) + 1;

// errno -> kind, as hardware.md §3.5 reads the kernel's fault codes (ENXIO and EREMOTEIO: no_ack).
I2cErrorKind error_kind_from_errno(int os_errno);

struct I2cError {
    I2cErrorKind kind = I2cErrorKind::none;
    int os_errno = 0;
    // Non-zero: the transfer that failed was the TCA9548A select/deselect write to this mux address,
    // not the transfer to the device itself.
    std::uint8_t at_mux = 0;
    explicit operator bool() const { return kind != I2cErrorKind::none; }  // true when there IS an error
};

// An error from an errno value (0 gives "no error").
I2cError i2c_error_from_errno(int os_errno);
// "no_ack (ENXIO: No such device or address)", "no_ack at mux 0x70 (...)", "none".
std::string describe(const I2cError& error);

class I2cBus {
public:
    virtual ~I2cBus() = default;
    // One write transaction (START, addr+W, bytes, STOP).
    virtual I2cError write(std::uint8_t addr, std::span<const std::uint8_t> bytes) = 0;
    // One read transaction (START, addr+R, bytes, STOP).
    virtual I2cError read(std::uint8_t addr, std::span<std::uint8_t> out) = 0;
    // Write then read with a repeated START and no STOP between (one I2C_RDWR with two messages).
    virtual I2cError write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes,
                                std::span<std::uint8_t> in) = 0;
    // A name for logs and error messages, e.g. "/dev/i2c-1" or "/dev/i2c-1 mux 0x70 ch 3".
    virtual std::string describe() const = 0;
};

}  // namespace magcal::io
