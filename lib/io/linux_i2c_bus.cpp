#include "io/linux_i2c_bus.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>

extern "C" {
#include <i2c/smbus.h>   // libi2c 4.3's header has no extern "C" guard of its own
}

namespace magcal::io {
namespace {
constexpr std::size_t kMaxMessageBytes = 8192;   // i2c-dev's per-message limit

// What the drivers' transfers need on an SMBus-only adapter (see the header).
constexpr unsigned long kSmbusNeeded = I2C_FUNC_SMBUS_WRITE_BYTE | I2C_FUNC_SMBUS_WRITE_BYTE_DATA |
                                       I2C_FUNC_SMBUS_READ_I2C_BLOCK | I2C_FUNC_SMBUS_WRITE_I2C_BLOCK;

std::string missing_smbus(unsigned long funcs) {
    std::string out;
    auto need = [&](unsigned long bit, const char* name) {
        if ((funcs & bit) == 0) out += std::string(out.empty() ? "" : ", ") + name;
    };
    need(I2C_FUNC_SMBUS_WRITE_BYTE, "send byte");
    need(I2C_FUNC_SMBUS_WRITE_BYTE_DATA, "write byte data");
    need(I2C_FUNC_SMBUS_READ_I2C_BLOCK, "I2C block read");
    need(I2C_FUNC_SMBUS_WRITE_I2C_BLOCK, "I2C block write");
    return out;
}

// libi2c returns -errno on failure (and retries nothing): EINTR is retried here as rdwr() does.
template <typename F>
int smbus_call(F&& f) {
    int r;
    do {
        r = f();
    } while (r == -EINTR);
    return r;
}
}  // namespace

Result<std::unique_ptr<LinuxI2cBus>> LinuxI2cBus::open(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) {
        const int e = errno;
        return Error{to_string(error_kind_from_errno(e)), "cannot open " + path + ": " + io::describe(i2c_error_from_errno(e))};
    }
    unsigned long funcs = 0;
    if (::ioctl(fd, I2C_FUNCS, &funcs) < 0) {
        const int e = errno;
        ::close(fd);
        return Error{to_string(error_kind_from_errno(e)),
                     path + " is not an i2c-dev adapter (I2C_FUNCS failed: " + io::describe(i2c_error_from_errno(e)) + ")"};
    }
    if ((funcs & I2C_FUNC_I2C) == 0 && (funcs & kSmbusNeeded) != kSmbusNeeded) {
        ::close(fd);
        return Error{"invalid", path + " offers neither plain I2C (I2C_RDWR) nor the SMBus transfers the drivers need (missing: " +
                                    missing_smbus(funcs) + ")"};
    }
    return std::unique_ptr<LinuxI2cBus>(new LinuxI2cBus(path, fd, funcs));
}

LinuxI2cBus::~LinuxI2cBus() {
    if (fd_ >= 0) ::close(fd_);
}

I2cError LinuxI2cBus::rdwr(void* msgs, unsigned count) {
    i2c_rdwr_ioctl_data data{static_cast<i2c_msg*>(msgs), count};
    int rc;
    do {
        rc = ::ioctl(fd_, I2C_RDWR, &data);
    } while (rc < 0 && errno == EINTR);
    if (rc < 0) return i2c_error_from_errno(errno);
    if (rc != static_cast<int>(count)) return I2cError{I2cErrorKind::io, EIO, 0};
    return {};
}

I2cError LinuxI2cBus::select(std::uint8_t addr) {
    if (slave_ == addr) return {};
    if (::ioctl(fd_, I2C_SLAVE, static_cast<unsigned long>(addr)) < 0) {
        slave_ = -1;
        return i2c_error_from_errno(errno);
    }
    slave_ = addr;
    return {};
}

I2cError LinuxI2cBus::smbus_write(std::uint8_t addr, std::span<const std::uint8_t> bytes) {
    if (bytes.empty() || bytes.size() > 1 + I2C_SMBUS_BLOCK_MAX) return I2cError{I2cErrorKind::invalid, EOPNOTSUPP, 0};
    if (I2cError e = select(addr)) return e;
    int r;
    if (bytes.size() == 1) r = smbus_call([&] { return i2c_smbus_write_byte(fd_, bytes[0]); });   // the TCA9548A select
    else if (bytes.size() == 2) r = smbus_call([&] { return i2c_smbus_write_byte_data(fd_, bytes[0], bytes[1]); });
    else
        r = smbus_call([&] {
            return i2c_smbus_write_i2c_block_data(fd_, bytes[0], static_cast<__u8>(bytes.size() - 1), bytes.data() + 1);
        });
    return r < 0 ? i2c_error_from_errno(-r) : I2cError{};
}

