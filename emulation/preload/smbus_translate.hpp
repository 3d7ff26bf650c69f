#pragma once
// SMBus transactions (the I2C_SMBUS ioctl) as plain I2C messages, the way the kernel emulates them
// on an I2C adapter (i2c-core-smbus.c: i2c_smbus_xfer_emulated). Returns 0 or a positive errno.
#include <linux/i2c.h>

#include <cstdint>

#include "emulation/emulated_bus.hpp"

namespace magcal::emu::preload {

int smbus_transfer(EmulatedRootBus& bus, std::uint16_t addr, std::uint8_t read_write, std::uint8_t command,
                   std::uint32_t size, union i2c_smbus_data* data);

}  // namespace magcal::emu::preload
