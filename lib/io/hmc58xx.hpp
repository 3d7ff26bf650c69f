#pragma once
// Driver for the HMC5843 and its relatives HMC5883L / HMC5983 on any I2cBus (hardware.md §1).
// The variant comes from config (all answer "H43"); init() checks what it can (CRA averaging bits
// exist on the 5883 family only). A sensor acquisition is read(): ONE write_read transfer (pointer
// 0x03, repeated START, 6 bytes), so behind a mux one acquisition is at most one select + one read.
//
//     Hmc58xx chip(bus, HmcConfig{.variant = HmcVariant::hmc5843, .gain = 1, .rate_hz = 50});
//     if (auto s = chip.init(); !s) ...           // identify, configure rate/gain/continuous
//     auto sample = chip.read();                  // Result<MagSample>; use it if sample->usable()
//     chip.check_and_repair();                    // every few seconds: registers still as configured?
//     chip.set_idle(); chip.set_continuous();     // no client / streaming again
//
// Error codes (Error::code): an I2cErrorKind name ("no_ack", "timeout", "arbitration", "busy", "io",
// "no_device", "permission", "invalid") for bus failures, "wrong_id", "variant_mismatch",
// "invalid_config", "not_initialised". After a bus error the next read() first checks (and repairs)
// the configuration, so a chip that was power-cycled or glitched comes back by itself.
// One Hmc58xx is used by one thread at a time; the bus below it (RootBus views) may be shared.
#include <array>
#include <cstdint>
#include <memory>

#include "common/result.hpp"
#include "common/types.hpp"
#include "io/clock.hpp"
#include "io/hmc58xx_variant.hpp"
#include "io/i2c_bus.hpp"

namespace magcal::io {

struct HmcConfig {
    HmcVariant variant = HmcVariant::hmc5843;
    std::uint8_t address = 0x1e;
    int gain = 1;              // CRB field GN 0..7 (HMC5843 gain 1: ±1.0 G, 1300 counts/G)
    double rate_hz = 50.0;     // chip output rate: the smallest rate of the table >= this
    int averaging_log2 = 0;    // 5883L/5983 only: 1 << n samples averaged (n = 0..3)
    int stuck_threshold = 25;  // this many identical consecutive samples -> flagged stuck
};

struct MagSample {
    Vec3 field_uT = Vec3::Zero();             // sensor frame X, Y, Z
    std::array<std::int16_t, 3> counts{};     // X, Y, Z as read from the chip
    bool overflow = false;   // some axis read −4096: not a measurement
    bool settling = false;   // taken before a new configuration (gain, rate, mode) took effect
    bool stuck = false;      // identical to the last stuck_threshold−1 samples: chip not updating
    bool repeated = false;   // identical to the previous sample (read faster than the chip measures?)
    bool usable() const { return !overflow && !settling && !stuck; }
};

struct HmcCounters {
    std::array<std::uint64_t, kI2cErrorKindCount> bus_errors{};   // by I2cErrorKind
    std::uint64_t reads = 0;            // successful bursts
    std::uint64_t usable = 0;
    std::uint64_t overflow = 0;
    std::uint64_t settling = 0;
    std::uint64_t stuck = 0;
    std::uint64_t repeated = 0;
    std::uint64_t wrong_id = 0;
    std::uint64_t config_repairs = 0;   // check_and_repair() found the registers changed and rewrote them
    std::uint64_t errors(I2cErrorKind k) const { return bus_errors[static_cast<std::size_t>(k)]; }
};

struct SelfTestResult {
    std::array<std::int16_t, 3> positive_counts{}, negative_counts{};
    Vec3 expected_gauss = Vec3::Zero();   // the variant's bias field (≈0.55 G on the 5843, ≈1.1 G on the 5883L)
    Vec3 measured_gauss = Vec3::Zero();   // (positive − negative) / 2 at the self-test gain
    Vec3 gain_ratio = Vec3::Zero();       // measured / expected, per axis
    bool pass = false;                    // every ratio within the variant's limits, nothing overflowed
};

class Hmc58xx {
public:
    Hmc58xx(std::shared_ptr<I2cBus> bus, HmcConfig config, DriverClock clock = DriverClock::system());

    Status identify();                       // "H43" at 0x0A..0x0C (one transfer)
    Status init();                           // identify, variant check, write CRA/CRB/MR, verify
    Result<MagSample> read();                // one burst from 0x03
    Result<bool> check_and_repair();         // true when the registers had to be rewritten
    Status set_gain(int gain);               // next samples flagged settling until it applies
    Status set_idle();
    Status set_continuous();
    Result<SelfTestResult> self_test();      // positive then negative bias; restores the configuration

    const HmcCounters& counters() const { return counters_; }
    const HmcConfig& config() const { return config_; }
    double counts_per_gauss() const;
    double output_rate_hz() const;
    bool idle() const { return idle_; }
    std::string describe() const;

private:
    std::array<std::uint8_t, 3> wanted_registers(std::uint8_t ms, int gain, bool idle) const;
    Status write_registers(const std::array<std::uint8_t, 3>& regs);
    Error bus_error(const I2cError& e, const char* what);
    Status check_config() const;
    void settle(double periods);

    std::shared_ptr<I2cBus> bus_;
    HmcConfig config_;
    DriverClock clock_;
    int rate_code_ = 4;
    bool initialised_ = false;
    bool idle_ = false;
    bool verify_pending_ = false;
    double settle_until_s_ = 0;
    std::array<std::int16_t, 3> last_counts_{};
    int identical_run_ = 0;
    bool have_last_ = false;
    HmcCounters counters_;
};

}  // namespace magcal::io