I2cError LinuxI2cBus::smbus_write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes, std::span<std::uint8_t> in) {
    // Only "register pointer, then n bytes from it": the one shape an SMBus I2C block read has.
    if (out_bytes.size() != 1 || in.empty() || in.size() > I2C_SMBUS_BLOCK_MAX) return I2cError{I2cErrorKind::invalid, EOPNOTSUPP, 0};
    if (I2cError e = select(addr)) return e;
    const int r = smbus_call([&] { return i2c_smbus_read_i2c_block_data(fd_, out_bytes[0], static_cast<__u8>(in.size()), in.data()); });
    if (r < 0) return i2c_error_from_errno(-r);
    if (static_cast<std::size_t>(r) != in.size()) return I2cError{I2cErrorKind::io, EIO, 0};   // a short block
    return {};
}

I2cError LinuxI2cBus::write(std::uint8_t addr, std::span<const std::uint8_t> bytes) {
    if (addr > 0x7f || bytes.size() > kMaxMessageBytes) return I2cError{I2cErrorKind::invalid, EINVAL, 0};
    if (smbus_only()) return smbus_write(addr, bytes);
    // i2c_msg::buf is not const in the kernel ABI; the kernel only reads a write buffer.
    i2c_msg m{addr, 0, static_cast<__u16>(bytes.size()), const_cast<__u8*>(bytes.data())};
    return rdwr(&m, 1);
}

I2cError LinuxI2cBus::read(std::uint8_t addr, std::span<std::uint8_t> out) {
    if (addr > 0x7f || out.size() > kMaxMessageBytes) return I2cError{I2cErrorKind::invalid, EINVAL, 0};
    if (smbus_only()) {   // "receive byte" is the only plain read SMBus has
        if (out.size() != 1 || (funcs_ & I2C_FUNC_SMBUS_READ_BYTE) == 0) return I2cError{I2cErrorKind::invalid, EOPNOTSUPP, 0};
        if (I2cError e = select(addr)) return e;
        const int r = smbus_call([&] { return i2c_smbus_read_byte(fd_); });
        if (r < 0) return i2c_error_from_errno(-r);
        out[0] = static_cast<std::uint8_t>(r);
        return {};
    }
    i2c_msg m{addr, I2C_M_RD, static_cast<__u16>(out.size()), out.data()};
    return rdwr(&m, 1);
}

I2cError LinuxI2cBus::write_read(std::uint8_t addr, std::span<const std::uint8_t> out_bytes,
                                 std::span<std::uint8_t> in) {
    if (addr > 0x7f || out_bytes.size() > kMaxMessageBytes || in.size() > kMaxMessageBytes)
        return I2cError{I2cErrorKind::invalid, EINVAL, 0};
    if (smbus_only()) return smbus_write_read(addr, out_bytes, in);
    i2c_msg m[2] = {{addr, 0, static_cast<__u16>(out_bytes.size()), const_cast<__u8*>(out_bytes.data())},
                    {addr, I2C_M_RD, static_cast<__u16>(in.size()), in.data()}};
    return rdwr(m, 2);
}

I2cError LinuxI2cBus::set_timeout_ms(int ms) {
    if (ms < 0) return I2cError{I2cErrorKind::invalid, EINVAL, 0};
    if (::ioctl(fd_, I2C_TIMEOUT, static_cast<unsigned long>((ms + 9) / 10)) < 0) return i2c_error_from_errno(errno);
    return {};
}

I2cError LinuxI2cBus::set_retries(int retries) {
    if (retries < 0) return I2cError{I2cErrorKind::invalid, EINVAL, 0};
    if (::ioctl(fd_, I2C_RETRIES, static_cast<unsigned long>(retries)) < 0) return i2c_error_from_errno(errno);
    return {};
}

I2cError LinuxI2cBus::smbus_read_byte_data(std::uint8_t addr, std::uint8_t reg, std::uint8_t& value) {
    if (I2cError e = select(addr)) return e;
    const int r = i2c_smbus_read_byte_data(fd_, reg);   // libi2c returns -errno on failure
    if (r < 0) return i2c_error_from_errno(-r);
    value = static_cast<std::uint8_t>(r);
    return {};
}

}  // namespace magcal::io
