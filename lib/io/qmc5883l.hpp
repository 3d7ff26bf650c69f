#pragma once
// Driver for the QST QMC5883L (the chip on most GY-271 "HMC5883L" boards) on any I2cBus, one
// Magnetometer (magnetometer.hpp). Registers (docs/hardware/qmc5883l.md, checked against QST's
// datasheet 1.0): X, Y, Z little-endian at 0x00..0x05, status 0x06 (DRDY, OVL, DOR), temperature
// 0x07..0x08, control 1 at 0x09 (mode, ODR, range, oversampling), control 2 at 0x0A (INT_ENB,
// ROL_PNT, SOFT_RST), SET/RESET period 0x0B, chip ID 0x0D (reads 0xFF).
// A sensor acquisition is read(): ONE write_read transfer (pointer 0x00, repeated START, 9 bytes:
// the data, the status whose OVL belongs to it, and TOUT). The chip has no self test.
// Temperature: TOUT (0x07 LSB, 0x08 MSB) has 100 LSB/°C and an offset QST does not calibrate, so it
// is relative. The driver anchors it by taking that offset as 0: temperature_c = TOUT/100. The value
// is then off from the true die temperature by a constant of the chip, but that constant is the same
// across restarts and calibrations, so differences (what a bias temperature coefficient needs) are
// right; an absolute reading would need a per-chip offset measured against a thermometer.
//
//     Qmc5883l chip(bus, QmcConfig{.range_gauss = 2, .oversampling = 512, .rate_hz = 50});
//     chip.init();  chip.read();  chip.check_and_repair();  chip.set_idle();  chip.set_continuous();
#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "common/result.hpp"
#include "io/chips.hpp"
#include "io/clock.hpp"
#include "io/i2c_bus.hpp"
#include "io/magnetometer.hpp"
#include "io/register_driver.hpp"

namespace magcal::io {

namespace qmc_reg {
inline constexpr std::uint8_t data = 0x00, status = 0x06, temperature = 0x07, ctrl1 = 0x09, ctrl2 = 0x0a,
                              set_reset = 0x0b, chip_id = 0x0d;
inline constexpr std::uint8_t status_drdy = 0x01, status_ovl = 0x02, status_dor = 0x04;
inline constexpr std::uint8_t mode_standby = 0x00, mode_continuous = 0x01;   // CTRL1 bits 1:0
inline constexpr std::uint8_t ctrl2_int_enb = 0x01, ctrl2_rol_pnt = 0x40, ctrl2_soft_rst = 0x80;
inline constexpr std::uint8_t set_reset_recommended = 0x01;
inline constexpr std::uint8_t chip_id_value = 0xff;
inline constexpr std::uint8_t last = 0x0d;
}  // namespace qmc_reg

inline constexpr std::array<double, 4> kQmcRatesHz{10, 50, 100, 200};            // CTRL1 ODR 00..11
inline constexpr std::array<int, 2> kQmcRangesGauss{2, 8};                       // CTRL1 RNG 00, 01
inline constexpr std::array<int, 4> kQmcOversampling{512, 256, 128, 64};         // CTRL1 OSR 00..11
inline constexpr double kQmcCountsPerGauss2G = 12000.0, kQmcCountsPerGauss8G = 3000.0;
inline constexpr int kQmcMaxCount = 32767;   // each axis saturates at −32768 / 32767 (OVL set)

std::optional<int> qmc_rate_code(double rate_hz);          // exact table rates only
std::optional<int> qmc_range_code(int range_gauss);
std::optional<int> qmc_oversampling_code(int oversampling);
double qmc_counts_per_gauss(int range_gauss);              // 12000 at 2 G, 3000 at 8 G
// CTRL1 for these settings: OSR << 6 | RNG << 4 | ODR << 2 | MODE.
std::uint8_t qmc_ctrl1(int oversampling_code, int range_code, int rate_code, std::uint8_t mode);

struct QmcConfig {
    std::uint8_t address = 0x0d;
    int range_gauss = 2;
    int oversampling = 512;
    double rate_hz = 10.0;
    int stuck_threshold = 25;
};

class Qmc5883l final : public RegisterDriver {
public:
    Qmc5883l(std::shared_ptr<I2cBus> bus, QmcConfig config, DriverClock clock = DriverClock::system());

    Status identify();                          // chip ID register reads 0xFF
    Status init() override;                     // identify, soft reset, SET/RESET period, CTRL2, CTRL1, verify
    Result<MagSample> read() override;          // one burst from 0x00: data + status
    Result<bool> check_and_repair() override;   // CTRL1, CTRL2, SET/RESET as configured?
    Status set_idle() override;                 // standby
    Status set_continuous() override;

    const QmcConfig& config() const { return config_; }
    double counts_per_gauss() const { return qmc_counts_per_gauss(config_.range_gauss); }
    double output_rate_hz() const override;
    std::string describe() const override;

private:
    std::array<std::uint8_t, 3> wanted_registers(bool idle) const;   // CTRL1, CTRL2, SET/RESET
    Status write_register(std::uint8_t reg, std::uint8_t value, const char* what);
    Status check_config() const;

    QmcConfig config_;
};

// The chip table's entry (chips.cpp).
ChipInfo qmc5883l_chip_info();

}  // namespace magcal::io
