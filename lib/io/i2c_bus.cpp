#include "io/i2c_bus.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace magcal::io {

const char* to_string(I2cErrorKind kind) {
    switch (kind) {
        case I2cErrorKind::none: return "none";
        case I2cErrorKind::no_ack: return "no_ack";
        case I2cErrorKind::timeout: return "timeout";
        case I2cErrorKind::arbitration: return "arbitration";
        case I2cErrorKind::busy: return "busy";
        case I2cErrorKind::io: return "io";
        case I2cErrorKind::no_device: return "no_device";
        case I2cErrorKind::permission: return "permission";
        case I2cErrorKind::invalid: return "invalid";
    }
    return "io";
}

I2cErrorKind error_kind_from_errno(int os_errno) {
    switch (os_errno) {
        case 0: return I2cErrorKind::none;
        case ENXIO:
        case EREMOTEIO: return I2cErrorKind::no_ack;   // bcm2835 and designware report a NACK as EREMOTEIO
        case ETIMEDOUT: return I2cErrorKind::timeout;
        case EAGAIN: return I2cErrorKind::arbitration;
        case EBUSY: return I2cErrorKind::busy;
        case ENOENT:
        case ENODEV:
        case ENOTDIR: return I2cErrorKind::no_device;
        case EACCES:
        case EPERM: return I2cErrorKind::permission;
        case EINVAL:
        case EOPNOTSUPP:
        case ENOTTY: return I2cErrorKind::invalid;    // ENOTTY: the fd is not an i2c-dev node
        default: return I2cErrorKind::io;
    }
}

I2cError i2c_error_from_errno(int os_errno) { return I2cError{error_kind_from_errno(os_errno), os_errno, 0}; }

std::string describe(const I2cError& error) {
    if (!error) return "none";
    std::string s = to_string(error.kind);
    if (error.at_mux != 0) {
        char buf[32];
        std::snprintf(buf, sizeof buf, " at mux 0x%02x", error.at_mux);
        s += buf;
    }
    if (error.os_errno != 0) {
        s += " (";
        s += strerrorname_np(error.os_errno) ? strerrorname_np(error.os_errno) : "errno";
        s += ": ";
        s += std::strerror(error.os_errno);
        s += ")";
    }
    return s;
}

}  // namespace magcal::io
