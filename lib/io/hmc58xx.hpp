#pragma once
// Driver for the HMC5843 and its relatives HMC5883L / HMC5983 on any I2cBus (hardware.md §1), one
// Magnetometer (magnetometer.hpp). The variant comes from config (all answer "H43"); init() checks what it can (CRA averaging bits
// exist on the 5883 family only). A sensor acquisition is read(): ONE write_read transfer (pointer
// 0x03, repeated START, 6 bytes), so behind a mux one acquisition is at most one select + one read.
// The HMC5983 runs with CRA's TS bit (temperature sensor and compensation) set, and its read() also
// reads TEMP_OUT (0x31 MSB, 0x32 LSB; T = TEMP_OUT/(2^4·8) + 25 °C) at most once per second, on a
// sample that is not settling: one more transfer per second; every sample carries the last value.
//
//     Hmc58xx chip(bus, HmcConfig{.variant = HmcVariant::hmc5843, .gain = 1, .rate_hz = 50});
//     if (auto s = chip.init(); !s) ...           // identify, configure rate/gain/continuous
//     auto sample = chip.read();                  // Result<MagSample>; use it if sample->usable()
//     chip.check_and_repair();                    // every few seconds: registers still as configured?
//     chip.set_idle(); chip.set_continuous();     // no client / streaming again
//
// Error codes: those of magnetometer.hpp. After a bus error the next read() first checks (and repairs)
// the configuration, so a chip that was power-cycled or glitched comes back by itself.
// One Hmc58xx is used by one thread at a time; the bus below it (RootBus views) may be shared.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>

#include "common/result.hpp"
#include "common/types.hpp"
#include "io/clock.hpp"
#include "io/chips.hpp"
#include "io/hmc58xx_variant.hpp"
#include "io/i2c_bus.hpp"
#include "io/magnetometer.hpp"
#include "io/register_driver.hpp"

namespace magcal::io {

struct HmcConfig {
    HmcVariant variant = HmcVariant::hmc5843;
    std::uint8_t address = 0x1e;
    int gain = 1;              // CRB field GN 0..7 (HMC5843 gain 1: ±1.0 G, 1300 counts/G)
    double rate_hz = 50.0;     // chip output rate: the smallest rate of the table >= this
    int averaging_log2 = 0;    // 5883L/5983 only: 1 << n samples averaged (n = 0..3)
    int stuck_threshold = 25;  // this many identical consecutive samples -> flagged stuck
};

class Hmc58xx final : public RegisterDriver {
public:
    Hmc58xx(std::shared_ptr<I2cBus> bus, HmcConfig config, DriverClock clock = DriverClock::system());

    Status identify();                       // "H43" at 0x0A..0x0C (one transfer)
    Status init() override;                  // identify, variant check, write CRA/CRB/MR, verify
    Result<MagSample> read() override;       // one burst from 0x03
    Result<bool> check_and_repair() override;
    Status set_gain(int gain);               // next samples flagged settling until it applies
    Status set_idle() override;
    Status set_continuous() override;
    bool has_self_test() const override { return true; }
    Result<SelfTestResult> self_test() override;   // positive then negative bias; restores the configuration

    const HmcConfig& config() const { return config_; }
    double counts_per_gauss() const;
    double output_rate_hz() const override;
    std::string describe() const override;

private:
    std::array<std::uint8_t, 3> wanted_registers(std::uint8_t ms, int gain, bool idle) const;
    Status write_registers(const std::array<std::uint8_t, 3>& regs);
    Status check_config() const;

    void read_temperature(MagSample& s);   // HMC5983 only

    HmcConfig config_;
    int rate_code_ = 4;
    double temperature_c_ = std::numeric_limits<double>::quiet_NaN();
    double temperature_read_s_ = -1e300;   // driver clock of the last TEMP_OUT read
};

// The chip table's entry of one variant (chips.cpp).
ChipInfo hmc58xx_chip_info(HmcVariant v);

}  // namespace magcal::io
