#include "smbus_translate.hpp"

#include <cerrno>
#include <cstring>

namespace magcal::emu::preload {

int smbus_transfer(EmulatedRootBus& bus, std::uint16_t addr, std::uint8_t read_write, std::uint8_t command,
                   std::uint32_t size, union i2c_smbus_data* data) {
    const auto a = static_cast<std::uint8_t>(addr);
    const bool rd = read_write == I2C_SMBUS_READ;
    std::uint8_t out[I2C_SMBUS_BLOCK_MAX + 3] = {command};
    std::uint8_t in[I2C_SMBUS_BLOCK_MAX + 2] = {};
    I2cMessage m[2];
    std::size_t n = 0;
    // Quick and "write byte" carry no data block (libi2c passes NULL).
    if (!data && size != I2C_SMBUS_QUICK && !(size == I2C_SMBUS_BYTE && !rd)) return EINVAL;
    switch (size) {
        case I2C_SMBUS_QUICK:
            m[n++] = {a, rd, out, 0};
            break;
        case I2C_SMBUS_BYTE:
            m[n++] = rd ? I2cMessage{a, true, in, 1} : I2cMessage{a, false, out, 1};
            break;
        case I2C_SMBUS_BYTE_DATA:
            if (rd) {
                m[n++] = {a, false, out, 1};
                m[n++] = {a, true, in, 1};
            } else {
                out[1] = data->byte;
                m[n++] = {a, false, out, 2};
            }
            break;
        case I2C_SMBUS_WORD_DATA:   // little-endian on the wire
            if (rd) {
                m[n++] = {a, false, out, 1};
                m[n++] = {a, true, in, 2};
            } else {
                out[1] = static_cast<std::uint8_t>(data->word & 0xff);
                out[2] = static_cast<std::uint8_t>(data->word >> 8);
                m[n++] = {a, false, out, 3};
            }
            break;
        case I2C_SMBUS_PROC_CALL:
            out[1] = static_cast<std::uint8_t>(data->word & 0xff);
            out[2] = static_cast<std::uint8_t>(data->word >> 8);
            m[n++] = {a, false, out, 3};
            m[n++] = {a, true, in, 2};
            break;
        case I2C_SMBUS_BLOCK_DATA:
            if (rd) return EOPNOTSUPP;   // needs I2C_M_RECV_LEN; not offered in I2C_FUNCS either
            if (data->block[0] == 0 || data->block[0] > I2C_SMBUS_BLOCK_MAX) return EINVAL;
            out[1] = data->block[0];
            std::memcpy(out + 2, data->block + 1, data->block[0]);
            m[n++] = {a, false, out, static_cast<std::size_t>(data->block[0]) + 2};
            break;
        case I2C_SMBUS_I2C_BLOCK_BROKEN:
        case I2C_SMBUS_I2C_BLOCK_DATA: {
            const std::size_t len = data->block[0];
            if (len == 0 || len > I2C_SMBUS_BLOCK_MAX) return EINVAL;
            if (rd) {
                m[n++] = {a, false, out, 1};
                m[n++] = {a, true, in, len};
            } else {
                std::memcpy(out + 1, data->block + 1, len);
                m[n++] = {a, false, out, len + 1};
            }
            break;
        }
        default: return EOPNOTSUPP;
    }
    const io::I2cError e = bus.transfer(std::span(m, n));
    if (e) return e.os_errno ? e.os_errno : EIO;
    if (!rd && size != I2C_SMBUS_PROC_CALL) return 0;   // a process call returns a word to a write
    switch (size) {
        case I2C_SMBUS_BYTE:
        case I2C_SMBUS_BYTE_DATA: data->byte = in[0]; break;
        case I2C_SMBUS_WORD_DATA:
        case I2C_SMBUS_PROC_CALL: data->word = static_cast<std::uint16_t>(in[0] | (in[1] << 8)); break;
        case I2C_SMBUS_I2C_BLOCK_BROKEN:
        case I2C_SMBUS_I2C_BLOCK_DATA: std::memcpy(data->block + 1, in, data->block[0]); break;
        default: break;
    }
    return 0;
}

}  // namespace magcal::emu::preload
